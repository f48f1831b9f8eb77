#include "planetary_perception/common/memory.h"

#include <climits>

#ifdef __GLIBC__
#include <malloc.h>
#endif

namespace planetary_perception {

bool keepFreedMemory(std::size_t trim_threshold_bytes) {
#ifdef __GLIBC__
  const int trim = trim_threshold_bytes > INT_MAX ? INT_MAX : static_cast<int>(trim_threshold_bytes);
  // No mmap at all (not a threshold: at 2448x2048 a layer is 80 MB, above the largest glibc takes);
  // a fixed trim threshold also stops glibc from adjusting it.
  return mallopt(M_MMAP_MAX, 0) == 1 && mallopt(M_TRIM_THRESHOLD, trim) == 1;
#else
  (void)trim_threshold_bytes;
  return false;
#endif
}

}  // namespace planetary_perception

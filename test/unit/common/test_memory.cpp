// keepFreedMemory: a program that allocates and frees SIFT-sized blocks over and over faults its
// memory in once, not every round. Each case runs in a child process: the settings are
// process-wide.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "planetary_perception/common/memory.h"

namespace {

/// Minor page faults of the last of three rounds that allocate, fill and free `count` blocks of
/// `mb` MB (the layers of SIFT's first octave: 20 MB at 1224x1024, 80 MB at 2448x2048), measured
/// in a child; -1 when it failed.
long faultsOfTheThirdRound(bool keep, int mb, int count) {
  int fd[2];
  if (pipe(fd) != 0) return -1;
  const pid_t pid = fork();
  if (pid == 0) {
    close(fd[0]);
    if (keep && !planetary_perception::keepFreedMemory()) _exit(2);
    long faults = 0;
    for (int round = 0; round < 3; ++round) {
      rusage before{}, after{};
      getrusage(RUSAGE_SELF, &before);
      std::vector<char*> blocks;
      for (int k = 0; k < count; ++k) {
        const std::size_t bytes = static_cast<std::size_t>(mb) << 20;
        char* p = static_cast<char*>(std::malloc(bytes));
        if (!p) _exit(3);
        std::memset(p, k + 1, bytes);
        asm volatile("" : : "r"(p) : "memory");  // the fill is used: keep it
        blocks.push_back(p);
      }
      for (char* p : blocks) std::free(p);
      getrusage(RUSAGE_SELF, &after);
      faults = after.ru_minflt - before.ru_minflt;
    }
    const bool written = write(fd[1], &faults, sizeof faults) == sizeof faults;
    _exit(written ? 0 : 4);
  }
  close(fd[1]);
  long faults = -1;
  if (read(fd[0], &faults, sizeof faults) != sizeof faults) faults = -1;
  close(fd[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) && WEXITSTATUS(status) == 0 ? faults : -1;
}

}  // namespace

// 10 x 20 MB: SIFT's first-octave layers at 1224x1024, under glibc's mmap threshold; 4 x 80 MB: at
// 2448x2048, above the largest threshold glibc takes. Each round fills 51,200 and 81,920 pages.
TEST(Memory, FreedBlocksAreReusedWithoutFaultingThemInAgain) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "the address sanitizer has its own allocator";
#endif
  for (const auto& [mb, count] : {std::pair{20, 10}, std::pair{80, 4}}) {
    const long by_default = faultsOfTheThirdRound(false, mb, count), kept = faultsOfTheThirdRound(true, mb, count);
    std::printf("page faults of a round of %d x %d MB: %ld with glibc's defaults, %ld kept\n", count, mb, by_default,
                kept);
    ASSERT_GE(kept, 0) << "the child failed";
    EXPECT_LT(kept, 1000) << count << " x " << mb << " MB";
  }
}

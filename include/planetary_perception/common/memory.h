// Process-wide heap settings for programs that run SIFT on megapixel images.
#pragma once

#include <cstddef>

namespace planetary_perception {

/// Keeps freed heap memory in the process for reuse instead of handing it back to the kernel.
///
/// SIFT on a 1224x1024 image allocates and frees a few hundred MB of scale space (its first octave
/// is 2448x2048 floats, 20 MB per layer). glibc's defaults give that back after every image and
/// fault it in again for the next: in tube_localization_bench, 2 million page faults and about a
/// third of a localization's time. This serves every block from the heap, none by mmap (at
/// 2448x2048 a layer is 80 MB, above glibc's largest mmap threshold of 32 MB: mapped and unmapped
/// again for every image, it doubled the time of a full-resolution evaluation), and trims the heap
/// only above `trim_threshold_bytes`.
/// The cost: the process keeps its peak heap. Call it once, at the start of main(); it only
/// changes glibc's malloc (elsewhere it does nothing) and returns whether it did.
bool keepFreedMemory(std::size_t trim_threshold_bytes = std::size_t{1} << 30);

}  // namespace planetary_perception

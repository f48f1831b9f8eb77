// A progress line for long command-line jobs ("[#####     ] 120/1040 captures, 35 s, 4 min left"),
// on stderr, redrawn at most a few times a second; thread-safe.
#pragma once

#include <atomic>
#include <chrono>
#include <mutex>
#include <string>

namespace planetary_perception {

class Progress {
 public:
  Progress(std::size_t total, std::string unit, bool enabled = true);
  /// Counts n more items done.
  void advance(std::size_t n = 1);
  /// Prints the final line (also done by the destructor).
  void finish();
  ~Progress();

 private:
  void draw(std::size_t done, bool final);
  std::size_t total_;
  std::string unit_;
  bool enabled_, finished_ = false;
  std::atomic<std::size_t> done_{0};
  std::chrono::steady_clock::time_point start_, last_draw_;
  std::mutex mutex_;
};

}  // namespace planetary_perception

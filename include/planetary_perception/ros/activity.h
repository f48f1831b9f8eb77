// What every node reports in its diagnostics beside its own figures: how fast its input arrives,
// how long each processing took, how many succeeded or failed, and how long ago the last success
// was (the suite's aggregator groups these per node; README "Diagnostics").
#pragma once

#include <chrono>
#include <deque>
#include <mutex>
#include <string>

#include <diagnostic_updater/DiagnosticStatusWrapper.h>

namespace planetary_perception::glue {

/// Thread-safe counters on the steady (wall) clock: rates stay true under a replay's simulated time.
class Activity {
 public:
  using Clock = std::chrono::steady_clock;

  explicit Activity(double rate_window_s = 10.0)
      : window_(std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(rate_window_s))) {}

  /// An input (image, pair, goal) arrived.
  void input();
  /// One processing of an input: its duration and whether it gave the node's output.
  void processed(double seconds, bool success);
  /// An input refused before its processing (bad input, no tf): a failure, not timed.
  void refused();

  /// Inputs per second over the last rate window (0 before two arrived).
  double inputRateHz() const;
  long inputs() const;
  long successes() const;
  long failures() const;

  /// Adds "input rate [Hz]", "inputs", "succeeded", "failed", "processing time, last [s]",
  /// "processing time, mean [s]" and "last success [s ago]" ("never" before the first).
  void addTo(diagnostic_updater::DiagnosticStatusWrapper& stat) const;

 private:
  double inputRateLocked(Clock::time_point now) const;

  mutable std::mutex mutex_;
  Clock::duration window_;
  std::deque<Clock::time_point> arrivals_;  ///< within the rate window
  long inputs_ = 0, successes_ = 0, failures_ = 0;
  long timed_ = 0;
  double last_s_ = 0.0, total_s_ = 0.0;
  Clock::time_point last_success_{};
  bool any_success_ = false;
};

}  // namespace planetary_perception::glue

#include "planetary_perception/ros/activity.h"

namespace planetary_perception::glue {

void Activity::input() {
  const auto now = Clock::now();
  std::lock_guard<std::mutex> lock(mutex_);
  ++inputs_;
  arrivals_.push_back(now);
  while (arrivals_.size() > 2 && now - arrivals_.front() > window_) arrivals_.pop_front();
}

void Activity::processed(double seconds, bool success) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++timed_;
  last_s_ = seconds;
  total_s_ += seconds;
  if (success) {
    ++successes_;
    last_success_ = Clock::now();
    any_success_ = true;
  } else {
    ++failures_;
  }
}

void Activity::refused() {
  std::lock_guard<std::mutex> lock(mutex_);
  ++failures_;
}

double Activity::inputRateLocked(Clock::time_point now) const {
  // Arrivals older than the window do not count, so a stopped input shows 0 Hz, not its old rate.
  auto first = arrivals_.begin();
  while (first != arrivals_.end() && now - *first > window_) ++first;
  const auto n = std::distance(first, arrivals_.end());
  if (n < 2) return 0.0;
  const double span_s = std::chrono::duration<double>(arrivals_.back() - *first).count();
  return span_s > 0 ? static_cast<double>(n - 1) / span_s : 0.0;
}

double Activity::inputRateHz() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return inputRateLocked(Clock::now());
}

long Activity::inputs() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return inputs_;
}

long Activity::successes() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return successes_;
}

long Activity::failures() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return failures_;
}

void Activity::addTo(diagnostic_updater::DiagnosticStatusWrapper& stat) const {
  const auto now = Clock::now();
  std::lock_guard<std::mutex> lock(mutex_);
  stat.add("input rate [Hz]", inputRateLocked(now));
  stat.add("inputs", inputs_);
  stat.add("succeeded", successes_);
  stat.add("failed", failures_);
  stat.add("processing time, last [s]", last_s_);
  stat.add("processing time, mean [s]", timed_ > 0 ? total_s_ / static_cast<double>(timed_) : 0.0);
  if (any_success_)
    stat.add("last success [s ago]", std::chrono::duration<double>(now - last_success_).count());
  else
    stat.add("last success [s ago]", std::string("never"));
}

}  // namespace planetary_perception::glue

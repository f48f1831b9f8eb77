#include "planetary_perception/common/progress.h"

#include <cstdio>

namespace planetary_perception {

namespace {

std::string duration(double s) {
  char buf[32];
  if (s < 120)
    std::snprintf(buf, sizeof buf, "%.0f s", s);
  else if (s < 7200)
    std::snprintf(buf, sizeof buf, "%.0f min", s / 60);
  else
    std::snprintf(buf, sizeof buf, "%.1f h", s / 3600);
  return buf;
}

}  // namespace

Progress::Progress(std::size_t total, std::string unit, bool enabled)
    : total_(total), unit_(std::move(unit)), enabled_(enabled), start_(std::chrono::steady_clock::now()) {}

Progress::~Progress() { finish(); }

void Progress::advance(std::size_t n) {
  const std::size_t done = done_ += n;
  const auto now = std::chrono::steady_clock::now();
  std::lock_guard<std::mutex> lock(mutex_);
  if (done >= total_ || now - last_draw_ < std::chrono::milliseconds(250)) return;  // finish() draws the last
  last_draw_ = now;
  draw(done, false);
}

void Progress::finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  finished_ = true;
  draw(done_, true);
}

void Progress::draw(std::size_t done, bool final) {
  if (!enabled_) return;
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const int width = 30;
  const int filled = total_ ? static_cast<int>(width * done / total_) : width;
  std::string bar(static_cast<std::size_t>(filled), '#');
  bar.resize(width, ' ');
  std::string eta;
  if (!final && done > 0 && done < total_) eta = ", " + duration(elapsed * (total_ - done) / done) + " left";
  std::fprintf(stderr, "\r[%s] %zu/%zu %s, %s%s   %s", bar.c_str(), done, total_, unit_.c_str(),
               duration(elapsed).c_str(), eta.c_str(), final ? "\n" : "");
  std::fflush(stderr);
}

}  // namespace planetary_perception

#include "planetary_perception/ros/activity.h"

#include <thread>

#include <gtest/gtest.h>

using planetary_perception::glue::Activity;

namespace {

std::string value(const diagnostic_updater::DiagnosticStatusWrapper& stat, const std::string& key) {
  for (const auto& kv : stat.values)
    if (kv.key == key) return kv.value;
  ADD_FAILURE() << "no diagnostic value '" << key << "'";
  return "";
}

}  // namespace

TEST(Activity, CountsInputsOutcomesAndProcessingTimes) {
  Activity a;
  diagnostic_updater::DiagnosticStatusWrapper before;
  a.addTo(before);
  EXPECT_EQ(value(before, "last success [s ago]"), "never");
  EXPECT_EQ(value(before, "input rate [Hz]"), "0");

  for (int i = 0; i < 3; ++i) a.input();
  a.processed(0.5, true);
  a.processed(1.5, false);
  a.refused();  // not timed: the mean stays over the two processings
  EXPECT_EQ(a.inputs(), 3);
  EXPECT_EQ(a.successes(), 1);
  EXPECT_EQ(a.failures(), 2);
  diagnostic_updater::DiagnosticStatusWrapper stat;
  a.addTo(stat);
  EXPECT_EQ(value(stat, "processing time, last [s]"), "1.5");
  EXPECT_EQ(value(stat, "processing time, mean [s]"), "1");
  EXPECT_LT(std::stod(value(stat, "last success [s ago]")), 1.0);
}

TEST(Activity, RateIsOverTheWindowAndFallsToZeroWhenInputStops) {
  Activity a(0.3);
  for (int i = 0; i < 6; ++i) {
    a.input();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  // Six arrivals 20 ms apart (plus scheduling delays): at most 50 Hz, and far above a stopped input.
  EXPECT_GT(a.inputRateHz(), 10.0);
  EXPECT_LE(a.inputRateHz(), 50.5);
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  EXPECT_EQ(a.inputRateHz(), 0.0);
  EXPECT_EQ(a.inputs(), 6);
}

// ReplayTfListener: when the clock jumps back (a bag played again or looped) the old pass's
// transforms go, the new pass's that came just before its clock are kept, and static ones stay.
#include <gtest/gtest.h>
#include <ros/time.h>
#include <tf2/buffer_core.h>
#include <tf2_ros/buffer.h>

#include "planetary_perception/ros/tf_lookup.h"

namespace {

using planetary_perception::glue::ReplayTfListener;

tf2_msgs::TFMessage transform(const std::string& parent, const std::string& child, double stamp_s, double x) {
  geometry_msgs::TransformStamped t;
  t.header.frame_id = parent;
  t.header.stamp = ros::Time(stamp_s);
  t.child_frame_id = child;
  t.transform.translation.x = x;
  t.transform.rotation.w = 1;
  tf2_msgs::TFMessage m;
  m.transforms.push_back(t);
  return m;
}

// tf2::BufferCore's own queries: no waiting on the ROS clock.
bool can(tf2_ros::Buffer& buffer, const std::string& target, const std::string& source, double stamp_s) {
  return static_cast<tf2::BufferCore&>(buffer).canTransform(target, source, ros::Time(stamp_s));
}

/// Simulated time, as rosbag play --clock gives it (ros::Time::setNow turns simulated time on).
void clock(double t_s) {
  static const bool initialised = (ros::Time::init(), true);  // once: init turns simulated time off
  (void)initialised;
  ros::Time::setNow(ros::Time(t_s));
}

TEST(ReplayTfListener, ABagPlayedAgainKeepsTheFirstTransformThatBeatItsClock) {
  tf2_ros::Buffer buffer(ros::Duration(30));
  ReplayTfListener listener(buffer, 1.0, 0.2);  // transforms kept for putting back 0.2 s
  clock(100);
  listener.add(transform("base_link", "camera", 0, 0.5), true);
  for (int i = 0; i <= 10; ++i) {
    clock(100 + i);
    listener.add(transform("map", "base_link", 100 + i, i), false);
  }
  EXPECT_TRUE(can(buffer, "map", "base_link", 105.5));
  // A lagging node publishes an old-pass transform: no jump of the clock, nothing cleared.
  listener.add(transform("odom", "slam_base", 104, 0), false);
  EXPECT_EQ(listener.clears(), 0);
  ros::WallDuration(0.3).sleep();  // a pass of the bag later

  // The second pass: its first transform comes before its clock, the second after.
  listener.add(transform("map", "base_link", 100, 0), false);
  EXPECT_EQ(listener.clears(), 0);
  clock(100.1);
  listener.add(transform("map", "base_link", 101, 1), false);
  EXPECT_EQ(listener.clears(), 1);
  EXPECT_TRUE(can(buffer, "map", "base_link", 100)) << "the second pass's first transform was lost";
  EXPECT_TRUE(can(buffer, "map", "base_link", 100.5));
  EXPECT_FALSE(can(buffer, "map", "base_link", 105.5)) << "the first pass's transforms are still there";
  EXPECT_FALSE(can(buffer, "odom", "slam_base", 104)) << "the first pass's transforms are still there";
  EXPECT_TRUE(can(buffer, "base_link", "camera", 0)) << "the static mount was cleared";

  // A lagging node's old-pass transform after the jump goes in and clears nothing.
  listener.add(transform("odom", "slam_base", 110, 0), false);
  clock(101);
  listener.add(transform("map", "base_link", 102, 2), false);
  EXPECT_EQ(listener.clears(), 1);
  EXPECT_TRUE(can(buffer, "map", "base_link", 101.5));
}

TEST(ReplayTfListener, AClockGoingBackLessThanTheJumpClearsNothing) {
  tf2_ros::Buffer buffer(ros::Duration(30));
  ReplayTfListener listener(buffer, 1.0);
  for (int i = 0; i <= 10; ++i) {
    clock(200 + i);
    listener.add(transform("map", "base_link", 200 + i, i), false);
  }
  clock(209.5);
  listener.add(transform("map", "base_link", 209.5, 9.5), false);
  EXPECT_EQ(listener.clears(), 0);
  EXPECT_TRUE(can(buffer, "map", "base_link", 201));
}

}  // namespace

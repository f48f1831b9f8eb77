// Waits for a condition while the test's global callback queue is served.
#pragma once

#include <functional>

#include <ros/ros.h>

namespace planetary_perception::testing {

/// Spins until done() or timeout_s of wall time; done()'s last value.
inline bool spinUntil(const std::function<bool()>& done, double timeout_s) {
  const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(timeout_s);
  while (ros::ok() && !done() && ros::WallTime::now() < until) {
    ros::spinOnce();
    ros::WallDuration(0.01).sleep();
  }
  ros::spinOnce();
  return done();
}

}  // namespace planetary_perception::testing

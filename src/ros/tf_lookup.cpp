#include "planetary_perception/ros/tf_lookup.h"

#include <sstream>

#include <ros/console.h>
#include <tf2/exceptions.h>

#include "planetary_perception/ros/conversions.h"

namespace planetary_perception::glue {

Result<Pose> lookupTransform(const tf2_ros::Buffer& buffer, const std::string& target, const std::string& source,
                             const ros::Time& stamp, const ros::Duration& timeout) {
  try {
    const geometry_msgs::TransformStamped t = buffer.lookupTransform(target, source, stamp, timeout);
    return Result<Pose>::success(toPose(t.transform));
  } catch (const tf2::TransformException& e) {
    std::ostringstream s;
    s << "no transform from '" << source << "' to '" << target << "' at t = ";
    if (stamp.isZero())
      s << "latest";
    else
      s << stamp.toSec() << " s";
    s << " (waited " << timeout.toSec() << " s): " << e.what();
    return Result<Pose>::failure(s.str());
  }
}

ReplayTfListener::ReplayTfListener(tf2_ros::Buffer& buffer, double jump_s, double recent_s)
    : buffer_(buffer), jump_(jump_s), recent_(recent_s) {}

void ReplayTfListener::subscribe(ros::NodeHandle nh) {
  nh.setCallbackQueue(&queue_);
  tf_sub_ = nh.subscribe<tf2_msgs::TFMessage>("/tf", 100, [this](const auto& m) { add(*m, false); });
  static_sub_ = nh.subscribe<tf2_msgs::TFMessage>("/tf_static", 100, [this](const auto& m) { add(*m, true); });
  spinner_ = std::make_unique<ros::AsyncSpinner>(1, &queue_);
  spinner_->start();
  buffer_.setUsingDedicatedThread(true);  // lookups may wait: this thread fills the buffer
}

int ReplayTfListener::clears() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return clears_;
}

void ReplayTfListener::add(const tf2_msgs::TFMessage& msg, bool is_static) {
  std::lock_guard<std::mutex> lock(mutex_);
  const ros::Time now = ros::Time::now();
  const ros::WallTime wall = ros::WallTime::now();
  while (!received_.empty() && received_.front().first + recent_ < wall) received_.pop_front();
  if (!last_now_.isZero() && now + jump_ < last_now_) {
    ROS_WARN("tf: time jumped back by %.3f s (a bag played again or looped): clearing the tf buffer",
             (last_now_ - now).toSec());
    buffer_.clear();  // keeps the static transforms
    ++clears_;
    // The new pass's transforms that came just before its clock: received lately, stamped about now.
    for (const auto& [received, t] : received_)
      if (t.header.stamp < now + jump_ && now < t.header.stamp + jump_) insert(t, false);
  }
  last_now_ = now;
  for (const auto& t : msg.transforms) {
    insert(t, is_static);
    if (!is_static) received_.emplace_back(wall, t);
  }
}

void ReplayTfListener::insert(const geometry_msgs::TransformStamped& t, bool is_static) {
  try {
    buffer_.setTransform(t, "replay_tf_listener", is_static);
  } catch (const tf2::TransformException&) {
    // As tf2_ros's listener: the buffer has already logged why (a NaN, an empty frame id).
  }
}

}  // namespace planetary_perception::glue

// tf2 lookups that return a Result naming the frames, the stamp and the wait, instead of throwing.
#pragma once

#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <utility>

#include <geometry_msgs/TransformStamped.h>
#include <ros/callback_queue.h>
#include <ros/node_handle.h>
#include <ros/spinner.h>
#include <ros/subscriber.h>
#include <ros/time.h>
#include <tf2_msgs/TFMessage.h>
#include <tf2_ros/buffer.h>

#include "planetary_perception/common/result.h"
#include "planetary_perception/common/se3.h"

namespace planetary_perception::glue {

/// T_target_source at stamp (ros::Time(0) = latest), waiting at most timeout.
Result<Pose> lookupTransform(const tf2_ros::Buffer& buffer, const std::string& target, const std::string& source,
                             const ros::Time& stamp, const ros::Duration& timeout);

/// Fills a tf2 buffer from /tf and /tf_static, as tf2_ros::TransformListener does: when the clock
/// jumps back by more than jump_s (a bag played again or looped), the buffer's non-static
/// transforms are cleared. Unlike the listener, the new pass's transforms that arrived just before
/// its /clock did (the two topics race) are put back, so its first pair keeps its tf.
class ReplayTfListener {
 public:
  /// jump_s: how far the clock must go back; recent_s: how long (wall time) received transforms
  /// are kept for putting back.
  explicit ReplayTfListener(tf2_ros::Buffer& buffer, double jump_s = 1.0, double recent_s = 2.0);
  /// Listens on /tf and /tf_static (absolute names: a launch file remaps them), on a thread of its
  /// own as tf2_ros's listener does: a node waiting for tf in a callback does not starve it.
  void subscribe(ros::NodeHandle nh = {});
  /// One message, as if it came on /tf (or /tf_static).
  void add(const tf2_msgs::TFMessage& msg, bool is_static);
  /// How often the buffer was cleared.
  int clears() const;

 private:
  void insert(const geometry_msgs::TransformStamped& t, bool is_static);

  tf2_ros::Buffer& buffer_;
  const ros::Duration jump_;
  const ros::WallDuration recent_;
  mutable std::mutex mutex_;
  ros::Time last_now_;
  std::deque<std::pair<ros::WallTime, geometry_msgs::TransformStamped>> received_;
  int clears_ = 0;
  // In this order: the spinner stops, then the subscriptions end, then their queue goes.
  ros::CallbackQueue queue_;
  ros::Subscriber tf_sub_, static_sub_;
  std::unique_ptr<ros::AsyncSpinner> spinner_;
};

}  // namespace planetary_perception::glue

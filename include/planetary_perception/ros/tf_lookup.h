// tf2 lookups that return a Result naming the frames, the stamp and the wait, instead of throwing.
#pragma once

#include <string>

#include <ros/time.h>
#include <tf2_ros/buffer.h>

#include "planetary_perception/common/result.h"
#include "planetary_perception/common/se3.h"

namespace planetary_perception::glue {

/// T_target_source at stamp (ros::Time(0) = latest), waiting at most timeout.
Result<Pose> lookupTransform(const tf2_ros::Buffer& buffer, const std::string& target, const std::string& source,
                             const ros::Time& stamp, const ros::Duration& timeout);

}  // namespace planetary_perception::glue

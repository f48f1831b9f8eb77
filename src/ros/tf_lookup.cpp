#include "planetary_perception/ros/tf_lookup.h"

#include <sstream>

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

}  // namespace planetary_perception::glue

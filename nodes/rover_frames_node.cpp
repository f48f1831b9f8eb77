// rover_frames: publishes the rover's fixed sensor and arm mounts (config/rover_frames.yaml) as
// tf2 static transforms, after checking them (one parent per frame, no cycles, proper rotations).
#include <ros/ros.h>
#include <tf2_ros/static_transform_broadcaster.h>

#include "planetary_perception/common/static_frames.h"
#include "planetary_perception/ros/conversions.h"
#include "planetary_perception/ros/param_loader.h"

namespace pp = planetary_perception;

int main(int argc, char** argv) {
  ros::init(argc, argv, "rover_frames");
  return pp::glue::runNode([] {
    ros::NodeHandle pnh("~");
    const pp::StaticFrames frames = pp::glue::loadConfig<pp::StaticFrames>(pnh);

    std::vector<geometry_msgs::TransformStamped> transforms;
    for (const pp::StaticFrame& f : frames.frames())
      transforms.push_back(pp::glue::toTransformStamped(f.T_parent_child, f.parent, f.child, ros::Time::now()));
    tf2_ros::StaticTransformBroadcaster broadcaster;
    broadcaster.sendTransform(transforms);

    std::string roots;
    for (const std::string& r : frames.roots()) roots += (roots.empty() ? "" : ", ") + r;
    ROS_INFO("published %zu static transforms below %s", transforms.size(), roots.c_str());
    ros::spin();
  });
}

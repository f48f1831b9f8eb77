<?xml version="1.0"?>
<package format="3">
  <name>planetary_perception</name>
  <version>0.1.0</version>
  <description>
    Perception for planetary rovers: rock/sand/tube and sky/terrain segmentation, terrain-relative
    sample-tube localization, skyline global localization, toolpoint registration servoing, and
    stereo SLAM with dense mapping. ROS-free algorithm libraries with thin ROS 1 nodes.
  </description>
  <maintainer email="planetary-perception@example.org">planetary_perception developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>

  <build_depend>message_generation</build_depend>
  <build_export_depend>message_runtime</build_export_depend>
  <exec_depend>message_runtime</exec_depend>

  <depend>rosbag</depend>
  <depend>roscpp</depend>
  <depend>std_msgs</depend>
  <depend>std_srvs</depend>
  <depend>geometry_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>actionlib</depend>
  <depend>actionlib_msgs</depend>
  <depend>tf2</depend>
  <depend>tf2_msgs</depend>
  <depend>tf2_ros</depend>
  <depend>cv_bridge</depend>
  <depend>diagnostic_updater</depend>
  <depend>message_filters</depend>
  <depend>image_transport</depend>
  <depend>nav_msgs</depend>
  <depend>pcl_conversions</depend>

  <depend>eigen</depend>
  <depend>gdal-dev</depend>
  <depend>octomap</depend>
  <depend>libopencv-dev</depend>
  <depend>libpcl-all-dev</depend>
  <depend>yaml-cpp</depend>

  <exec_depend>diagnostic_aggregator</exec_depend>
  <exec_depend>roslaunch</exec_depend>
  <exec_depend>rviz</exec_depend>

  <test_depend>rostest</test_depend>
  <test_depend>gtest</test_depend>
</package>

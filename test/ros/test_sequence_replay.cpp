// A synthetic stereo bag replayed by rosbag play: the images arrive as left/right pairs with one
// stamp and their camera_info, and tf at each stamp (mast pan and tilt, ground truth of the base)
// gives exactly the poses of the EuRoC export written from the same frames.
#include <fstream>
#include <map>
#include <sstream>

#include <gtest/gtest.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <tf2_ros/transform_listener.h>

#include "planetary_perception/ros/tf_lookup.h"

namespace pp = planetary_perception;

namespace {

// TUM lines: t x y z qx qy qz qw, keyed by the stamp in nanoseconds (rounded).
std::map<std::int64_t, pp::Pose> readTum(const std::string& path) {
  std::map<std::int64_t, pp::Pose> poses;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    double t, x, y, z, qx, qy, qz, qw;
    s >> t >> x >> y >> z >> qx >> qy >> qz >> qw;
    poses[std::llround(t * 1e3)] = pp::makePose(Eigen::Quaterniond(qw, qx, qy, qz), Eigen::Vector3d(x, y, z));
  }
  return poses;
}

}  // namespace

TEST(SequenceReplay, FramesAndTfMatchTheGroundTruth) {
  std::string euroc;
  ASSERT_TRUE(ros::NodeHandle("~").getParam("euroc", euroc));
  const auto cameras = readTum(euroc + "/groundtruth_tum.txt");
  const auto bases = readTum(euroc + "/base_link_tum.txt");
  ASSERT_EQ(cameras.size(), 12u);

  ros::NodeHandle nh;
  tf2_ros::Buffer buffer(ros::Duration(60));
  tf2_ros::TransformListener listener(buffer);
  std::map<ros::Time, int> left, right;
  std::vector<sensor_msgs::CameraInfo> infos;
  auto s1 = nh.subscribe<sensor_msgs::Image>("fetch_camera/left/image_rect", 20,
                                             [&](const sensor_msgs::ImageConstPtr& m) { ++left[m->header.stamp]; });
  auto s2 = nh.subscribe<sensor_msgs::Image>("fetch_camera/right/image_rect", 20,
                                             [&](const sensor_msgs::ImageConstPtr& m) { ++right[m->header.stamp]; });
  auto s3 = nh.subscribe<sensor_msgs::CameraInfo>(
      "fetch_camera/left/camera_info", 20, [&](const sensor_msgs::CameraInfoConstPtr& m) { infos.push_back(*m); });
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(60);
  while (ros::WallTime::now() < deadline && left.size() < cameras.size()) {
    ros::spinOnce();
    ros::WallDuration(0.01).sleep();
  }
  ros::WallDuration(0.5).sleep();
  ros::spinOnce();
  // rosbag play may lose the first messages to subscription set-up; all later ones must come.
  ASSERT_GE(left.size(), cameras.size() - 2);
  ASSERT_FALSE(infos.empty());
  EXPECT_EQ(infos.front().width, 242u);
  EXPECT_EQ(infos.front().header.frame_id, "fetch_camera_left_optical_frame");

  int checked = 0;
  for (const auto& [stamp, count] : left) {
    EXPECT_EQ(count, 1);
    EXPECT_EQ(right.count(stamp), 1u) << "no right image with the left's stamp " << stamp;
    const std::int64_t key = std::llround(stamp.toSec() * 1e3);
    ASSERT_EQ(cameras.count(key), 1u) << stamp;
    auto base = pp::glue::lookupTransform(buffer, "map", "base_link_ground_truth", stamp, ros::Duration(5));
    ASSERT_TRUE(base.ok()) << base.error();
    EXPECT_TRUE(base->isApprox(bases.at(key), 1e-6));
    // The camera through the mast's tf at that stamp, hung from the true base.
    auto base_cam =
        pp::glue::lookupTransform(buffer, "base_link", "fetch_camera_left_optical_frame", stamp, ros::Duration(5));
    ASSERT_TRUE(base_cam.ok()) << base_cam.error();
    const pp::PoseDistance d = pp::poseDistance(*base * *base_cam, cameras.at(key));
    EXPECT_LT(d.translation_m, 1e-5) << stamp;
    EXPECT_LT(d.rotation_rad, 1e-5) << stamp;
    ++checked;
  }
  EXPECT_GE(checked, 10);
}

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_sequence_replay");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}

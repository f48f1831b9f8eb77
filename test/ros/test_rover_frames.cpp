// rover_frames against a real master: the static tf it publishes matches numbers computed by hand
// from config/rover_frames.yaml, and a bad parameter stops it with exit code 1 and the key's name.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>
#include <ros/ros.h>
#include <tf2_ros/transform_listener.h>

#include "node_runner.h"
#include "planetary_perception/ros/tf_lookup.h"

namespace pp = planetary_perception;

namespace {

class RoverFrames : public ::testing::Test {
 protected:
  RoverFrames() : listener_(buffer_) {}

  pp::Pose lookup(const std::string& target, const std::string& source) {
    auto T = pp::glue::lookupTransform(buffer_, target, source, ros::Time(0), ros::Duration(20.0));
    if (!T) ADD_FAILURE() << T.error();
    return T ? *T : pp::Pose::Identity();
  }

  tf2_ros::Buffer buffer_;
  tf2_ros::TransformListener listener_;
};

// Runs the node binary under another name against the test's master.
pp::testing::NodeRun runNode(const std::string& name) {
  return pp::testing::runNodeBinary(ROVER_FRAMES_BIN, "__name:=" + name);
}

XmlRpc::XmlRpcValue goodEntry() {
  XmlRpc::XmlRpcValue e;
  e["parent"] = std::string("base_link");
  e["child"] = std::string("cam");
  for (int i = 0; i < 3; ++i) {
    e["xyz_m"][i] = 0.0;
    e["rpy_rad"][i] = 0.0;
  }
  return e;
}

}  // namespace

TEST_F(RoverFrames, StereoBarMatchesHandComputedPose) {
  // fetch_camera_link: (0.40, 0, 1.00), pitched 25 deg down; the left optical frame 5 cm to its left.
  const double a = 25.0 * M_PI / 180.0;
  const pp::Pose T = lookup("base_link", "fetch_camera_left_optical_frame");
  EXPECT_NEAR((T.translation() - Eigen::Vector3d(0.40, 0.05, 1.00)).norm(), 0.0, 1e-9);
  // Optical z (forward) = the bar's x axis = (cos a, 0, -sin a); optical y (down) = (-sin a, 0, -cos a);
  // optical x (right) = -y of base_link.
  EXPECT_NEAR((T.linear().col(2) - Eigen::Vector3d(std::cos(a), 0, -std::sin(a))).norm(), 0.0, 1e-9);
  EXPECT_NEAR((T.linear().col(1) - Eigen::Vector3d(-std::sin(a), 0, -std::cos(a))).norm(), 0.0, 1e-9);
  EXPECT_NEAR((T.linear().col(0) - Eigen::Vector3d(0, -1, 0)).norm(), 0.0, 1e-9);
}

TEST_F(RoverFrames, StereoBaselineIsTenCentimetresAlongLeftX) {
  const pp::Pose T_left_right = lookup("fetch_camera_left_optical_frame", "fetch_camera_right_optical_frame");
  EXPECT_NEAR((T_left_right.translation() - Eigen::Vector3d(0.10, 0, 0)).norm(), 0.0, 1e-9);
  EXPECT_NEAR(pp::rotationAngle(T_left_right.linear()), 0.0, 1e-9);
}

TEST_F(RoverFrames, MastCameraLooksForwardAndDown) {
  const pp::Pose T = lookup("base_link", "mast_camera_optical_frame");
  EXPECT_NEAR((T.translation() - Eigen::Vector3d(0.30, 0, 1.80)).norm(), 0.0, 1e-9);
  EXPECT_NEAR((T.linear().col(2) - Eigen::Vector3d(1, 0, -1).normalized()).norm(), 0.0, 1e-9);
}

TEST(RoverFramesBadInput, WrongParameterStopsTheNodeNamingIt) {
  XmlRpc::XmlRpcValue frames;
  frames[0] = goodEntry();
  frames[0]["child"] = std::string("/cam");
  ros::param::set("/bad_child/frames", frames);
  const auto run = runNode("bad_child");
  EXPECT_EQ(run.exit_code, 1) << run.output;
  EXPECT_NE(run.output.find("'/bad_child/frames[0]/child'"), std::string::npos) << run.output;
}

TEST(RoverFramesBadInput, UnknownParameterStopsTheNode) {
  XmlRpc::XmlRpcValue frames;
  frames[0] = goodEntry();
  ros::param::set("/typo/frames", frames);
  ros::param::set("/typo/publish_rate", 10.0);
  const auto run = runNode("typo");
  EXPECT_EQ(run.exit_code, 1) << run.output;
  EXPECT_NE(run.output.find("unknown config key '/typo/publish_rate'"), std::string::npos) << run.output;
}

TEST(RoverFramesBadInput, MissingParametersStopTheNode) {
  const auto run = runNode("no_params");
  EXPECT_EQ(run.exit_code, 1) << run.output;
  EXPECT_NE(run.output.find("'/no_params/frames': missing"), std::string::npos) << run.output;
}

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_rover_frames");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}

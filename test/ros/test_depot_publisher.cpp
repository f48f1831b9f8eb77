// depot_publisher against a real master: its static tf equals the dataset's ground truth, and
// its Fetch pair is the dataset's images, byte for byte, with matching camera_info and one stamp.
#include <set>

#include <gtest/gtest.h>
#include <ros/ros.h>
#include <ros/topic.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <tf2_ros/transform_listener.h>
#include <opencv2/imgcodecs.hpp>

#include "node_runner.h"
#include "planetary_perception/ros/conversions.h"
#include "planetary_perception/ros/tf_lookup.h"
#include "planetary_perception/world/capture_grid.h"

namespace pp = planetary_perception;

namespace {

pp::world::CaptureDataset dataset() {
  std::string folder;
  ros::NodeHandle("~").getParam("dataset", folder);
  auto ds = pp::world::loadCaptureDataset(folder);
  if (!ds) ADD_FAILURE() << ds.error();
  return ds ? *ds : pp::world::CaptureDataset{};
}

pp::world::Capture capture(const pp::world::CaptureDataset& ds) {
  std::string id;
  ros::NodeHandle("~").getParam("fetch_capture", id);
  for (const auto& c : ds.captures)
    if (c.id == id) return c;
  ADD_FAILURE() << "no capture " << id;
  return {};
}

}  // namespace

TEST(DepotPublisher, StaticTfIsTheDatasetsGroundTruth) {
  const auto ds = dataset();
  tf2_ros::Buffer buffer;
  tf2_ros::TransformListener listener(buffer);
  auto tube = pp::glue::lookupTransform(buffer, "map", "tube_0", ros::Time(0), ros::Duration(20));
  ASSERT_TRUE(tube.ok()) << tube.error();
  EXPECT_TRUE(tube->isApprox(ds.scenes.at("sparse").T_map_tube, 1e-9));
  // References: distance 2 m, height 1.6 m, light all, sorted by view angle (0, 90, 180 here).
  std::vector<pp::world::Capture> refs;
  for (const auto& c : ds.captures)
    if (c.distance_m == 2.0 && c.light == "all") refs.push_back(c);
  ASSERT_EQ(refs.size(), 3u);
  for (std::size_t k = 0; k < refs.size(); ++k) {
    auto T =
        pp::glue::lookupTransform(buffer, "map", "m2020_camera_" + std::to_string(k), ros::Time(0), ros::Duration(5));
    ASSERT_TRUE(T.ok()) << T.error();
    EXPECT_TRUE(T->isApprox(refs[k].T_map_cam, 1e-9)) << k;
  }
  EXPECT_FALSE(buffer.canTransform("map", "m2020_camera_3", ros::Time(0)));
  auto truth = pp::glue::lookupTransform(buffer, "map", "fetch_camera_ground_truth", ros::Time(0), ros::Duration(5));
  ASSERT_TRUE(truth.ok());
  EXPECT_TRUE(truth->isApprox(capture(ds).T_map_cam, 1e-9));
}

TEST(DepotPublisher, FetchPairIsTheDatasetsImages) {
  const auto ds = dataset();
  const auto c = capture(ds);
  ros::NodeHandle nh;
  const auto left =
      ros::topic::waitForMessage<sensor_msgs::Image>("fetch_camera/left/image_rect", nh, ros::Duration(20));
  ASSERT_TRUE(left);
  const auto info =
      ros::topic::waitForMessage<sensor_msgs::CameraInfo>("fetch_camera/right/camera_info", nh, ros::Duration(20));
  ASSERT_TRUE(info);
  EXPECT_EQ(left->header.frame_id, "fetch_camera_left_optical_frame");
  EXPECT_EQ(info->header.frame_id, "fetch_camera_right_optical_frame");
  auto image = pp::glue::toCvImage(*left);
  ASSERT_TRUE(image.ok()) << image.error();
  const cv::Mat file = cv::imread(ds.path(c.left), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(image->size(), file.size());
  EXPECT_EQ(cv::norm(*image, file, cv::NORM_INF), 0.0);
  // camera_info is the rig's calibration: baseline from P of the right camera.
  EXPECT_EQ(info->width, static_cast<unsigned>(file.cols));
  EXPECT_NEAR(-info->P[3] / info->P[0], ds.rigs.at("grasshopper").baseline_m, 1e-9);
  // Left and right of one pair share a stamp: every right stamp seen is also a left stamp.
  std::set<ros::Time> left_stamps, right_stamps;
  ros::Subscriber sl = nh.subscribe<sensor_msgs::Image>(
      "fetch_camera/left/image_rect", 10,
      [&](const sensor_msgs::ImageConstPtr& m) { left_stamps.insert(m->header.stamp); });
  ros::Subscriber sr = nh.subscribe<sensor_msgs::Image>(
      "fetch_camera/right/image_rect", 10,
      [&](const sensor_msgs::ImageConstPtr& m) { right_stamps.insert(m->header.stamp); });
  const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(2.0);
  while (ros::WallTime::now() < until) {
    ros::spinOnce();
    ros::WallDuration(0.01).sleep();
  }
  sl.shutdown();
  sr.shutdown();
  ASSERT_GE(right_stamps.size(), 3u);
  std::size_t shared = 0;
  for (const auto& t : right_stamps) shared += left_stamps.count(t);
  EXPECT_GE(shared + 1, right_stamps.size());  // the last right may come before its left was seen
}

TEST(DepotPublisherBadInput, MissingDatasetOrCaptureStopsTheNodeNamingIt) {
  std::string folder;
  ros::NodeHandle("~").getParam("dataset", folder);
  ros::param::set("/no_data/dataset", std::string("/nonexistent/depot"));
  ros::param::set("/no_data/fetch_capture", std::string("x"));
  auto run = pp::testing::runNodeBinary(DEPOT_PUBLISHER_BIN, "__name:=no_data");
  EXPECT_EQ(run.exit_code, 1) << run.output;
  EXPECT_NE(run.output.find("/nonexistent/depot/index.yaml"), std::string::npos) << run.output;

  ros::param::set("/bad_capture/dataset", folder);
  ros::param::set("/bad_capture/fetch_capture", std::string("sparse_d999_a000_h160_all_grasshopper"));
  run = pp::testing::runNodeBinary(DEPOT_PUBLISHER_BIN, "__name:=bad_capture");
  EXPECT_EQ(run.exit_code, 1) << run.output;
  EXPECT_NE(run.output.find("'/bad_capture/fetch_capture'"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("sparse_d999_a000_h160_all_grasshopper"), std::string::npos) << run.output;
}

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_depot_publisher");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}

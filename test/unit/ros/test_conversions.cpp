#include <gtest/gtest.h>
#include <sensor_msgs/image_encodings.h>
#include <opencv2/imgproc.hpp>

#include "planetary_perception/ros/conversions.h"

using namespace planetary_perception;
using namespace planetary_perception::glue;

TEST(Conversions, PoseRoundTrip) {
  const Pose T = poseFromXyzRpy({1.5, -2.0, 0.25}, {0.3, -0.2, 2.9});
  const Pose back = toPose(toPoseMsg(T));
  EXPECT_TRUE(back.isApprox(T, 1e-12));
  EXPECT_TRUE(toPose(toTransformMsg(T)).isApprox(T, 1e-12));
  // Yaw 90 deg is the quaternion (0, 0, sin 45, cos 45).
  const geometry_msgs::Pose m = toPoseMsg(poseFromXyzRpy({0, 0, 0}, {0, 0, M_PI / 2}));
  EXPECT_NEAR(m.orientation.z, std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(m.orientation.w, std::sqrt(0.5), 1e-12);
}

TEST(Conversions, TransformStampedNamesParentAndChild) {
  const auto t = toTransformStamped(Pose::Identity(), "map", "tube_3", ros::Time(12.5));
  EXPECT_EQ(t.header.frame_id, "map");
  EXPECT_EQ(t.child_frame_id, "tube_3");
  EXPECT_EQ(t.header.stamp, ros::Time(12.5));
}

TEST(Conversions, PoseWithCovarianceRoundTripKeepsRowMajorOrder) {
  PoseWithCovariance p;
  p.pose = poseFromXyzRpy({1, 2, 3}, {0.1, 0.2, 0.3});
  for (int i = 0; i < 36; ++i) p.covariance(i / 6, i % 6) = i;
  const geometry_msgs::PoseWithCovariance msg = toPoseWithCovarianceMsg(p);
  EXPECT_EQ(msg.covariance[1], 1.0);  // row 0, column 1
  EXPECT_EQ(msg.covariance[6], 6.0);  // row 1, column 0
  const PoseWithCovariance back = toPoseWithCovariance(msg);
  EXPECT_EQ(back.covariance, p.covariance);
  EXPECT_TRUE(back.pose.isApprox(p.pose, 1e-12));
}

TEST(Conversions, TwistOverAPeriodRoundTripsAMove) {
  const Pose move = poseFromXyzRpy({0.03, -0.02, 0.1}, {0.05, -0.1, 0.6});
  const geometry_msgs::Twist twist = toTwistMsg(move, 2.0);
  EXPECT_TRUE(toPose(twist, 2.0).isApprox(move, 1e-9));
  // Integrated in small steps, the constant body twist makes the same move.
  Pose T = Pose::Identity();
  for (int i = 0; i < 100; ++i) T = T * toPose(twist, 0.02);
  EXPECT_TRUE(T.isApprox(move, 1e-9));
  // A pure translation is its velocity; no move, no twist.
  const geometry_msgs::Twist straight = toTwistMsg(makePose(Eigen::Matrix3d::Identity(), {0.2, 0, -0.4}), 0.5);
  EXPECT_NEAR(straight.linear.x, 0.4, 1e-12);
  EXPECT_NEAR(straight.linear.z, -0.8, 1e-12);
  EXPECT_EQ(toTwistMsg(Pose::Identity(), 1.0).angular.z, 0.0);
}

TEST(Conversions, CheckPoseMsgRejectsUninitialisedQuaternion) {
  geometry_msgs::Pose m;  // all zero: orientation (0, 0, 0, 0)
  EXPECT_FALSE(checkPoseMsg(m).ok());
  m.orientation.w = 1;
  EXPECT_TRUE(checkPoseMsg(m).ok());
  m.position.x = std::nan("");
  EXPECT_FALSE(checkPoseMsg(m).ok());
}

TEST(Conversions, CameraInfoRoundTrip) {
  CameraInfo info;
  info.camera_name = "fetch_camera_left_optical_frame";
  info.width = 1224;
  info.height = 1024;
  info.D = {-0.1, 0.01, 0.001, 0.002, 0.0};
  info.K << 800, 0, 612, 0, 801, 512, 0, 0, 1;
  info.R = poseFromXyzRpy({0, 0, 0}, {0.01, 0.02, 0.03}).linear();
  info.P << 790, 0, 610, -79, 0, 790, 515, 0, 0, 0, 1, 0;
  std_msgs::Header h;
  h.frame_id = "fetch_camera_left_optical_frame";
  const sensor_msgs::CameraInfo msg = toCameraInfoMsg(info, h);
  EXPECT_EQ(msg.K[2], 612.0);  // row-major: K[0][2] = cx
  EXPECT_EQ(msg.P[3], -79.0);
  const CameraInfo back = toCameraInfo(msg);
  EXPECT_EQ(back.K, info.K);
  EXPECT_EQ(back.R, info.R);
  EXPECT_EQ(back.P, info.P);
  EXPECT_EQ(back.D, info.D);
  EXPECT_EQ(back.width, info.width);
  EXPECT_EQ(back.camera_name, info.camera_name);
}

TEST(Conversions, ImageRoundTripAndEncodingConversion) {
  cv::Mat bgr(4, 6, CV_8UC3);
  for (int r = 0; r < bgr.rows; ++r)
    for (int c = 0; c < bgr.cols; ++c) bgr.at<cv::Vec3b>(r, c) = cv::Vec3b(r * 10, c * 20, 200);
  std_msgs::Header h;
  h.frame_id = "cam";
  const sensor_msgs::Image msg = toImageMsg(bgr, sensor_msgs::image_encodings::BGR8, h);
  EXPECT_EQ(msg.width, 6u);
  EXPECT_EQ(msg.header.frame_id, "cam");
  auto back = toCvImage(msg);
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(cv::norm(*back, bgr, cv::NORM_INF), 0.0);
  auto mono = toCvImage(msg, sensor_msgs::image_encodings::MONO8);
  ASSERT_TRUE(mono.ok());
  cv::Mat expected;
  cv::cvtColor(bgr, expected, cv::COLOR_BGR2GRAY);
  EXPECT_EQ(cv::norm(*mono, expected, cv::NORM_INF), 0.0);
}

TEST(Conversions, MalformedImagesFailWithAReason) {
  sensor_msgs::Image msg = toImageMsg(cv::Mat::zeros(4, 4, CV_8UC1), "mono8", {});
  msg.data.resize(10);  // truncated
  auto r = toCvImage(msg);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("10 bytes"), std::string::npos);
  EXPECT_FALSE(toCvImage(sensor_msgs::Image()).ok());
  msg = toImageMsg(cv::Mat::zeros(4, 4, CV_8UC1), "mono8", {});
  msg.encoding = "no_such_encoding";
  EXPECT_FALSE(toCvImage(msg, "bgr8").ok());
}

TEST(Conversions, CameraImagesBecomeMono8OrBgr8) {
  cv::Mat rgb(2, 3, CV_8UC3, cv::Scalar(10, 20, 30));
  auto bgr = toMono8OrBgr8(toImageMsg(rgb, "rgb8", {}));
  ASSERT_TRUE(bgr.ok()) << bgr.error();
  EXPECT_EQ(bgr->at<cv::Vec3b>(0, 0), cv::Vec3b(30, 20, 10));
  auto mono = toMono8OrBgr8(toImageMsg(cv::Mat::zeros(2, 3, CV_8UC1), "mono8", {}));
  ASSERT_TRUE(mono.ok());
  EXPECT_EQ(mono->type(), CV_8UC1);
  auto deep = toMono8OrBgr8(toImageMsg(cv::Mat::zeros(2, 3, CV_16UC1), "mono16", {}));
  ASSERT_FALSE(deep.ok());
  EXPECT_NE(deep.error().find("encoding 'mono16' is not supported (mono8, bgr8"), std::string::npos) << deep.error();
}

TEST(Conversions, ImagesOverTheSizeLimitFailNamingBoth) {
  const sensor_msgs::Image msg = toImageMsg(cv::Mat::zeros(30, 40, CV_8UC1), "mono8", {});
  EXPECT_TRUE(checkImageSize(msg, 1200).ok());
  EXPECT_TRUE(checkImageSize(msg, 0).ok());  // no limit
  const auto r = checkImageSize(msg, 1199);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("40x30 (1200 px), more than max_image_px (1199)"), std::string::npos) << r.error();
}

TEST(Conversions, PointCloudRoundTrip) {
  pcl::PointCloud<pcl::PointXYZRGB> cloud;
  for (int i = 0; i < 5; ++i) {
    pcl::PointXYZRGB p;
    p.x = i;
    p.y = -i * 0.5f;
    p.z = 2.0f;
    p.r = 10 * i;
    p.g = 20;
    p.b = 255;
    cloud.push_back(p);
  }
  std_msgs::Header h;
  h.frame_id = "map";
  const sensor_msgs::PointCloud2 msg = toPointCloud2(cloud, h);
  EXPECT_EQ(msg.header.frame_id, "map");
  auto back = toPclRgb(msg);
  ASSERT_TRUE(back.ok()) << back.error();
  ASSERT_EQ(back->size(), cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    EXPECT_EQ((*back)[i].x, cloud[i].x);
    EXPECT_EQ((*back)[i].y, cloud[i].y);
    EXPECT_EQ((*back)[i].r, cloud[i].r);
  }
  auto xyz = toPcl(msg);
  ASSERT_TRUE(xyz.ok());
  EXPECT_EQ((*xyz)[4].x, 4.0f);
  // An XYZ cloud has no colour to read.
  EXPECT_NE(toPclRgb(toPointCloud2(*xyz, h)).error().find("'rgb'"), std::string::npos);
  sensor_msgs::PointCloud2 truncated = msg;
  truncated.data.resize(truncated.data.size() / 2);
  EXPECT_FALSE(toPcl(truncated).ok());
}

// Points from disparity on analytic scenes (a plane and a box in front of a wall), the stride and
// depth limits, colour, the map-frame transform, and PCD / PLY round trips.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>

#include "planetary_perception/common/se3.h"
#include "planetary_perception/dense_mapping/cloud.h"

namespace planetary_perception::dense_mapping {
namespace {

namespace fs = std::filesystem;

// cx_right differs from cx_left, so that the disparity offset is exercised.
StereoCamera camera() { return StereoCamera(PinholeCamera(400, 420, 159.5, 119.5, 320, 240), 0.2, 155.5); }

cv::Mat disparityOfDepth(const StereoCamera& cam, const cv::Mat& depth) {
  cv::Mat d(depth.size(), CV_32FC1);
  for (int v = 0; v < depth.rows; ++v)
    for (int u = 0; u < depth.cols; ++u)
      d.at<float>(v, u) = static_cast<float>(cam.disparityFromDepth(depth.at<float>(v, u)));
  return d;
}

CloudOptions everyPixel() {
  CloudOptions o;
  o.stride = 1;
  return o;
}

TEST(DenseCloud, PlaneAtKnownDepth) {
  const StereoCamera cam = camera();
  const cv::Mat d = disparityOfDepth(cam, cv::Mat(240, 320, CV_32FC1, cv::Scalar(5.0)));
  const Cloud cloud = disparityToCloud(d, cv::Mat(240, 320, CV_8UC1, cv::Scalar(90)), cam, everyPixel());
  ASSERT_EQ(cloud.size(), 320u * 240u);
  for (const Point& p : cloud) EXPECT_NEAR(p.z, 5.0, 1e-4);
  // Pixel (u, v) = (10, 200) is the point 200 * 320 + 10, and triangulates as the camera model does.
  const Point& p = cloud[200 * 320 + 10];
  const auto q = cam.triangulate(Eigen::Vector2d(10, 200), d.at<float>(200, 10));
  ASSERT_TRUE(q);
  EXPECT_NEAR(p.x, q->x(), 1e-4);
  EXPECT_NEAR(p.y, q->y(), 1e-4);
  EXPECT_NEAR(p.x, (10 - 159.5) * 5.0 / 400, 1e-4);
  EXPECT_NEAR(p.y, (200 - 119.5) * 5.0 / 420, 1e-4);
  EXPECT_EQ(p.r, 90);
  EXPECT_EQ(p.g, 90);
  EXPECT_EQ(p.b, 90);
}

TEST(DenseCloud, BoxInFrontOfAWall) {
  const StereoCamera cam = camera();
  cv::Mat depth(240, 320, CV_32FC1, cv::Scalar(8.0));
  depth(cv::Rect(100, 60, 80, 50)).setTo(3.0);
  const Cloud cloud =
      disparityToCloud(disparityOfDepth(cam, depth), cv::Mat(240, 320, CV_8UC1, cv::Scalar(0)), cam, everyPixel());
  ASSERT_EQ(cloud.size(), 320u * 240u);
  int front = 0;
  for (const Point& p : cloud) {
    const bool near = std::abs(p.z - 3.0) < 1e-3;
    EXPECT_TRUE(near || std::abs(p.z - 8.0) < 1e-3) << p.z;
    if (!near) continue;
    ++front;
    // The box's face spans u in [100, 180), v in [60, 110) at 3 m.
    EXPECT_GE(p.x, (100 - 159.5) * 3.0 / 400 - 1e-4);
    EXPECT_LT(p.x, (180 - 159.5) * 3.0 / 400);
    EXPECT_GE(p.y, (60 - 119.5) * 3.0 / 420 - 1e-4);
    EXPECT_LT(p.y, (110 - 119.5) * 3.0 / 420);
  }
  EXPECT_EQ(front, 80 * 50);
}

TEST(DenseCloud, StrideUnknownAndDepthLimits) {
  const StereoCamera cam = camera();
  cv::Mat d = disparityOfDepth(cam, cv::Mat(240, 320, CV_32FC1, cv::Scalar(4.0)));
  const cv::Mat grey(240, 320, CV_8UC1, cv::Scalar(0));
  CloudOptions o;
  o.stride = 3;
  EXPECT_EQ(disparityToCloud(d, grey, cam, o).size(), 107u * 80u);  // ceil(320 / 3) * 240 / 3
  d.at<float>(0, 0) = 0;
  d.at<float>(0, 3) = std::numeric_limits<float>::quiet_NaN();
  d.at<float>(3, 0) = -2;
  d.at<float>(1, 1) = 0;  // not sampled at stride 3
  EXPECT_EQ(disparityToCloud(d, grey, cam, o).size(), 107u * 80u - 3);
  o.max_depth_m = 3.5;
  EXPECT_TRUE(disparityToCloud(d, grey, cam, o).empty());
  o.max_depth_m = 12;
  o.min_depth_m = 4.5;
  EXPECT_TRUE(disparityToCloud(d, grey, cam, o).empty());
  // A disparity at or below the cameras' cx offset is at or beyond infinity.
  const cv::Mat far(240, 320, CV_32FC1, cv::Scalar(4.0));  // offset 159.5 - 155.5 = 4 px
  EXPECT_TRUE(disparityToCloud(far, grey, cam, CloudOptions()).empty());
}

TEST(DenseCloud, ColourIsBgr) {
  const StereoCamera cam = camera();
  const cv::Mat d = disparityOfDepth(cam, cv::Mat(240, 320, CV_32FC1, cv::Scalar(5.0)));
  const Cloud cloud = disparityToCloud(d, cv::Mat(240, 320, CV_8UC3, cv::Scalar(10, 20, 30)), cam, CloudOptions());
  ASSERT_FALSE(cloud.empty());
  EXPECT_EQ(cloud[0].b, 10);
  EXPECT_EQ(cloud[0].g, 20);
  EXPECT_EQ(cloud[0].r, 30);
}

TEST(DenseCloud, OptionsProblemNamesTheField) {
  CloudOptions o;
  EXPECT_EQ(o.problem(), "");
  o.stride = 0;
  EXPECT_NE(o.problem().find("stride"), std::string::npos);
  o = CloudOptions();
  o.max_depth_m = 0.1;
  EXPECT_NE(o.problem().find("max_depth_m"), std::string::npos);
  o = CloudOptions();
  o.min_depth_m = -1;
  EXPECT_NE(o.problem().find("min_depth_m"), std::string::npos);
}

TEST(DenseCloud, TransformedMovesPointsKeepsColour) {
  Cloud c;
  Point p;
  p.x = 1;
  p.y = 2;
  p.z = 3;
  p.r = 7;
  c.push_back(p);
  const Pose T = poseFromXyzRpy(Eigen::Vector3d(10, 0, 0), Eigen::Vector3d(0, 0, M_PI / 2));
  const Cloud t = transformed(c, T);
  ASSERT_EQ(t.size(), 1u);
  EXPECT_NEAR(t[0].x, 10 - 2, 1e-5);
  EXPECT_NEAR(t[0].y, 1, 1e-5);
  EXPECT_NEAR(t[0].z, 3, 1e-5);
  EXPECT_EQ(t[0].r, 7);
}

Cloud smallCloud() {
  Cloud c;
  for (int i = 0; i < 50; ++i) {
    Point p;
    p.x = 0.1f * i;
    p.y = -0.05f * i;
    p.z = 1.0f + 0.01f * i;
    p.r = static_cast<std::uint8_t>(i);
    p.g = static_cast<std::uint8_t>(2 * i);
    p.b = static_cast<std::uint8_t>(255 - i);
    c.push_back(p);
  }
  return c;
}

TEST(DenseCloud, PcdAndPlyRoundTrips) {
  const fs::path dir = fs::temp_directory_path() / "pp_test_dense_cloud";
  fs::create_directories(dir);
  const Cloud c = smallCloud();
  for (const char* name : {"cloud.pcd", "cloud.ply"}) {
    const std::string path = (dir / name).string();
    const Status st = writeCloud(c, path);
    ASSERT_TRUE(st) << st.error();
    const auto back = readCloud(path);
    ASSERT_TRUE(back) << back.error();
    ASSERT_EQ(back->size(), c.size()) << name;
    for (std::size_t i = 0; i < c.size(); ++i) {
      EXPECT_FLOAT_EQ((*back)[i].x, c[i].x);
      EXPECT_FLOAT_EQ((*back)[i].y, c[i].y);
      EXPECT_FLOAT_EQ((*back)[i].z, c[i].z);
      EXPECT_EQ((*back)[i].r, c[i].r) << name;
      EXPECT_EQ((*back)[i].g, c[i].g) << name;
      EXPECT_EQ((*back)[i].b, c[i].b) << name;
    }
  }
  fs::remove_all(dir);
}

TEST(DenseCloud, WriteAndReadFailuresNameThePath) {
  const std::string missing_dir = (fs::temp_directory_path() / "pp_no_such_dir" / "x" / "cloud.pcd").string();
  const Status st = writeCloud(smallCloud(), missing_dir);
  ASSERT_FALSE(st);
  EXPECT_NE(st.error().find(missing_dir), std::string::npos);
  const Status ext = writeCloud(smallCloud(), (fs::temp_directory_path() / "cloud.xyz").string());
  ASSERT_FALSE(ext);
  EXPECT_NE(ext.error().find(".xyz"), std::string::npos);
  const auto none = readCloud(missing_dir);
  ASSERT_FALSE(none);
  EXPECT_NE(none.error().find(missing_dir), std::string::npos);
}

}  // namespace
}  // namespace planetary_perception::dense_mapping

#include <cmath>

#include <gtest/gtest.h>

#include "planetary_perception/common/camera_model.h"

using namespace planetary_perception;

namespace {

// A rectified 1224x1024 pair, 10 cm baseline (the half-resolution "grasshopper" rig).
CameraInfo rectified(double fx, double cx, double tx) {
  CameraInfo info;
  info.camera_name = "test";
  info.width = 1224;
  info.height = 1024;
  info.D = std::vector<double>(5, 0.0);
  info.K << fx, 0, cx, 0, fx, 512, 0, 0, 1;
  info.P << fx, 0, cx, tx, 0, fx, 512, 0, 0, 0, 1, 0;
  return info;
}

}  // namespace

TEST(PinholeCamera, ProjectsAKnownPoint) {
  const PinholeCamera cam(500, 400, 320, 240, 640, 480);
  // (0.2, -0.1, 2): u = 500 * 0.1 + 320 = 370, v = 400 * -0.05 + 240 = 220.
  auto px = cam.project({0.2, -0.1, 2.0});
  ASSERT_TRUE(px.has_value());
  EXPECT_NEAR(px->x(), 370.0, 1e-12);
  EXPECT_NEAR(px->y(), 220.0, 1e-12);
  EXPECT_TRUE(cam.contains(*px));
  EXPECT_FALSE(cam.project({0, 0, -1}).has_value());
  EXPECT_FALSE(cam.project({0, 0, 0}).has_value());
}

TEST(PinholeCamera, UnprojectInvertsProjectWithDistortion) {
  const PinholeCamera cam(600, 600, 330, 245, 640, 480, {-0.28, 0.07, 0.0002, -0.0001, 0.0});
  for (double x = -0.5; x <= 0.5; x += 0.25)
    for (double y = -0.35; y <= 0.35; y += 0.175) {
      const Eigen::Vector3d p(x, y, 1.0);
      auto px = cam.project(p * 3.0);
      ASSERT_TRUE(px.has_value());
      EXPECT_NEAR((cam.unproject(*px) - p).norm(), 0.0, 1e-9) << x << " " << y;
      EXPECT_NEAR((cam.unproject(*px, 3.0) - p * 3.0).norm(), 0.0, 1e-8);
    }
}

TEST(PinholeCamera, PlumbBobDistortionByHand) {
  // k1 = 0.1 only: a normalised point (0.5, 0) moves to 0.5 * (1 + 0.1 * 0.25) = 0.5125,
  // so u = 100 * 0.5125 + 50 = 101.25.
  const PinholeCamera cam(100, 100, 50, 50, 100, 100, {0.1, 0, 0, 0, 0});
  auto px = cam.project({0.5, 0.0, 1.0});
  ASSERT_TRUE(px.has_value());
  EXPECT_NEAR(px->x(), 101.25, 1e-12);
  EXPECT_NEAR(px->y(), 50.0, 1e-12);
}

TEST(PinholeCamera, FromCameraInfoRejectsBadCalibration) {
  CameraInfo info = rectified(800, 612, 0);
  EXPECT_TRUE(PinholeCamera::fromCameraInfo(info).ok());
  info.K(0, 0) = 0;
  EXPECT_FALSE(PinholeCamera::fromCameraInfo(info).ok());
  info = rectified(800, 612, 0);
  info.D = {0.1, 0.2};
  EXPECT_NE(PinholeCamera::fromCameraInfo(info).error().find("5 distortion"), std::string::npos);
  info = rectified(800, 612, 0);
  info.width = 0;
  EXPECT_FALSE(PinholeCamera::fromCameraInfo(info).ok());
  info = rectified(800, 612, 0);
  info.distortion_model = "fisheye_magic";
  EXPECT_NE(PinholeCamera::fromCameraInfo(info).error().find("fisheye_magic"), std::string::npos);
}

TEST(StereoCamera, DepthAndDisparityByHand) {
  // f = 800 px, B = 0.1 m: a point 2 m ahead has disparity 800 * 0.1 / 2 = 40 px.
  auto stereo = StereoCamera::fromCameraInfo(rectified(800, 612, 0), rectified(800, 612, -80));
  ASSERT_TRUE(stereo.ok()) << stereo.error();
  EXPECT_NEAR(stereo->baseline(), 0.1, 1e-12);
  auto sp = stereo->project({0.3, 0.1, 2.0});
  ASSERT_TRUE(sp.has_value());
  EXPECT_NEAR(sp->left.x(), 800 * 0.15 + 612, 1e-12);
  EXPECT_NEAR(sp->left.y(), 800 * 0.05 + 512, 1e-12);
  EXPECT_NEAR(sp->disparity(), 40.0, 1e-12);
  EXPECT_NEAR(stereo->depthFromDisparity(40.0), 2.0, 1e-12);
  EXPECT_NEAR(stereo->disparityFromDepth(2.0), 40.0, 1e-12);
  auto p = stereo->triangulate(sp->left, sp->disparity());
  ASSERT_TRUE(p.has_value());
  EXPECT_NEAR((*p - Eigen::Vector3d(0.3, 0.1, 2.0)).norm(), 0.0, 1e-12);
  EXPECT_FALSE(stereo->triangulate(sp->left, -5.0).has_value());
}

TEST(StereoCamera, DifferentPrincipalPointsShiftDisparity) {
  // cx_right = cx_left - 10 (Middlebury's doffs): disparity at 2 m is 40 + 10 = 50 px.
  auto stereo = StereoCamera::fromCameraInfo(rectified(800, 612, 0), rectified(800, 602, -80));
  ASSERT_TRUE(stereo.ok());
  auto sp = stereo->project({0.0, 0.0, 2.0});
  ASSERT_TRUE(sp.has_value());
  EXPECT_NEAR(sp->disparity(), 50.0, 1e-12);
  EXPECT_NEAR(stereo->depthFromDisparity(50.0), 2.0, 1e-12);
  EXPECT_NEAR(stereo->right().cx(), 602.0, 1e-12);
}

TEST(StereoCamera, RejectsPairsThatAreNotRectified) {
  EXPECT_FALSE(StereoCamera::fromCameraInfo(rectified(800, 612, 0), rectified(810, 612, -80)).ok());
  EXPECT_NE(StereoCamera::fromCameraInfo(rectified(800, 612, 0), rectified(800, 612, 80)).error().find("baseline"),
            std::string::npos);
  EXPECT_FALSE(StereoCamera::fromCameraInfo(rectified(800, 612, 0), rectified(800, 612, 0)).ok());
}

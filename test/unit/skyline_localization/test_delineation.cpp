#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "planetary_perception/skyline_localization/delineation.h"

namespace sk = planetary_perception::skyline;
using planetary_perception::PinholeCamera;

namespace {

constexpr double kDeg = M_PI / 180;

struct Scene {
  cv::Mat image, mask;
  std::vector<int> skyline_row;  // first terrain row per column, -1: none
};

/// Sky (bright, 255 in the mask) above a wavy skyline, terrain (dark) below; the first 10 columns
/// all sky, the last 10 all terrain.
Scene wavy(int w, int h) {
  Scene s{cv::Mat(h, w, CV_8UC1, cv::Scalar(200)), cv::Mat(h, w, CV_8UC1, cv::Scalar(255)), {}};
  for (int u = 0; u < w; ++u) {
    int row = static_cast<int>(h / 2 + 20 * std::sin(u * 0.05));
    if (u < 10) row = h;
    if (u >= w - 10) row = 0;
    s.skyline_row.push_back(row > 0 && row < h ? row : -1);
    for (int v = row; v < h; ++v) s.image.at<std::uint8_t>(v, u) = 80, s.mask.at<std::uint8_t>(v, u) = 0;
  }
  return s;
}

TEST(Delineation, HighestTerrainBelowSkyPerColumnWithFullConfidence) {
  const PinholeCamera cam(300, 300, 159.5, 99.5, 320, 200);
  Scene s = wavy(320, 200);
  const auto sky = sk::delineate(s.image, s.mask, cam, sk::levelledFromOptical(0, 0));
  ASSERT_TRUE(sky) << sky.error();
  EXPECT_EQ(sky->columns_all_sky, 10);
  EXPECT_EQ(sky->columns_all_terrain, 10);
  ASSERT_EQ(sky->points.size(), 300u);
  for (const auto& p : sky->points) {
    const int u = static_cast<int>(p.pixel.x);
    EXPECT_FLOAT_EQ(p.pixel.y, s.skyline_row[u] - 0.5f);
    EXPECT_DOUBLE_EQ(p.confidence, 1.0);  // 120 levels of contrast, more than the full 40
    // Level camera: elevation and azimuth straight from the pinhole model.
    EXPECT_NEAR(p.elevation_rad, std::atan2(cam.cy() - p.pixel.y, std::hypot(cam.fx(), u - cam.cx())), 1e-9);
    EXPECT_NEAR(p.yaw_offset_rad, -std::atan2(u - cam.cx(), cam.fx()), 1e-9);
  }
}

TEST(Delineation, PitchRollAndTfOrientationsAgree) {
  const PinholeCamera cam(300, 300, 159.5, 99.5, 320, 200);
  // The principal point of a camera pitched up 5 degrees looks 5 degrees up.
  const Eigen::Vector3d axis = sk::levelledFromOptical(5 * kDeg, 0) * Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(std::atan2(axis.z(), axis.x()), 5 * kDeg, 1e-12);
  EXPECT_NEAR(axis.y(), 0, 1e-12);
  // Rolled + (top to the right): the image's right edge looks lower.
  const Eigen::Matrix3d R = sk::levelledFromOptical(0, 10 * kDeg);
  EXPECT_LT((R * cam.unproject(Eigen::Vector2d(319, 99.5))).z(), -0.05);
  // From a world orientation with a heading: the same levelled rotation and that heading.
  const Eigen::Matrix3d R_world = Eigen::AngleAxisd(40 * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
                                  sk::levelledFromOptical(3 * kDeg, -2 * kDeg);
  double heading = 0;
  EXPECT_TRUE(sk::levelledFromOptical(R_world, &heading).isApprox(sk::levelledFromOptical(3 * kDeg, -2 * kDeg), 1e-12));
  EXPECT_NEAR(heading, 40 * kDeg, 1e-12);
}

TEST(Delineation, DbscanDropsSpecksOfTerrainInTheSky) {
  const PinholeCamera cam(300, 300, 159.5, 99.5, 320, 200);
  Scene s = wavy(320, 200);
  cv::rectangle(s.mask, cv::Rect(100, 10, 2, 3), cv::Scalar(0), cv::FILLED);  // a 2 x 3 speck high in the sky
  cv::rectangle(s.image, cv::Rect(100, 10, 2, 3), cv::Scalar(80), cv::FILLED);
  sk::DelineationOptions raw;
  raw.dbscan = false;
  const auto noisy = sk::delineate(s.image, s.mask, cam, sk::levelledFromOptical(0, 0), raw);
  const auto clean = sk::delineate(s.image, s.mask, cam, sk::levelledFromOptical(0, 0));
  ASSERT_TRUE(noisy && clean);
  auto rowAt = [](const sk::Skyline& k, int u) {
    for (const auto& p : k.points)
      if (static_cast<int>(p.pixel.x) == u) return p.pixel.y;
    return -1.0f;
  };
  EXPECT_FLOAT_EQ(rowAt(*noisy, 100), 9.5f);  // without cleanup the speck is taken as the skyline
  EXPECT_FLOAT_EQ(rowAt(*clean, 100), s.skyline_row[100] - 0.5f);
  EXPECT_EQ(clean->removed_by_dbscan, 2);
  EXPECT_EQ(clean->points.size(), 300u);
}

TEST(Delineation, SnappingMovesACoarseMaskEdgeToTheImagesSkyline) {
  const PinholeCamera cam(300, 300, 159.5, 99.5, 320, 200);
  Scene s = wavy(320, 200);
  // A network's mask: the edge 6 rows too low in the left half, 4 too high in the right half.
  cv::Mat coarse = s.mask.clone();
  for (int u = 0; u < 320; ++u) {
    const int row = s.skyline_row[u];
    if (row < 0) continue;
    const int shifted = u < 160 ? row + 6 : row - 4;
    for (int v = 0; v < 200; ++v) coarse.at<std::uint8_t>(v, u) = v < shifted ? 255 : 0;
  }
  sk::DelineationOptions snap;
  snap.snap_px = 8;
  const auto raw = sk::delineate(s.image, coarse, cam, sk::levelledFromOptical(0, 0));
  const auto fixed = sk::delineate(s.image, coarse, cam, sk::levelledFromOptical(0, 0), snap);
  ASSERT_TRUE(raw && fixed);
  ASSERT_EQ(fixed->points.size(), raw->points.size());
  for (std::size_t i = 0; i < fixed->points.size(); ++i) {
    const int u = static_cast<int>(fixed->points[i].pixel.x);
    EXPECT_FLOAT_EQ(fixed->points[i].pixel.y, s.skyline_row[u] - 0.5f) << u;
    EXPECT_NE(raw->points[i].pixel.y, fixed->points[i].pixel.y);
  }
}

TEST(Delineation, ConfidenceFallsOnAHazySkyline) {
  const PinholeCamera cam(300, 300, 159.5, 99.5, 320, 200);
  Scene s = wavy(320, 200);
  // Haze over the right half: sky and terrain almost alike there.
  for (int v = 0; v < 200; ++v)
    for (int u = 160; u < 310; ++u) s.image.at<std::uint8_t>(v, u) = s.mask.at<std::uint8_t>(v, u) ? 130 : 122;
  const auto sky = sk::delineate(s.image, s.mask, cam, sk::levelledFromOptical(0, 0));
  ASSERT_TRUE(sky);
  for (const auto& p : sky->points) EXPECT_DOUBLE_EQ(p.confidence, p.pixel.x < 160 ? 1.0 : 8.0 / 40) << p.pixel.x;
  EXPECT_LT(sky->meanConfidence(), 0.7);
}

TEST(Delineation, MismatchedSizesAreRefusedNamingThem) {
  const PinholeCamera cam(300, 300, 159.5, 99.5, 320, 200);
  const Scene s = wavy(320, 200);
  cv::Mat small;
  cv::resize(s.mask, small, cv::Size(160, 100), 0, 0, cv::INTER_NEAREST);
  const auto r = sk::delineate(s.image, small, cam, Eigen::Matrix3d::Identity());
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("160x100"), std::string::npos) << r.error();
  EXPECT_NE(r.error().find("320x200"), std::string::npos);
  const PinholeCamera other(300, 300, 319.5, 239.5, 640, 480);
  EXPECT_NE(sk::delineate(s.image, s.mask, other, Eigen::Matrix3d::Identity()).error().find("camera_info"),
            std::string::npos);
  EXPECT_FALSE(sk::delineate(cv::Mat(), s.mask, cam, Eigen::Matrix3d::Identity()));
  // Labels: only the sky label counts as sky.
  const cv::Mat labels = (cv::Mat_<std::uint8_t>(1, 3) << 3, 0, 1);
  EXPECT_EQ(cv::countNonZero(sk::skyMask(labels, 3)), 1);
  EXPECT_EQ(cv::countNonZero(sk::skyMask(labels, -1)), 2);
}

}  // namespace

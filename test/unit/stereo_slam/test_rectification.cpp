// Raw pairs rectified from their ROS calibration: a dot seen by a distorted, rotated raw camera
// lands on the rectified pixel of its ray; wrong sizes and bad calibrations are refused.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>

#include "planetary_perception/common/se3.h"
#include "planetary_perception/stereo_slam/rectification.h"

namespace planetary_perception::stereo_slam {
namespace {

// A EuRoC-like pair: raw K and plumb_bob D, each camera rotated by R into the common rectified
// frame, P of the rectified pair (right P(0,3) = -fx * baseline).
std::pair<CameraInfo, CameraInfo> calibration() {
  CameraInfo l, r;
  for (CameraInfo* c : {&l, &r}) {
    c->width = 752;
    c->height = 480;
    c->distortion_model = "plumb_bob";
    c->D = {-0.28, 0.07, 0.0002, 0.00002, 0};
    c->K << 458.6, 0, 367.2, 0, 457.3, 248.4, 0, 0, 1;
    c->P << 435.2, 0, 367.5, 0, 0, 435.2, 252.2, 0, 0, 0, 1, 0;
  }
  l.R = expSO3(Eigen::Vector3d(0.01, -0.02, 0.005));
  r.R = expSO3(Eigen::Vector3d(0.008, -0.018, 0.004));
  r.P(0, 3) = -435.2 * 0.11;
  return {l, r};
}

TEST(StereoRectifier, PutsARawDotOnItsRectifiedPixel) {
  const auto [li, ri] = calibration();
  auto rect = StereoRectifier::create(li, ri);
  ASSERT_TRUE(rect.ok()) << rect.error();
  EXPECT_NEAR(rect->camera().baseline(), 0.11, 1e-9);
  EXPECT_NEAR(rect->camera().left().fx(), 435.2, 1e-9);
  EXPECT_TRUE(rect->leftRectification().isApprox(li.R));
  cv::Mat K, D(li.D, true);
  cv::eigen2cv(li.K, K);
  for (const cv::Point2d target : {cv::Point2d(367.5, 252.2), cv::Point2d(100, 80), cv::Point2d(650, 400)}) {
    // The ray of the rectified pixel, in the raw camera (x_raw = R^T x_rect), projected with distortion.
    const Eigen::Vector3d ray_rect((target.x - 367.5) / 435.2, (target.y - 252.2) / 435.2, 1.0);
    const Eigen::Vector3d ray_raw = li.R.transpose() * ray_rect;
    std::vector<cv::Point2d> raw_px;
    cv::projectPoints(std::vector<cv::Point3d>{{ray_raw.x(), ray_raw.y(), ray_raw.z()}}, cv::Vec3d(0, 0, 0),
                      cv::Vec3d(0, 0, 0), K, D, raw_px);
    cv::Mat raw = cv::Mat::zeros(480, 752, CV_8UC1);
    cv::circle(raw, cv::Point(cvRound(raw_px[0].x * 16), cvRound(raw_px[0].y * 16)), 2 * 16, cv::Scalar(255),
               cv::FILLED, cv::LINE_AA, 4);
    auto out = rect->rectify(raw, raw);
    ASSERT_TRUE(out.ok()) << out.error();
    cv::Mat blurred;
    cv::GaussianBlur(out->first, blurred, cv::Size(7, 7), 0);
    cv::Point peak;
    cv::minMaxLoc(blurred, nullptr, nullptr, nullptr, &peak);
    EXPECT_NEAR(peak.x, target.x, 1.5) << "raw dot at " << raw_px[0];
    EXPECT_NEAR(peak.y, target.y, 1.5) << "raw dot at " << raw_px[0];
  }
}

TEST(StereoRectifier, RefusesWrongSizesAndBadCalibrations) {
  auto [li, ri] = calibration();
  auto rect = StereoRectifier::create(li, ri);
  ASSERT_TRUE(rect.ok());
  EXPECT_NE(rect->rectify(cv::Mat::zeros(240, 376, CV_8UC1), cv::Mat::zeros(240, 376, CV_8UC1)).error().find("376x240"),
            std::string::npos);
  CameraInfo nan = li;
  nan.K(0, 0) = std::nan("");
  EXPECT_NE(StereoRectifier::create(nan, ri).error().find("left camera_info"), std::string::npos);
  CameraInfo other = ri;
  other.P(1, 1) = 400;  // not a rectified pair
  EXPECT_NE(StereoRectifier::create(li, other).error().find("not a stereo pair"), std::string::npos);
}

}  // namespace
}  // namespace planetary_perception::stereo_slam

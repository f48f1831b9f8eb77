// Rectification of a raw stereo pair from its ROS calibration: each camera's camera_info holds K
// and D of the raw camera and R, P of the rectified one (as camera_calibration writes them), and
// the maps are what image_proc's rectify computes per camera (cv::initUndistortRectifyMap).
#pragma once

#include <utility>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "planetary_perception/common/camera_model.h"
#include "planetary_perception/common/result.h"

namespace planetary_perception::stereo_slam {

class StereoRectifier {
 public:
  /// Fails when a calibration is unusable (CameraInfo::problem) or P does not make a rectified pair.
  static Result<StereoRectifier> create(const CameraInfo& left, const CameraInfo& right);

  /// The rectified pair (from the P matrices).
  const StereoCamera& camera() const { return camera_; }
  /// The rectified left optical frame in the raw one's: x_raw = R^T x_rect, i.e. T_raw_rect = [R^T | 0].
  const Eigen::Matrix3d& leftRectification() const { return R_left_; }
  /// Both images rectified (bilinear); fails when their size is not the calibration's.
  Result<std::pair<cv::Mat, cv::Mat>> rectify(const cv::Mat& left, const cv::Mat& right) const;

 private:
  StereoRectifier(StereoCamera camera, Eigen::Matrix3d R_left) : camera_(std::move(camera)), R_left_(R_left) {}
  StereoCamera camera_;
  Eigen::Matrix3d R_left_;
  cv::Mat map_x_[2], map_y_[2];
  cv::Size size_;
};

}  // namespace planetary_perception::stereo_slam

#include "planetary_perception/stereo_slam/rectification.h"

#include <string>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>

namespace planetary_perception::stereo_slam {

Result<StereoRectifier> StereoRectifier::create(const CameraInfo& left, const CameraInfo& right) {
  using R = Result<StereoRectifier>;
  if (const std::string p = left.problem(); !p.empty()) return R::failure("left camera_info: " + p);
  if (const std::string p = right.problem(); !p.empty()) return R::failure("right camera_info: " + p);
  if (left.width != right.width || left.height != right.height)
    return R::failure("the left and right calibrations are for different image sizes");
  auto camera = StereoCamera::fromCameraInfo(left, right);
  if (!camera) return R::failure("not a stereo pair: " + camera.error());
  StereoRectifier r(camera.value(), left.R);
  r.size_ = cv::Size(left.width, left.height);
  int i = 0;
  for (const CameraInfo* info : {&left, &right}) {
    cv::Mat K, Rm, P, D(info->D, true);
    cv::eigen2cv(info->K, K);
    cv::eigen2cv(info->R, Rm);
    const Eigen::Matrix3d P3 = info->P.leftCols<3>();
    cv::eigen2cv(P3, P);
    // Fixed-point maps: remap is about twice as fast with them, and this runs on every pair.
    cv::initUndistortRectifyMap(K, D.reshape(1, 1), Rm, P, r.size_, CV_16SC2, r.map_x_[i], r.map_y_[i]);
    ++i;
  }
  return R::success(std::move(r));
}

Result<std::pair<cv::Mat, cv::Mat>> StereoRectifier::rectify(const cv::Mat& left, const cv::Mat& right) const {
  using R = Result<std::pair<cv::Mat, cv::Mat>>;
  if (left.size() != size_ || right.size() != size_)
    return R::failure("raw images are " + std::to_string(left.cols) + "x" + std::to_string(left.rows) + " and " +
                      std::to_string(right.cols) + "x" + std::to_string(right.rows) + ", the calibration " +
                      std::to_string(size_.width) + "x" + std::to_string(size_.height));
  std::pair<cv::Mat, cv::Mat> out;
  cv::remap(left, out.first, map_x_[0], map_y_[0], cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  cv::remap(right, out.second, map_x_[1], map_y_[1], cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  return R::success(std::move(out));
}

}  // namespace planetary_perception::stereo_slam

// Pinhole and rectified-stereo camera models, ROS-free mirrors of sensor_msgs/CameraInfo.
// Points are in the camera's optical frame (REP 103: z forward, x right, y down), metres;
// pixels are (u right, v down) with (0, 0) the centre of the top-left pixel, as in OpenCV and ROS.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "planetary_perception/common/result.h"

namespace planetary_perception {

/// The calibration fields of sensor_msgs/CameraInfo (no header, no binning or ROI).
struct CameraInfo {
  std::string camera_name;
  int width = 0;
  int height = 0;
  std::string distortion_model = "plumb_bob";  ///< "plumb_bob" (k1 k2 p1 p2 k3) or "rational_polynomial" (8)
  std::vector<double> D;                       ///< distortion coefficients; empty or zeros = none
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();                      ///< rectification rotation
  Eigen::Matrix<double, 3, 4> P = Eigen::Matrix<double, 3, 4>::Zero();  ///< projection of the rectified camera

  /// Empty when the calibration is usable, else what is wrong with it.
  std::string problem() const;
};

/// A pinhole camera with optional plumb_bob / rational_polynomial distortion.
class PinholeCamera {
 public:
  PinholeCamera(double fx, double fy, double cx, double cy, int width, int height, std::vector<double> distortion = {});

  /// The raw camera of a CameraInfo (K and D); fails when the calibration is unusable.
  static Result<PinholeCamera> fromCameraInfo(const CameraInfo& info);
  /// The rectified camera of a CameraInfo (the left 3x3 of P, no distortion).
  static Result<PinholeCamera> rectifiedFromCameraInfo(const CameraInfo& info);

  /// The pixel of a point in the optical frame; empty when it is not in front (z <= 0).
  /// The pixel may lie outside the image: check with contains().
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& p_cam) const;

  /// The ray of a pixel as a point on the plane z = 1 (undistorted).
  Eigen::Vector3d unproject(const Eigen::Vector2d& px) const;
  /// The point at depth z_m (along the optical axis) seen at a pixel.
  Eigen::Vector3d unproject(const Eigen::Vector2d& px, double z_m) const;

  bool contains(const Eigen::Vector2d& px) const;

  double fx() const { return fx_; }
  double fy() const { return fy_; }
  double cx() const { return cx_; }
  double cy() const { return cy_; }
  int width() const { return width_; }
  int height() const { return height_; }
  const std::vector<double>& distortion() const { return distortion_; }
  Eigen::Matrix3d K() const;

  /// A CameraInfo with this camera as K, D and P (R = I).
  CameraInfo toCameraInfo(const std::string& camera_name = "") const;

 private:
  bool distorted() const;
  Eigen::Vector2d distort(const Eigen::Vector2d& xy) const;    // normalised -> normalised
  Eigen::Vector2d undistort(const Eigen::Vector2d& xy) const;  // inverse, by fixed-point iteration

  double fx_, fy_, cx_, cy_;
  int width_, height_;
  std::vector<double> distortion_;
};

/// A rectified stereo pair: both images share rows, the right camera sits baseline_m along +x of
/// the left optical frame. Disparity d = u_left - u_right (px, positive in front), depth
/// Z = fx * baseline / (d - (cx_left - cx_right)).
class StereoCamera {
 public:
  StereoCamera(PinholeCamera left, double baseline_m, double cx_right);

  /// From the rectified left and right CameraInfo (their P matrices, ROS convention
  /// P_right(0, 3) = -fx * baseline). Fails when they are not a rectified pair.
  static Result<StereoCamera> fromCameraInfo(const CameraInfo& left, const CameraInfo& right);

  struct StereoPixel {
    Eigen::Vector2d left;  ///< (u, v) in the left image
    double u_right;        ///< u in the right image; v is the same
    double disparity() const;
  };

  /// Projection of a point in the left optical frame; empty when not in front.
  std::optional<StereoPixel> project(const Eigen::Vector3d& p_left) const;

  /// The point in the left optical frame seen at a left pixel with a disparity (px); empty when
  /// the disparity does not place it in front of the cameras.
  std::optional<Eigen::Vector3d> triangulate(const Eigen::Vector2d& left_px, double disparity_px) const;

  double depthFromDisparity(double disparity_px) const;
  double disparityFromDepth(double depth_m) const;

  const PinholeCamera& left() const { return left_; }
  PinholeCamera right() const;
  double baseline() const { return baseline_m_; }

 private:
  PinholeCamera left_;
  double baseline_m_;
  double cx_right_;
};

}  // namespace planetary_perception

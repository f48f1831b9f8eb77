#include "planetary_perception/common/camera_model.h"

#include <cmath>
#include <sstream>

namespace planetary_perception {

namespace {

bool allZero(const std::vector<double>& v) {
  for (double x : v)
    if (x != 0.0) return false;
  return true;
}

}  // namespace

std::string CameraInfo::problem() const {
  std::ostringstream s;
  if (width <= 0 || height <= 0) s << "image size " << width << "x" << height << " is not positive; ";
  if (!K.allFinite() || K(0, 0) <= 0 || K(1, 1) <= 0) s << "K must be finite with positive fx, fy; ";
  if (!P.allFinite()) s << "P is not finite; ";
  if (!R.allFinite()) s << "R is not finite; ";
  for (double d : D)
    if (!std::isfinite(d)) {
      s << "D is not finite; ";
      break;
    }
  if (distortion_model == "plumb_bob") {
    if (!D.empty() && D.size() != 5) s << "plumb_bob needs 5 distortion coefficients, got " << D.size() << "; ";
  } else if (distortion_model == "rational_polynomial") {
    if (!D.empty() && D.size() != 8)
      s << "rational_polynomial needs 8 distortion coefficients, got " << D.size() << "; ";
  } else if (!(distortion_model.empty() && allZero(D))) {
    s << "distortion model '" << distortion_model << "' is not supported (plumb_bob, rational_polynomial); ";
  }
  std::string out = s.str();
  if (out.size() >= 2) out.resize(out.size() - 2);
  return out;
}

PinholeCamera::PinholeCamera(double fx, double fy, double cx, double cy, int width, int height,
                             std::vector<double> distortion)
    : fx_(fx), fy_(fy), cx_(cx), cy_(cy), width_(width), height_(height), distortion_(std::move(distortion)) {}

Result<PinholeCamera> PinholeCamera::fromCameraInfo(const CameraInfo& info) {
  const std::string problem = info.problem();
  if (!problem.empty()) return Result<PinholeCamera>::failure("camera '" + info.camera_name + "': " + problem);
  return Result<PinholeCamera>::success(
      PinholeCamera(info.K(0, 0), info.K(1, 1), info.K(0, 2), info.K(1, 2), info.width, info.height, info.D));
}

Result<PinholeCamera> PinholeCamera::rectifiedFromCameraInfo(const CameraInfo& info) {
  std::string problem = info.problem();
  if (problem.empty() && (info.P(0, 0) <= 0 || info.P(1, 1) <= 0))
    problem = "P must have positive fx, fy (is the camera rectified?)";
  if (!problem.empty()) return Result<PinholeCamera>::failure("camera '" + info.camera_name + "': " + problem);
  return Result<PinholeCamera>::success(
      PinholeCamera(info.P(0, 0), info.P(1, 1), info.P(0, 2), info.P(1, 2), info.width, info.height));
}

bool PinholeCamera::distorted() const { return !allZero(distortion_); }

Eigen::Vector2d PinholeCamera::distort(const Eigen::Vector2d& xy) const {
  // OpenCV / ROS plumb_bob (k1 k2 p1 p2 k3) and rational_polynomial (k1 k2 p1 p2 k3 k4 k5 k6).
  auto d = [this](std::size_t i) { return i < distortion_.size() ? distortion_[i] : 0.0; };
  const double x = xy.x(), y = xy.y(), r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
  const double radial = (1 + d(0) * r2 + d(1) * r4 + d(4) * r6) / (1 + d(5) * r2 + d(6) * r4 + d(7) * r6);
  return {x * radial + 2 * d(2) * x * y + d(3) * (r2 + 2 * x * x),
          y * radial + d(2) * (r2 + 2 * y * y) + 2 * d(3) * x * y};
}

Eigen::Vector2d PinholeCamera::undistort(const Eigen::Vector2d& xy_distorted) const {
  // Fixed-point iteration x <- x + (target - distort(x)); converges for the mild distortion of
  // calibrated lenses in a few steps.
  Eigen::Vector2d xy = xy_distorted;
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector2d step = xy_distorted - distort(xy);
    xy += step;
    if (step.squaredNorm() < 1e-24) break;
  }
  return xy;
}

std::optional<Eigen::Vector2d> PinholeCamera::project(const Eigen::Vector3d& p_cam) const {
  if (!(p_cam.z() > 0) || !p_cam.allFinite()) return std::nullopt;
  Eigen::Vector2d xy(p_cam.x() / p_cam.z(), p_cam.y() / p_cam.z());
  if (distorted()) xy = distort(xy);
  return Eigen::Vector2d(fx_ * xy.x() + cx_, fy_ * xy.y() + cy_);
}

Eigen::Vector3d PinholeCamera::unproject(const Eigen::Vector2d& px) const {
  Eigen::Vector2d xy((px.x() - cx_) / fx_, (px.y() - cy_) / fy_);
  if (distorted()) xy = undistort(xy);
  return {xy.x(), xy.y(), 1.0};
}

Eigen::Vector3d PinholeCamera::unproject(const Eigen::Vector2d& px, double z_m) const { return unproject(px) * z_m; }

bool PinholeCamera::contains(const Eigen::Vector2d& px) const {
  return px.x() >= -0.5 && px.y() >= -0.5 && px.x() < width_ - 0.5 && px.y() < height_ - 0.5;
}

Eigen::Matrix3d PinholeCamera::K() const {
  Eigen::Matrix3d K;
  K << fx_, 0, cx_, 0, fy_, cy_, 0, 0, 1;
  return K;
}

CameraInfo PinholeCamera::toCameraInfo(const std::string& camera_name) const {
  CameraInfo info;
  info.camera_name = camera_name;
  info.width = width_;
  info.height = height_;
  info.distortion_model = distortion_.size() == 8 ? "rational_polynomial" : "plumb_bob";
  info.D = distortion_.empty() ? std::vector<double>(5, 0.0) : distortion_;
  info.K = K();
  info.P.leftCols<3>() = K();
  return info;
}

StereoCamera::StereoCamera(PinholeCamera left, double baseline_m, double cx_right)
    : left_(std::move(left)), baseline_m_(baseline_m), cx_right_(cx_right) {}

Result<StereoCamera> StereoCamera::fromCameraInfo(const CameraInfo& left, const CameraInfo& right) {
  using R = Result<StereoCamera>;
  auto l = PinholeCamera::rectifiedFromCameraInfo(left);
  if (!l) return R::failure("left " + l.error());
  auto r = PinholeCamera::rectifiedFromCameraInfo(right);
  if (!r) return R::failure("right " + r.error());
  const double tol = 1e-6 * std::max(1.0, left.P(0, 0));
  if (std::abs(left.P(0, 0) - right.P(0, 0)) > tol || std::abs(left.P(1, 1) - right.P(1, 1)) > tol ||
      std::abs(left.P(1, 2) - right.P(1, 2)) > tol)
    return R::failure("left and right P differ in fx, fy or cy: the pair is not rectified");
  if (left.width != right.width || left.height != right.height) return R::failure("left and right image sizes differ");
  if (left.P(0, 3) != 0.0 || left.P(1, 3) != 0.0 || right.P(1, 3) != 0.0)
    return R::failure("P(0,3) of the left and P(1,3) of both cameras must be 0 for a horizontal rectified pair");
  const double baseline_m = -right.P(0, 3) / right.P(0, 0);
  if (!(baseline_m > 0))
    return R::failure("right P(0,3) = " + std::to_string(right.P(0, 3)) +
                      " gives a baseline that is not positive (ROS convention: -fx * baseline)");
  return R::success(StereoCamera(*l, baseline_m, right.P(0, 2)));
}

double StereoCamera::StereoPixel::disparity() const { return left.x() - u_right; }

std::optional<StereoCamera::StereoPixel> StereoCamera::project(const Eigen::Vector3d& p_left) const {
  auto px = left_.project(p_left);
  if (!px) return std::nullopt;
  const double u_right = left_.fx() * (p_left.x() - baseline_m_) / p_left.z() + cx_right_;
  return StereoPixel{*px, u_right};
}

std::optional<Eigen::Vector3d> StereoCamera::triangulate(const Eigen::Vector2d& left_px, double disparity_px) const {
  const double z = depthFromDisparity(disparity_px);
  if (!(z > 0) || !std::isfinite(z)) return std::nullopt;
  return left_.unproject(left_px, z);
}

double StereoCamera::depthFromDisparity(double disparity_px) const {
  return left_.fx() * baseline_m_ / (disparity_px - (left_.cx() - cx_right_));
}

double StereoCamera::disparityFromDepth(double depth_m) const {
  return left_.fx() * baseline_m_ / depth_m + (left_.cx() - cx_right_);
}

PinholeCamera StereoCamera::right() const {
  return PinholeCamera(left_.fx(), left_.fy(), cx_right_, left_.cy(), left_.width(), left_.height());
}

}  // namespace planetary_perception

#include "planetary_perception/common/se3.h"

#include <algorithm>
#include <cmath>

namespace planetary_perception {

Pose makePose(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  Pose T = Pose::Identity();
  T.linear() = R;
  T.translation() = t;
  return T;
}

Pose makePose(const Eigen::Quaterniond& q, const Eigen::Vector3d& t) {
  return makePose(q.normalized().toRotationMatrix(), t);
}

Pose poseFromXyzRpy(const Eigen::Vector3d& xyz_m, const Eigen::Vector3d& rpy_rad) {
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(rpy_rad.z(), Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(rpy_rad.y(), Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(rpy_rad.x(), Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  return makePose(R, xyz_m);
}

Eigen::Vector3d rpyFromRotation(const Eigen::Matrix3d& R) {
  // R = Rz(y) Ry(p) Rx(r): R(2,0) = -sin p.
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  double roll, yaw;
  if (std::abs(R(2, 0)) < 1.0 - 1e-12) {
    roll = std::atan2(R(2, 1), R(2, 2));
    yaw = std::atan2(R(1, 0), R(0, 0));
  } else {  // gimbal lock: only roll - yaw (or roll + yaw) is defined; put it all in yaw
    roll = 0.0;
    yaw = std::atan2(-R(0, 1), R(1, 1));
  }
  return {roll, pitch, yaw};
}

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

Eigen::Matrix3d expSO3(const Eigen::Vector3d& w) {
  const double theta = w.norm();
  if (theta < 1e-12) return Eigen::Matrix3d::Identity() + skew(w);
  return Eigen::AngleAxisd(theta, w / theta).toRotationMatrix();
}

Eigen::Vector3d logSO3(const Eigen::Matrix3d& R) {
  // Through the quaternion: stable at small angles and at pi, unlike acos((tr R - 1) / 2).
  Eigen::Quaterniond q(R);
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const double s = q.vec().norm();
  if (s < 1e-12) return 2.0 * q.vec();  // first order
  const double theta = 2.0 * std::atan2(s, q.w());
  return q.vec() * (theta / s);
}

double rotationAngle(const Eigen::Matrix3d& R) { return logSO3(R).norm(); }

bool isRotation(const Eigen::Matrix3d& R, double tol) {
  if (!R.allFinite()) return false;
  return (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() <= tol &&
         std::abs(R.determinant() - 1.0) <= tol;
}

bool isValidPose(const Pose& T, double tol) { return T.matrix().allFinite() && isRotation(T.linear(), tol); }

PoseDistance poseDistance(const Pose& A, const Pose& B) {
  const Pose D = A.inverse() * B;
  return {D.translation().norm(), rotationAngle(D.linear())};
}

}  // namespace planetary_perception

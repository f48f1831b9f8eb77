// SE(3) helpers on Eigen. A pose T_A_B is an Eigen::Isometry3d mapping points from frame B into
// frame A (p_A = T_A_B * p_B). Quaternions are Eigen's (w, x, y, z), Hamilton convention.
#pragma once

#include <Eigen/Geometry>

namespace planetary_perception {

using Pose = Eigen::Isometry3d;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

/// A pose from a rotation and a translation.
Pose makePose(const Eigen::Matrix3d& R, const Eigen::Vector3d& t);
Pose makePose(const Eigen::Quaterniond& q, const Eigen::Vector3d& t);

/// A pose from translation (m) and fixed-axis roll, pitch, yaw (rad): R = Rz(yaw) Ry(pitch) Rx(roll),
/// the convention of URDF and tf's setRPY.
Pose poseFromXyzRpy(const Eigen::Vector3d& xyz_m, const Eigen::Vector3d& rpy_rad);

/// Roll, pitch, yaw (rad) of a rotation, inverse of the convention above; pitch in [-pi/2, pi/2].
Eigen::Vector3d rpyFromRotation(const Eigen::Matrix3d& R);

/// The skew-symmetric matrix [v]x with [v]x w = v x w.
Eigen::Matrix3d skew(const Eigen::Vector3d& v);

/// Rodrigues: the rotation exp([w]x) for a rotation vector w (axis * angle, rad).
Eigen::Matrix3d expSO3(const Eigen::Vector3d& w);

/// The rotation vector w with exp([w]x) = R, |w| in [0, pi].
Eigen::Vector3d logSO3(const Eigen::Matrix3d& R);

/// The angle (rad, in [0, pi]) of the axis-angle form of R. Stable near 0 and pi.
double rotationAngle(const Eigen::Matrix3d& R);

/// Whether R is a proper rotation (R^T R = I and det R = 1) within tol.
bool isRotation(const Eigen::Matrix3d& R, double tol = 1e-6);

/// Whether every coefficient of T is finite and its linear part a rotation within tol.
bool isValidPose(const Pose& T, double tol = 1e-6);

/// Translation (m) and rotation (rad) distance between two poses: the norm of the translation and
/// the angle of the rotation of inverse(A) * B.
struct PoseDistance {
  double translation_m;
  double rotation_rad;
};
PoseDistance poseDistance(const Pose& A, const Pose& B);

}  // namespace planetary_perception

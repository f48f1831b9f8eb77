#include "planetary_perception/common/pose_yaml.h"

#include <cmath>

namespace planetary_perception {

Pose readPose(ConfigReader& e) {
  std::vector<double> xyz;
  e.require("xyz_m", xyz, finiteVector(3));
  const bool has_rpy = e.has("rpy_rad"), has_q = e.has("quaternion_xyzw");
  if (has_rpy == has_q) e.fail("rpy_rad", "give exactly one of rpy_rad or quaternion_xyzw");
  Eigen::Matrix3d R;
  if (has_rpy) {
    std::vector<double> rpy;
    e.require("rpy_rad", rpy, finiteVector(3));
    R = poseFromXyzRpy(Eigen::Vector3d::Zero(), Eigen::Vector3d(rpy[0], rpy[1], rpy[2])).linear();
  } else {
    std::vector<double> q;
    e.require("quaternion_xyzw", q, finiteVector(4));
    const Eigen::Quaterniond quat(q[3], q[0], q[1], q[2]);
    if (std::abs(quat.norm() - 1.0) > 1e-3)
      e.fail("quaternion_xyzw", "must be a unit quaternion (norm " + std::to_string(quat.norm()) + ")");
    R = quat.normalized().toRotationMatrix();
  }
  return makePose(R, Eigen::Vector3d(xyz[0], xyz[1], xyz[2]));
}

void emitPose(YAML::Emitter& out, const Pose& T) {
  const Eigen::Quaterniond q(T.linear());
  out << YAML::Key << "xyz_m" << YAML::Value << YAML::Flow << YAML::BeginSeq << T.translation().x()
      << T.translation().y() << T.translation().z() << YAML::EndSeq;
  out << YAML::Key << "quaternion_xyzw" << YAML::Value << YAML::Flow << YAML::BeginSeq << q.x() << q.y() << q.z()
      << q.w() << YAML::EndSeq;
}

}  // namespace planetary_perception

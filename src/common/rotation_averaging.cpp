#include "planetary_perception/common/rotation_averaging.h"

#include <cmath>

#include <Eigen/Eigenvalues>

namespace planetary_perception {

Result<Eigen::Quaterniond> averageQuaternions(const std::vector<Eigen::Quaterniond>& q,
                                              const std::vector<double>& weights) {
  using R = Result<Eigen::Quaterniond>;
  if (q.empty()) return R::failure("no rotations to average");
  if (!weights.empty() && weights.size() != q.size())
    return R::failure(std::to_string(weights.size()) + " weights for " + std::to_string(q.size()) + " rotations");
  Eigen::Matrix4d M = Eigen::Matrix4d::Zero();
  double total = 0.0;
  for (std::size_t i = 0; i < q.size(); ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    if (!std::isfinite(w) || w < 0) return R::failure("weight " + std::to_string(i) + " is negative or not finite");
    if (!q[i].coeffs().allFinite() || q[i].norm() < 1e-9)
      return R::failure("rotation " + std::to_string(i) + " is not a finite non-zero quaternion");
    const Eigen::Vector4d v = q[i].normalized().coeffs();  // (x, y, z, w)
    M += w * v * v.transpose();
    total += w;
  }
  if (total <= 0) return R::failure("all weights are zero");
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(M);
  Eigen::Vector4d v = eig.eigenvectors().col(3);  // eigenvalues ascend
  if (v(3) < 0) v = -v;
  Eigen::Quaterniond mean(v(3), v(0), v(1), v(2));
  return R::success(mean.normalized());
}

Result<Pose> averagePoses(const std::vector<Pose>& poses) {
  if (poses.empty()) return Result<Pose>::failure("no poses to average");
  std::vector<Eigen::Quaterniond> q;
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  for (const Pose& T : poses) {
    q.emplace_back(T.linear());
    t += T.translation();
  }
  auto mean = averageQuaternions(q);
  if (!mean) return Result<Pose>::failure(mean.error());
  return Result<Pose>::success(makePose(*mean, t / static_cast<double>(poses.size())));
}

}  // namespace planetary_perception

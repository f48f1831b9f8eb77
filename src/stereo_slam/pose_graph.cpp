#include "planetary_perception/stereo_slam/pose_graph.h"

#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include "ceres_problem.h"

namespace planetary_perception::stereo_slam {

namespace {

// Poses T_map_cam as (Eigen quaternion x y z w, translation). The residual of an edge is
// (rotation vector, translation) of E = T_from_to_measured^-1 * T_from^-1 * T_to, weighted by the
// square root of its information.
struct EdgeResidual {
  Eigen::Quaterniond q_measured;
  Eigen::Vector3d t_measured;
  Matrix6d sqrt_information;  // U with U^T U = information

  template <typename T>
  bool operator()(const T* q_from_p, const T* t_from_p, const T* q_to_p, const T* t_to_p, T* residual) const {
    using Quaternion = Eigen::Quaternion<T>;
    using Vector3 = Eigen::Matrix<T, 3, 1>;
    const Eigen::Map<const Quaternion> q_from(q_from_p), q_to(q_to_p);
    const Eigen::Map<const Vector3> t_from(t_from_p), t_to(t_to_p);
    const Quaternion q_from_inv = q_from.conjugate();
    const Quaternion q_rel = q_from_inv * q_to;
    const Vector3 t_rel = q_from_inv * (t_to - t_from);
    const Quaternion q_meas_inv = q_measured.conjugate().cast<T>();
    const Quaternion q_err = q_meas_inv * q_rel;
    const Vector3 t_err = q_meas_inv * (t_rel - t_measured.cast<T>());
    const T q_ceres[4] = {q_err.w(), q_err.x(), q_err.y(), q_err.z()};  // Ceres' order is w x y z
    Eigen::Matrix<T, 6, 1> r;
    ceres::QuaternionToAngleAxis(q_ceres, r.data());
    r.template tail<3>() = t_err;
    Eigen::Map<Eigen::Matrix<T, 6, 1>> out(residual);
    out = sqrt_information.cast<T>() * r;
    return true;
  }
};

}  // namespace

Result<PoseGraphStats> optimizePoseGraph(std::map<int, Pose>& poses, const std::vector<PoseGraphEdge>& edges, int fixed,
                                         const PoseGraphOptions& options) {
  using R = Result<PoseGraphStats>;
  if (!poses.count(fixed)) return R::failure("pose graph: the fixed pose " + std::to_string(fixed) + " is not in it");
  if (options.max_iterations < 1) return R::failure("pose graph: max_iterations must be at least 1");
  if (!(options.huber >= 0)) return R::failure("pose graph: huber must be >= 0");

  // Blocks in one vector in id order (ceres_problem.h: a map's nodes would order the solve by address).
  std::vector<PoseBlock> block_storage;
  std::map<int, std::size_t> index;
  block_storage.reserve(poses.size());
  for (const auto& [id, T] : poses) {
    if (!isValidPose(T, 1e-4)) return R::failure("pose graph: pose " + std::to_string(id) + " is not a valid pose");
    index.emplace(id, block_storage.size());
    block_storage.push_back(PoseBlock::of(T));
  }
  const auto blockOf = [&](int id) -> PoseBlock& { return block_storage[index.at(id)]; };

  ceres::Problem::Options po;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  ceres::EigenQuaternionManifold quaternion_manifold;
  std::unique_ptr<ceres::LossFunction> loss;
  if (options.huber > 0) loss = std::make_unique<ceres::HuberLoss>(options.huber);

  for (std::size_t i = 0; i < edges.size(); ++i) {
    const PoseGraphEdge& e = edges[i];
    const std::string name =
        "pose graph edge " + std::to_string(i) + " (" + std::to_string(e.from) + " -> " + std::to_string(e.to) + ")";
    if (!index.count(e.from) || !index.count(e.to)) return R::failure(name + " refers to a missing pose");
    if (e.from == e.to) return R::failure(name + " joins a pose to itself");
    if (!isValidPose(e.T_from_to, 1e-4)) return R::failure(name + ": the measurement is not a valid pose");
    const Eigen::LLT<Matrix6d> llt(0.5 * (e.information + e.information.transpose()));
    if (llt.info() != Eigen::Success || !e.information.allFinite())
      return R::failure(name + ": the information matrix is not positive definite");
    auto* cost = new ceres::AutoDiffCostFunction<EdgeResidual, 6, 4, 3, 4, 3>(new EdgeResidual{
        Eigen::Quaterniond(e.T_from_to.linear()).normalized(), e.T_from_to.translation(), llt.matrixU()});
    PoseBlock& from = blockOf(e.from);
    PoseBlock& to = blockOf(e.to);
    problem.AddResidualBlock(cost, loss.get(), from.q, from.t, to.q, to.t);
  }
  for (const auto& [id, i] : index) {
    PoseBlock& b = block_storage[i];
    if (!problem.HasParameterBlock(b.q)) continue;  // a pose without edges stays as it is
    problem.SetManifold(b.q, &quaternion_manifold);
    if (id == fixed) {
      problem.SetParameterBlockConstant(b.q);
      problem.SetParameterBlockConstant(b.t);
    }
  }

  PoseGraphStats stats;
  stats.poses = static_cast<int>(poses.size());
  stats.edges = static_cast<int>(edges.size());
  if (edges.empty()) return R::success(stats);

  const ceres::Solver::Options so =
      deterministicSolverOptions(options.max_iterations, ceres::SPARSE_NORMAL_CHOLESKY, ceres::DENSE_QR);
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  if (!summary.IsSolutionUsable()) return R::failure("pose graph optimisation failed: " + summary.message);

  for (auto& [id, T] : poses) {
    const PoseBlock& b = blockOf(id);
    if (id == fixed || !problem.HasParameterBlock(b.q)) continue;
    T = b.pose();
  }
  stats.iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
  stats.initial_cost = summary.initial_cost;
  stats.final_cost = summary.final_cost;
  return R::success(stats);
}

std::vector<PoseGraphEdge> mapGraphEdges(const SlamMap& map, int min_shared) {
  std::vector<PoseGraphEdge> edges;
  const int n = map.keyframeCount();
  for (int i = 0; i < n; ++i) {
    const Pose& T_map_i = map.keyframe(i).T_map_cam;
    // Every keyframe pair sharing points, so that the consecutive edge gets its count too.
    const std::vector<std::pair<int, int>> shared = map.covisible(i, 1);
    std::map<int, int> later;  // j > i -> shared points
    for (const auto& [j, count] : shared)
      if (j > i && (j == i + 1 || count >= min_shared)) later[j] = count;
    if (i + 1 < n) later.emplace(i + 1, 0);  // the chain holds even where tracking shared nothing
    for (const auto& [j, count] : later) {
      PoseGraphEdge e;
      e.from = i;
      e.to = j;
      e.T_from_to = T_map_i.inverse() * map.keyframe(j).T_map_cam;
      // More shared points: a better-determined relative pose.
      e.information = Matrix6d::Identity() * static_cast<double>(std::max(count, 1));
      edges.push_back(e);
    }
  }
  return edges;
}

void correctMap(SlamMap& map, const std::map<int, Pose>& corrected) {
  // The correction of each keyframe, T'_map_ref * T_map_ref^-1, taken before any pose changes.
  std::map<int, Pose> correction;
  for (const auto& [id, T_new] : corrected) {
    if (id < 0 || id >= map.keyframeCount()) continue;
    correction[id] = T_new * map.keyframe(id).T_map_cam.inverse();
  }
  for (int pid = 0; pid < map.pointCount(); ++pid) {
    MapPoint& p = map.point(pid);
    const auto it = correction.find(p.reference_keyframe);
    if (it != correction.end()) p.position = it->second * p.position;
  }
  for (const auto& [id, T_new] : corrected)
    if (id >= 0 && id < map.keyframeCount()) map.keyframe(id).T_map_cam = T_new;
}

}  // namespace planetary_perception::stereo_slam

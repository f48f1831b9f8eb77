#include "planetary_perception/stereo_slam/bundle_adjustment.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <set>
#include <sstream>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include "ceres_problem.h"

namespace planetary_perception::stereo_slam {

namespace {

// Points closer than this to the camera plane are treated as behind it (the projection blows up).
constexpr double kMinDepth = 1e-6;

// The rectified stereo model of StereoCamera, with the measurement whitened by its sigma.
struct StereoIntrinsics {
  double fx, fy, cx, cy, cx_right, baseline;
  explicit StereoIntrinsics(const StereoCamera& c)
      : fx(c.left().fx()),
        fy(c.left().fy()),
        cx(c.left().cx()),
        cy(c.left().cy()),
        cx_right(c.right().cx()),
        baseline(c.baseline()) {}

  // Raw pixel residual (u_l, v_l[, u_r]) of a point in the left optical frame; false when behind.
  bool residual(const Eigen::Vector3d& p, const Eigen::Vector2d& left, double u_right, double* r) const {
    if (!(p.z() > kMinDepth)) return false;
    r[0] = fx * p.x() / p.z() + cx - left.x();
    r[1] = fy * p.y() / p.z() + cy - left.y();
    r[2] = u_right >= 0 ? fx * (p.x() - baseline) / p.z() + cx_right - u_right : 0.0;
    return true;
  }
};

template <typename T, bool kStereo>
bool projectResidual(const StereoIntrinsics& k, const T* p, double u, double v, double u_right, double inv_sigma,
                     T* r) {
  if (!(p[2] > T(kMinDepth))) return false;  // rejects the step; the initial point is checked up front
  const T inv_z = T(1) / p[2];
  r[0] = (T(k.fx) * p[0] * inv_z + T(k.cx) - T(u)) * T(inv_sigma);
  r[1] = (T(k.fy) * p[1] * inv_z + T(k.cy) - T(v)) * T(inv_sigma);
  if constexpr (kStereo) r[2] = (T(k.fx) * (p[0] - T(k.baseline)) * inv_z + T(k.cx_right) - T(u_right)) * T(inv_sigma);
  return true;
}

// Full BA residual: pose T_cam_map as (Eigen quaternion x y z w, translation), point in the map.
template <bool kStereo>
struct MapReprojection {
  StereoIntrinsics k;
  double u, v, u_right, inv_sigma;
  template <typename T>
  bool operator()(const T* q, const T* t, const T* X, T* r) const {
    const Eigen::Map<const Eigen::Quaternion<T>> rotation(q);
    const Eigen::Matrix<T, 3, 1> p =
        rotation * Eigen::Map<const Eigen::Matrix<T, 3, 1>>(X) + Eigen::Map<const Eigen::Matrix<T, 3, 1>>(t);
    return projectResidual<T, kStereo>(k, p.data(), u, v, u_right, inv_sigma, r);
  }
};

double sigmaOfOctave(int octave) {
  // ORB's pyramid scale factor; AKAZE's octaves are coarser, but the same mild weighting serves both.
  return std::pow(1.2, std::clamp(octave, 0, 8));
}

Pose composeCorrection(const Pose& guess, const double* delta) {
  const Eigen::Vector3d w(delta[0], delta[1], delta[2]);
  return guess * makePose(expSO3(w), Eigen::Vector3d(delta[3], delta[4], delta[5]));
}

}  // namespace

std::string BundleAdjustmentOptions::problem() const {
  std::ostringstream s;
  if (window < 1) s << "window must be at least 1 (is " << window << "); ";
  if (max_iterations < 1) s << "max_iterations must be at least 1 (is " << max_iterations << "); ";
  if (!(huber_px >= 0)) s << "huber_px must be >= 0 (is " << huber_px << "); ";
  if (!(outlier_px > 0)) s << "outlier_px must be > 0 (is " << outlier_px << "); ";
  std::string out = s.str();
  if (!out.empty()) out.resize(out.size() - 2);
  return out;
}

Result<BundleAdjustmentStats> localBundleAdjustment(SlamMap& map, int newest, const StereoCamera& camera,
                                                    const BundleAdjustmentOptions& options) {
  using R = Result<BundleAdjustmentStats>;
  if (const std::string p = options.problem(); !p.empty()) return R::failure("bundle adjustment options: " + p);
  if (newest < 0 || newest >= map.keyframeCount())
    return R::failure("bundle adjustment: keyframe " + std::to_string(newest) + " is not in the map (" +
                      std::to_string(map.keyframeCount()) + " keyframes)");
  const StereoIntrinsics k(camera);

  // The window, its points, and the keyframes outside it that see them (held fixed).
  std::set<int> window;
  for (int id = std::max(0, newest - options.window + 1); id <= newest; ++id) window.insert(id);
  std::set<int> point_ids, fixed;
  for (const int kf : window)
    for (const int pid : map.keyframe(kf).points)
      if (pid >= 0 && pid < map.pointCount() && !map.point(pid).bad) point_ids.insert(pid);

  struct Edge {
    int point, keyframe, feature;
    Eigen::Vector2d left;
    double u_right, sigma;
  };
  std::vector<Edge> edges;
  for (const int pid : point_ids) {
    for (const Observation& ob : map.point(pid).observations) {
      if (ob.keyframe < 0 || ob.keyframe >= map.keyframeCount()) continue;
      const Keyframe& kf = map.keyframe(ob.keyframe);
      const auto& kps = kf.features.left.keypoints;
      if (ob.feature < 0 || ob.feature >= static_cast<int>(kps.size())) continue;
      const cv::KeyPoint& kp = kps[static_cast<std::size_t>(ob.feature)];
      const auto f = static_cast<std::size_t>(ob.feature);
      const double ur = f < kf.features.u_right.size() ? kf.features.u_right[f] : -1.0;
      edges.push_back({pid, ob.keyframe, ob.feature, Eigen::Vector2d(kp.pt.x, kp.pt.y), ur, sigmaOfOctave(kp.octave)});
      if (!window.count(ob.keyframe)) fixed.insert(ob.keyframe);
    }
  }
  if (window.count(0)) fixed.insert(0);
  // With nothing fixed the gauge would float: hold the oldest keyframe of the window instead.
  if (fixed.empty()) fixed.insert(*window.begin());

  // Parameter blocks: T_cam_map per keyframe, points in the map; in vectors in id order (ceres_problem.h).
  std::map<int, std::size_t> pose_index, point_index;
  for (const int id : window) pose_index.emplace(id, 0);
  for (const int id : fixed) pose_index.emplace(id, 0);
  std::vector<PoseBlock> pose_blocks(pose_index.size());
  {
    std::size_t i = 0;
    for (auto& [id, index] : pose_index) {
      index = i;
      pose_blocks[i++] = PoseBlock::of(map.keyframe(id).T_map_cam.inverse());
    }
  }
  std::vector<Eigen::Vector3d> point_blocks;
  point_blocks.reserve(point_ids.size());
  for (const int pid : point_ids) {
    point_index.emplace(pid, point_blocks.size());
    point_blocks.push_back(map.point(pid).position);
  }
  const auto poseOf = [&](int kf) -> PoseBlock& { return pose_blocks[pose_index.at(kf)]; };
  const auto positionOf = [&](int pid) -> Eigen::Vector3d& { return point_blocks[point_index.at(pid)]; };

  const auto camPoint = [&](int kf, const Eigen::Vector3d& X) {
    const PoseBlock& b = poseOf(kf);
    return Eigen::Vector3d(Eigen::Quaterniond(b.q[3], b.q[0], b.q[1], b.q[2]) * X + Eigen::Vector3d(b.t));
  };
  // Whitened error norm and raw squared pixel error of an edge at the current estimate.
  struct EdgeError {
    bool in_front;
    double whitened, squared_px;
    int components;
  };
  const auto edgeError = [&](const Edge& e) {
    double r[3];
    if (!k.residual(camPoint(e.keyframe, positionOf(e.point)), e.left, e.u_right, r)) return EdgeError{false, 0, 0, 0};
    const double sq = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
    return EdgeError{true, std::sqrt(sq) / e.sigma, sq, e.u_right >= 0 ? 3 : 2};
  };

  BundleAdjustmentStats stats;
  stats.keyframes =
      static_cast<int>(window.size()) -
      static_cast<int>(std::count_if(window.begin(), window.end(), [&](int id) { return fixed.count(id) > 0; }));
  stats.fixed_keyframes = static_cast<int>(fixed.size());

  ceres::Problem::Options po;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  ceres::EigenQuaternionManifold quaternion_manifold;
  std::unique_ptr<ceres::LossFunction> loss;
  if (options.huber_px > 0) loss = std::make_unique<ceres::HuberLoss>(options.huber_px);
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();

  double initial_sq = 0;
  int initial_n = 0;
  std::vector<bool> used(edges.size(), false);
  std::set<int> used_points, used_keyframes;
  for (std::size_t i = 0; i < edges.size(); ++i) {
    const Edge& e = edges[i];
    const EdgeError err = edgeError(e);
    if (!err.in_front) continue;  // removed below as an outlier
    used[i] = true;
    initial_sq += err.squared_px;
    initial_n += err.components;
    PoseBlock& b = poseOf(e.keyframe);
    double* X = positionOf(e.point).data();
    ceres::CostFunction* cost;
    if (e.u_right >= 0)
      cost = new ceres::AutoDiffCostFunction<MapReprojection<true>, 3, 4, 3, 3>(
          new MapReprojection<true>{k, e.left.x(), e.left.y(), e.u_right, 1.0 / e.sigma});
    else
      cost = new ceres::AutoDiffCostFunction<MapReprojection<false>, 2, 4, 3, 3>(
          new MapReprojection<false>{k, e.left.x(), e.left.y(), -1.0, 1.0 / e.sigma});
    problem.AddResidualBlock(cost, loss.get(), b.q, b.t, X);
    if (used_keyframes.insert(e.keyframe).second) {
      problem.SetManifold(b.q, &quaternion_manifold);
      if (fixed.count(e.keyframe)) {
        problem.SetParameterBlockConstant(b.q);
        problem.SetParameterBlockConstant(b.t);
      }
      ordering->AddElementToGroup(b.q, 1);
      ordering->AddElementToGroup(b.t, 1);
    }
    if (used_points.insert(e.point).second) ordering->AddElementToGroup(X, 0);
  }
  stats.points = static_cast<int>(used_points.size());
  stats.observations = static_cast<int>(std::count(used.begin(), used.end(), true));
  stats.initial_rms_px = initial_n ? std::sqrt(initial_sq / initial_n) : 0.0;

  if (stats.observations > 0) {
    ceres::Solver::Options so =
        deterministicSolverOptions(options.max_iterations, ceres::SPARSE_SCHUR, ceres::DENSE_SCHUR);
    so.linear_solver_ordering = ordering;  // points first: eliminated by the Schur complement
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    if (!summary.IsSolutionUsable()) return R::failure("bundle adjustment failed: " + summary.message);
  }

  // Write back the optimised keyframes and points.
  for (const int id : window) {
    if (fixed.count(id) || !used_keyframes.count(id)) continue;
    map.keyframe(id).T_map_cam = poseOf(id).pose().inverse();
  }
  for (const int pid : used_points) map.point(pid).position = positionOf(pid);

  // Remove observations that are still far off (or behind a camera); a point left with no
  // observation is bad. One stereo observation is enough: the point is triangulated by the pair.
  double final_sq = 0;
  int final_n = 0;
  std::set<int> touched;
  for (std::size_t i = 0; i < edges.size(); ++i) {
    const Edge& e = edges[i];
    const EdgeError err = edgeError(e);
    if (err.in_front && err.whitened <= options.outlier_px) {
      final_sq += err.squared_px;
      final_n += err.components;
      continue;
    }
    MapPoint& point = map.point(e.point);
    auto& obs = point.observations;
    obs.erase(std::remove_if(obs.begin(), obs.end(),
                             [&](const Observation& o) { return o.keyframe == e.keyframe && o.feature == e.feature; }),
              obs.end());
    auto& kf_points = map.keyframe(e.keyframe).points;
    const auto f = static_cast<std::size_t>(e.feature);
    if (f < kf_points.size() && kf_points[f] == e.point) kf_points[f] = -1;
    ++stats.outliers_removed;
    touched.insert(e.point);
  }
  for (const int pid : touched)
    if (map.point(pid).observations.empty()) map.point(pid).bad = true;
  stats.final_rms_px = final_n ? std::sqrt(final_sq / final_n) : 0.0;
  return R::success(stats);
}

Result<PoseRefinement> refinePose(const std::vector<PoseObservation>& observations, const Pose& T_map_cam_guess,
                                  const StereoCamera& camera, double huber_px, double outlier_px) {
  using R = Result<PoseRefinement>;
  constexpr int kMinObservations = 10;
  const int n = static_cast<int>(observations.size());
  if (n < kMinObservations)
    return R::failure("pose refinement needs at least " + std::to_string(kMinObservations) + " observations, got " +
                      std::to_string(n));
  if (!isValidPose(T_map_cam_guess, 1e-4)) return R::failure("pose refinement: the initial guess is not a valid pose");
  if (!(outlier_px > 0)) return R::failure("pose refinement: outlier_px must be > 0");
  const StereoIntrinsics k(camera);

  const auto whitenedError = [&](const Pose& T_map_cam, const PoseObservation& o, double* squared_px, int* comps) {
    double r[3];
    if (!k.residual(T_map_cam.inverse() * o.point_map, o.left_px, o.u_right, r)) return -1.0;
    const double sq = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
    if (squared_px) *squared_px = sq;
    if (comps) *comps = o.u_right >= 0 ? 3 : 2;
    return std::sqrt(sq) / o.sigma_px;
  };
  // Whitened residual and its Jacobian for the correction T * [exp(w) | v] (camera frame): the
  // point moves as p' = exp(w)^T (p - v), so dp'/dw = [p]x and dp'/dv = -I at zero. Analytic
  // Gauss-Newton here, not Ceres: this runs every frame, and building a Ceres problem of a few
  // hundred residual blocks cost more than the solve itself (5 ms against 0.3 ms at 752x480).
  const auto linearize = [&](const Pose& T_cam_map, const PoseObservation& o, Eigen::Matrix<double, 3, 6>* J,
                             Eigen::Vector3d* r) {
    const Eigen::Vector3d p = T_cam_map * o.point_map;
    if (!(p.z() > kMinDepth)) return 0;
    const double iz = 1.0 / p.z(), inv_sigma = 1.0 / o.sigma_px;
    Eigen::Matrix<double, 3, 3> dproj;  // d(u, v, u_r) / dp
    dproj << k.fx * iz, 0, -k.fx * p.x() * iz * iz, 0, k.fy * iz, -k.fy * p.y() * iz * iz, k.fx * iz, 0,
        -k.fx * (p.x() - k.baseline) * iz * iz;
    Eigen::Matrix<double, 3, 6> dp;
    dp << skew(p), -Eigen::Matrix3d::Identity();
    *J = inv_sigma * dproj * dp;
    (*r) << k.fx * p.x() * iz + k.cx - o.left_px.x(), k.fy * p.y() * iz + k.cy - o.left_px.y(),
        k.fx * (p.x() - k.baseline) * iz + k.cx_right - o.u_right;
    *r *= inv_sigma;
    if (o.u_right < 0) {
      J->row(2).setZero();
      (*r)(2) = 0;
      return 2;
    }
    return 3;
  };
  // One Huber solve (iteratively reweighted Gauss-Newton) over the selected observations.
  const auto solve = [&](const Pose& guess, const std::vector<bool>& use, Pose* out, std::string* why) {
    Pose T = guess;
    for (int iteration = 0; iteration < 20; ++iteration) {
      const Pose T_cam_map = T.inverse();
      Matrix6d H = Matrix6d::Zero();
      Vector6d g = Vector6d::Zero();
      Eigen::Matrix<double, 3, 6> J;
      Eigen::Vector3d r;
      for (int i = 0; i < n; ++i) {
        if (!use[static_cast<std::size_t>(i)] ||
            !linearize(T_cam_map, observations[static_cast<std::size_t>(i)], &J, &r))
          continue;
        const double e = r.norm();
        const double w = huber_px > 0 && e > huber_px ? huber_px / e : 1.0;
        H.noalias() += w * J.transpose() * J;
        g.noalias() += w * J.transpose() * r;
      }
      const Eigen::LDLT<Matrix6d> ldlt(H);
      if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) {
        *why = "singular normal equations";
        return false;
      }
      const Vector6d delta = -ldlt.solve(g);
      if (!delta.allFinite()) {
        *why = "non-finite step";
        return false;
      }
      T = composeCorrection(T, delta.data());
      if (delta.norm() < 1e-10) break;
    }
    *out = T;
    return true;
  };
  const auto classify = [&](const Pose& T, std::vector<bool>* inlier) {
    int count = 0;
    for (int i = 0; i < n; ++i) {
      const double e = whitenedError(T, observations[static_cast<std::size_t>(i)], nullptr, nullptr);
      (*inlier)[static_cast<std::size_t>(i)] = e >= 0 && e <= outlier_px;
      count += (*inlier)[static_cast<std::size_t>(i)];
    }
    return count;
  };

  // Points behind the guessed camera cannot enter the first solve (their projection is undefined).
  std::vector<bool> use(static_cast<std::size_t>(n));
  int usable = 0;
  for (int i = 0; i < n; ++i) {
    use[static_cast<std::size_t>(i)] =
        whitenedError(T_map_cam_guess, observations[static_cast<std::size_t>(i)], nullptr, nullptr) >= 0;
    usable += use[static_cast<std::size_t>(i)];
  }
  if (usable < kMinObservations)
    return R::failure("pose refinement: only " + std::to_string(usable) + " points are in front of the camera");

  std::string why;
  Pose T = T_map_cam_guess;
  if (!solve(T_map_cam_guess, use, &T, &why)) return R::failure("pose refinement did not converge: " + why);
  int inliers = classify(T, &use);
  if (inliers < kMinObservations)
    return R::failure("pose refinement: only " + std::to_string(inliers) + " inliers under " +
                      std::to_string(outlier_px) + " px");
  // Once more on the inliers only, so that the outliers no longer pull through the Huber tails
  // (when there were any: the same problem again would cost a solve per frame for nothing).
  if (inliers < usable && !solve(T, use, &T, &why))
    return R::failure("pose refinement did not converge on the inliers: " + why);

  PoseRefinement out;
  out.T_map_cam = T;
  out.T_map_cam.linear() = Eigen::Quaterniond(T.linear()).normalized().toRotationMatrix();
  out.inlier.assign(static_cast<std::size_t>(n), false);
  out.inliers = classify(out.T_map_cam, &out.inlier);
  if (out.inliers < kMinObservations)
    return R::failure("pose refinement: only " + std::to_string(out.inliers) + " inliers after refinement");

  // Covariance of the camera-frame correction at the solution: (J^T J)^-1 of the whitened
  // inlier residuals (no robust loss), scaled by their variance factor.
  Matrix6d JtJ = Matrix6d::Zero();
  double sq_px = 0, sq_whitened = 0;
  int comps_total = 0;
  const Pose T_cam_map = out.T_map_cam.inverse();
  for (int i = 0; i < n; ++i) {
    if (!out.inlier[static_cast<std::size_t>(i)]) continue;
    const PoseObservation& o = observations[static_cast<std::size_t>(i)];
    double sq = 0;
    int comps = 0;
    whitenedError(out.T_map_cam, o, &sq, &comps);
    sq_px += sq;
    comps_total += comps;
    Eigen::Matrix<double, 3, 6> J;
    Eigen::Vector3d r;
    if (!linearize(T_cam_map, o, &J, &r)) continue;
    JtJ.noalias() += J.transpose() * J;
    sq_whitened += r.squaredNorm();
  }
  const Eigen::LDLT<Matrix6d> ldlt(JtJ);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive() || (ldlt.vectorD().array() <= 1e-12).any())
    return R::failure("pose refinement: the pose is not constrained by the observations (degenerate geometry)");
  out.covariance = ldlt.solve(Matrix6d::Identity());
  out.covariance = 0.5 * (out.covariance + out.covariance.transpose()).eval();
  if (comps_total > 6) out.covariance *= sq_whitened / (comps_total - 6);
  out.rms_px = comps_total ? std::sqrt(sq_px / comps_total) : 0.0;
  return R::success(out);
}

}  // namespace planetary_perception::stereo_slam

#include "planetary_perception/tube_localization/stereo_motion.h"

#include <cmath>
#include <optional>
#include <random>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <Eigen/Geometry>

namespace planetary_perception::tube_localization {

namespace {

struct Observation {
  Eigen::Vector3d X_i, X_j;        ///< triangulated in each pair's left optical frame
  Eigen::Vector2d li, ri, lj, rj;  ///< pixels in the four images
  int match = 0;                   ///< index into the circular matches
};

Eigen::Vector2d px(const cv::KeyPoint& k) { return {k.pt.x, k.pt.y}; }

/// The right pixel of a stereo projection (rectified: the left pixel's row).
Eigen::Vector2d right(const StereoCamera::StereoPixel& p) { return {p.u_right, p.left.y()}; }

/// The four reprojection errors of one observation under T_i_j [px], or empty when a point falls
/// behind a camera.
std::optional<double> worstError(const StereoCamera& ci, const StereoCamera& cj, const Pose& T_i_j,
                                 const Observation& o) {
  const auto in_j = cj.project(T_i_j.inverse() * o.X_i);
  const auto in_i = ci.project(T_i_j * o.X_j);
  if (!in_j || !in_i) return std::nullopt;
  return std::max({(in_j->left - o.lj).norm(), (right(*in_j) - o.rj).norm(), (in_i->left - o.li).norm(),
                   (right(*in_i) - o.ri).norm()});
}

/// The rigid T_i_j with X_i ~ T_i_j X_j (Umeyama, no scale).
Pose rigidFit(const std::vector<const Observation*>& obs) {
  Eigen::Matrix3Xd a(3, obs.size()), b(3, obs.size());
  for (std::size_t k = 0; k < obs.size(); ++k) a.col(k) = obs[k]->X_j, b.col(k) = obs[k]->X_i;
  Pose T = Pose::Identity();
  T.matrix() = Eigen::umeyama(a, b, false);
  return T;
}

/// Reprojection of a point fixed in one pair into the other pair's two images, T_i_j as
/// (angle-axis, translation); `into_j` projects X_i into pair j, else X_j into pair i.
struct Reprojection {
  Eigen::Vector3d X;
  Eigen::Vector2d left, right;
  double fx, fy, cx, cy, cx_right, baseline;
  bool into_j;

  template <typename T>
  bool operator()(const T* const r, const T* const t, T* residual) const {
    T p[3], q[3];
    const T x[3] = {T(X.x()), T(X.y()), T(X.z())};
    if (into_j) {  // q = R^T (x - t)
      const T d[3] = {x[0] - t[0], x[1] - t[1], x[2] - t[2]};
      const T minus_r[3] = {-r[0], -r[1], -r[2]};
      ceres::AngleAxisRotatePoint(minus_r, d, q);
    } else {  // q = R x + t
      ceres::AngleAxisRotatePoint(r, x, p);
      q[0] = p[0] + t[0], q[1] = p[1] + t[1], q[2] = p[2] + t[2];
    }
    const T u = T(fx) * q[0] / q[2] + T(cx), v = T(fy) * q[1] / q[2] + T(cy);
    const T u_right = T(fx) * (q[0] - T(baseline)) / q[2] + T(cx_right);
    residual[0] = u - T(left.x());
    residual[1] = v - T(left.y());
    residual[2] = u_right - T(right.x());
    residual[3] = v - T(right.y());
    return true;
  }
};

}  // namespace

MotionFailure motionFailureOf(const std::string& error) {
  if (error.find("refinement failed") != std::string::npos) return MotionFailure::kNotConverged;
  if (error.find("no consensus") != std::string::npos) return MotionFailure::kNoConsensus;
  return MotionFailure::kTooFewMatches;
}

Result<MotionResult> estimateMotion(const StereoCamera& ci, const StereoFeatures& fi, const StereoCamera& cj,
                                    const StereoFeatures& fj, const std::vector<CircularMatch>& matches,
                                    const MotionOptions& o) {
  using R = Result<MotionResult>;
  MotionResult result;
  result.matches = static_cast<int>(matches.size());
  if (result.matches < o.min_matches)
    return R::failure(std::to_string(result.matches) + " circular matches, fewer than the " +
                      std::to_string(o.min_matches) + " needed");
  std::vector<Observation> obs;
  for (std::size_t k = 0; k < matches.size(); ++k) {
    const CircularMatch& m = matches[k];
    Observation ob{{},
                   {},
                   px(fi.left.keypoints[m.left_i]),
                   px(fi.right.keypoints[m.right_i]),
                   px(fj.left.keypoints[m.left_j]),
                   px(fj.right.keypoints[m.right_j]),
                   static_cast<int>(k)};
    const auto X_i = ci.triangulate(ob.li, ob.li.x() - ob.ri.x());
    const auto X_j = cj.triangulate(ob.lj, ob.lj.x() - ob.rj.x());
    if (!X_i || !X_j) continue;
    ob.X_i = *X_i, ob.X_j = *X_j;
    obs.push_back(ob);
  }
  if (static_cast<int>(obs.size()) < o.min_matches)
    return R::failure(std::to_string(obs.size()) + " of " + std::to_string(matches.size()) +
                      " circular matches triangulate in both pairs, fewer than the " + std::to_string(o.min_matches) +
                      " needed");

  // RANSAC: three matches fix a rigid motion; the most inliers win (ties: the smaller error sum).
  std::mt19937_64 rng(o.seed);  // with % below: the same draws on every standard library
  std::vector<int> best_inliers;
  double best_cost = INFINITY;
  const int n = static_cast<int>(obs.size());
  int needed = o.ransac_iterations;
  for (int it = 0; it < std::min(needed, o.ransac_iterations); ++it) {
    result.iterations = it + 1;
    const int a = static_cast<int>(rng() % n), b = static_cast<int>(rng() % n), c = static_cast<int>(rng() % n);
    if (a == b || a == c || b == c) continue;
    const Pose T = rigidFit({&obs[a], &obs[b], &obs[c]});
    std::vector<int> inliers;
    double cost = 0;
    for (int k = 0; k < n; ++k) {
      const auto e = worstError(ci, cj, T, obs[k]);
      if (e && *e < o.inlier_px) inliers.push_back(k), cost += *e;
    }
    if (inliers.size() > best_inliers.size() || (inliers.size() == best_inliers.size() && cost < best_cost)) {
      best_inliers = inliers, best_cost = cost;
      // Iterations for `confidence` of one all-inlier draw at this inlier ratio.
      const double w = static_cast<double>(inliers.size()) / n;
      if (w > 0)
        needed = std::min(
            o.ransac_iterations,
            static_cast<int>(std::ceil(std::log(1 - o.confidence) / std::log(std::max(1e-12, 1 - w * w * w)))) + 1);
    }
  }
  if (static_cast<int>(best_inliers.size()) < o.min_matches)
    return R::failure("no consensus: the best motion has " + std::to_string(best_inliers.size()) + " inliers of " +
                      std::to_string(n) + " matches (" + std::to_string(o.min_matches) + " needed)");

  // Refinement of all inliers on the reprojection error in the four images.
  std::vector<const Observation*> in;
  for (int k : best_inliers) in.push_back(&obs[k]);
  const Pose T0 = rigidFit(in);
  const Eigen::AngleAxisd aa(T0.linear());
  double r[3] = {aa.angle() * aa.axis().x(), aa.angle() * aa.axis().y(), aa.angle() * aa.axis().z()};
  double t[3] = {T0.translation().x(), T0.translation().y(), T0.translation().z()};
  ceres::Problem problem;
  for (const Observation* ob : in) {
    for (const bool into_j : {true, false}) {
      const StereoCamera& cam = into_j ? cj : ci;
      auto* cost = new ceres::AutoDiffCostFunction<Reprojection, 4, 3, 3>(new Reprojection{
          into_j ? ob->X_i : ob->X_j, into_j ? ob->lj : ob->li, into_j ? ob->rj : ob->ri, cam.left().fx(),
          cam.left().fy(), cam.left().cx(), cam.left().cy(), cam.right().cx(), cam.baseline(), into_j});
      problem.AddResidualBlock(cost, o.huber_px > 0 ? new ceres::HuberLoss(o.huber_px) : nullptr, r, t);
    }
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = 50;
  so.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  if (!summary.IsSolutionUsable()) return R::failure("the refinement failed: " + summary.message);
  const Eigen::Vector3d rv(r[0], r[1], r[2]);
  result.T_i_j = Pose::Identity();
  if (rv.norm() > 0) result.T_i_j.linear() = Eigen::AngleAxisd(rv.norm(), rv.normalized()).toRotationMatrix();
  result.T_i_j.translation() = Eigen::Vector3d(t[0], t[1], t[2]);

  double sq = 0;
  int count = 0;
  for (const Observation* ob : in) {
    const auto in_j = cj.project(result.T_i_j.inverse() * ob->X_i);
    const auto in_i = ci.project(result.T_i_j * ob->X_j);
    if (!in_j || !in_i) continue;
    sq += (in_j->left - ob->lj).squaredNorm() + (right(*in_j) - ob->rj).squaredNorm() +
          (in_i->left - ob->li).squaredNorm() + (right(*in_i) - ob->ri).squaredNorm();
    count += 4;
  }
  result.inliers = static_cast<int>(in.size());
  for (const Observation* ob : in) result.inlier_matches.push_back(ob->match);
  result.rms_px = count ? std::sqrt(sq / count) : 0.0;

  ceres::Covariance::Options co;
  ceres::Covariance covariance(co);
  const std::vector<std::pair<const double*, const double*>> blocks{{r, r}, {r, t}, {t, t}};
  result.covariance.setZero();
  if (covariance.Compute(blocks, &problem)) {
    double rr[9], rt[9], tt[9];
    covariance.GetCovarianceBlock(r, r, rr);
    covariance.GetCovarianceBlock(r, t, rt);
    covariance.GetCovarianceBlock(t, t, tt);
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) {
        result.covariance(a, b) = rr[3 * a + b];
        result.covariance(a, 3 + b) = rt[3 * a + b];
        result.covariance(3 + a, b) = rt[3 * b + a];
        result.covariance(3 + a, 3 + b) = tt[3 * a + b];
      }
    // Ceres assumes unit pixel noise: scale by the residual variance of the fit.
    if (count > 6) result.covariance *= sq / (count - 6);
  }
  return R::success(result);
}

Result<MotionResult> matchAndEstimateMotion(const StereoCamera& ci, const StereoFeatures& fi, const StereoCamera& cj,
                                            const StereoFeatures& fj, const MatchOptions& matching,
                                            const MotionOptions& motion, std::vector<CircularMatch>* matches) {
  // The left-right legs once, for the circular matching and every guided pass.
  const std::vector<int> stereo_i = stereoMatches(fi, matching), stereo_j = stereoMatches(fj, matching);
  const std::vector<CircularMatch> circular = circularMatches(fi, stereo_i, fj, stereo_j, matching);
  const Result<MotionResult> paper = estimateMotion(ci, fi, cj, fj, circular, motion);
  Result<MotionResult> m = paper;
  const std::vector<CircularMatch>* used = &circular;
  std::vector<CircularMatch> guided;
  bool seeded = false;
  if (!m && !motion.guided_radii_px.empty() && motion.seeded_min_inliers > 0 && circular.size() >= 3) {
    MotionOptions seed = motion;
    seed.min_matches = 3;  // a minimal set: the guided passes must then prove it
    m = estimateMotion(ci, fi, cj, fj, circular, seed);
    seeded = m.ok();
    if (!seeded) m = paper;  // its reason, not the seed's
  }
  for (const double radius : motion.guided_radii_px) {
    if (!m) break;
    std::vector<CircularMatch> predicted =
        guidedMatches(fi, stereo_i, ci, fj, stereo_j, cj, m->T_i_j, radius, matching);
    if (auto again = estimateMotion(ci, fi, cj, fj, predicted, motion); again && again->inliers > m->inliers) {
      m = std::move(again);
      m.value().guided = true;
      guided = std::move(predicted);
      used = &guided;
    }
  }
  if (seeded && !(m->guided && m->inliers >= motion.seeded_min_inliers)) m = paper, used = &circular;
  if (m) m.value().circular_matches = static_cast<int>(circular.size());
  if (matches) *matches = *used;
  return m;
}

FeatureOptions LightChannelOptions::features(FeatureOptions base) const {
  base.preprocess = preprocess;
  base.local_sigma_px = local_sigma_px;
  return base;
}

Result<MotionResult> LightChannelOptions::prefer(Result<MotionResult> first, Result<MotionResult> light) const {
  if (light && light->inliers < min_inliers)
    light = Result<MotionResult>::failure(std::to_string(light->inliers) + " inliers, fewer than the " +
                                          std::to_string(min_inliers) + " it needs");
  if (light && (!first || light->inliers > first->inliers)) {
    light.value().light_channel = true;
    return light;
  }
  if (!first && !light) return Result<MotionResult>::failure(first.error() + "; light channel: " + light.error());
  return first;
}

Result<MotionResult> matchAndEstimateMotion(const StereoCamera& ci, const StereoFeatures& fi, const StereoCamera& cj,
                                            const StereoFeatures& fj, const LightChannelOptions& light,
                                            const LightFeatures& light_features, const MatchOptions& matching,
                                            const MotionOptions& motion, std::vector<CircularMatch>* matches) {
  auto m = matchAndEstimateMotion(ci, fi, cj, fj, matching, motion, matches);
  if (!light.wanted(m)) return m;
  const auto [li, lj] = light_features();
  std::vector<CircularMatch> light_matches;
  m = light.prefer(std::move(m), matchAndEstimateMotion(ci, *li, cj, *lj, matching, motion, &light_matches));
  if (matches && m && m->light_channel) *matches = std::move(light_matches);
  return m;
}

}  // namespace planetary_perception::tube_localization

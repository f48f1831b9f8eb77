// Local bundle adjustment and motion-only refinement on synthetic stereo scenes with known truth.
#include <chrono>
#include <cstdio>
#include <random>

#include <gtest/gtest.h>
#include <Eigen/Cholesky>

#include "planetary_perception/stereo_slam/bundle_adjustment.h"

namespace pp = planetary_perception;
namespace ss = planetary_perception::stereo_slam;

namespace {

pp::StereoCamera testCamera() { return pp::StereoCamera(pp::PinholeCamera(450, 450, 320, 240, 640, 480), 0.12, 320); }

pp::Pose truePose(int k) {
  return pp::makePose(pp::expSO3(Eigen::Vector3d(0.01 * k, 0.03 * k, -0.005 * k)),
                      Eigen::Vector3d(0.3 * k, 0.02 * k, 0.05 * k));
}

pp::Pose perturb(const pp::Pose& T, std::mt19937& rng, double rot_rad, double trans_m) {
  std::normal_distribution<double> n(0, 1);
  const Eigen::Vector3d w(n(rng), n(rng), n(rng)), t(n(rng), n(rng), n(rng));
  return T * pp::makePose(pp::expSO3(rot_rad * w.normalized()), trans_m * t.normalized());
}

struct Scene {
  pp::StereoCamera camera = testCamera();
  std::vector<pp::Pose> truth;
  std::vector<Eigen::Vector3d> points;  // truth, per map point id
  ss::SlamMap map;
};

// Keyframes along a gentle curve seeing random points; each point is measured (with noise scaled
// by its octave, mono for mono_fraction of the measurements) by every keyframe it projects into,
// kept when at least two see it. Poses other than keyframe 0 and all points start perturbed.
Scene makeScene(int keyframes, int points, double noise_px, double mono_fraction, unsigned seed) {
  Scene s;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(-4, 4 + 0.3 * keyframes), uy(-2, 2), uz(3, 9), u01(0, 1);
  std::normal_distribution<double> noise(0, noise_px);
  std::uniform_int_distribution<int> octave(0, 2);
  for (int k = 0; k < keyframes; ++k) s.truth.push_back(truePose(k));

  struct Measurement {
    int keyframe;
    cv::KeyPoint kp;
    float u_right;
  };
  std::vector<ss::Keyframe> kfs(static_cast<std::size_t>(keyframes));
  std::vector<std::vector<std::pair<int, int>>> obs;  // per kept point: (keyframe, feature)
  std::vector<Eigen::Vector3d> kept;
  for (int i = 0; i < points; ++i) {
    const Eigen::Vector3d X(ux(rng), uy(rng), uz(rng));
    std::vector<Measurement> ms;
    for (int k = 0; k < keyframes; ++k) {
      const auto px = s.camera.project(s.truth[static_cast<std::size_t>(k)].inverse() * X);
      if (!px || !s.camera.left().contains(px->left) || px->u_right < 0) continue;
      const int oct = octave(rng);
      const double sigma = std::pow(1.2, oct);
      cv::KeyPoint kp(static_cast<float>(px->left.x() + sigma * noise(rng)),
                      static_cast<float>(px->left.y() + sigma * noise(rng)), 31.f, -1, 0, oct);
      const float ur = u01(rng) < mono_fraction ? -1.f : static_cast<float>(px->u_right + sigma * noise(rng));
      ms.push_back({k, kp, ur});
    }
    if (ms.size() < 2) continue;
    std::vector<std::pair<int, int>> o;
    for (const Measurement& m : ms) {
      ss::StereoFeatures& f = kfs[static_cast<std::size_t>(m.keyframe)].features;
      o.emplace_back(m.keyframe, static_cast<int>(f.left.keypoints.size()));
      f.left.keypoints.push_back(m.kp);
      f.u_right.push_back(m.u_right);
      f.rules.push_back(m.u_right >= 0 ? ss::kNndr : ss::kNone);
    }
    obs.push_back(o);
    kept.push_back(X);
  }
  for (int k = 0; k < keyframes; ++k) {
    ss::Keyframe& kf = kfs[static_cast<std::size_t>(k)];
    kf.T_map_cam = k == 0 ? s.truth[0] : perturb(s.truth[static_cast<std::size_t>(k)], rng, 0.01, 0.03);
    s.map.addKeyframe(std::move(kf));
  }
  std::normal_distribution<double> point_noise(0, 0.05);
  for (std::size_t i = 0; i < kept.size(); ++i) {
    ss::MapPoint p;
    p.position = kept[i] + Eigen::Vector3d(point_noise(rng), point_noise(rng), point_noise(rng));
    p.reference_keyframe = obs[i].front().first;
    const int id = s.map.addPoint(p);
    for (const auto& [k, f] : obs[i]) s.map.addObservation(id, k, f);
    s.points.push_back(kept[i]);
  }
  return s;
}

double medianPointError(const Scene& s) {
  std::vector<double> e;
  for (std::size_t i = 0; i < s.points.size(); ++i)
    e.push_back((s.map.point(static_cast<int>(i)).position - s.points[i]).norm());
  std::nth_element(e.begin(), e.begin() + static_cast<long>(e.size() / 2), e.end());
  return e[e.size() / 2];
}

}  // namespace

TEST(BundleAdjustment, RecoversPerturbedPosesAndPointsWithKeyframeZeroFixed) {
  Scene s = makeScene(5, 600, 0.3, 0.3, 7);
  ASSERT_GT(s.map.pointCount(), 300);
  const double before = medianPointError(s);
  const auto ba = ss::localBundleAdjustment(s.map, 4, s.camera);
  ASSERT_TRUE(ba) << ba.error();
  EXPECT_EQ(ba->keyframes, 4);
  EXPECT_EQ(ba->fixed_keyframes, 1);
  EXPECT_EQ(ba->points, s.map.pointCount());
  EXPECT_LT(ba->final_rms_px, 0.2 * ba->initial_rms_px);
  EXPECT_LT(ba->final_rms_px, 0.6);
  EXPECT_LE(ba->outliers_removed, 2);
  EXPECT_TRUE(s.map.keyframe(0).T_map_cam.isApprox(s.truth[0], 1e-12)) << "keyframe 0 is the gauge";
  for (int k = 1; k < 5; ++k) {
    const pp::PoseDistance d = pp::poseDistance(s.map.keyframe(k).T_map_cam, s.truth[static_cast<std::size_t>(k)]);
    EXPECT_LT(d.translation_m, 0.005) << "keyframe " << k;
    EXPECT_LT(d.rotation_rad, 0.001) << "keyframe " << k;
  }
  EXPECT_LT(medianPointError(s), 0.5 * before);

  // The same as the adjustment started from the truth: the minimum was reached, not just approached.
  Scene t = makeScene(5, 600, 0.3, 0.3, 7);
  for (int k = 1; k < 5; ++k) t.map.keyframe(k).T_map_cam = t.truth[static_cast<std::size_t>(k)];
  for (int i = 0; i < t.map.pointCount(); ++i) t.map.point(i).position = t.points[static_cast<std::size_t>(i)];
  ASSERT_TRUE(ss::localBundleAdjustment(t.map, 4, t.camera));
  for (int k = 1; k < 5; ++k)
    EXPECT_LT(pp::poseDistance(s.map.keyframe(k).T_map_cam, t.map.keyframe(k).T_map_cam).translation_m, 2e-4) << k;
}

TEST(BundleAdjustment, RemovesOutlierObservationsAndBadPoints) {
  Scene s = makeScene(4, 400, 0.5, 0.3, 11);
  // Gross errors on 20 observations of distinct points, seen by at least three keyframes so that
  // the rest still pins them down.
  std::vector<std::pair<int, int>> corrupted;  // (keyframe, feature)
  for (int pid = 0; pid < s.map.pointCount() && corrupted.size() < 20; ++pid) {
    const ss::MapPoint& p = s.map.point(pid);
    if (p.observations.size() < 3) continue;
    const ss::Observation o = p.observations[1];
    cv::KeyPoint& kp = s.map.keyframe(o.keyframe).features.left.keypoints[static_cast<std::size_t>(o.feature)];
    kp.pt.x += 25.f;
    kp.pt.y -= 15.f;
    corrupted.emplace_back(o.keyframe, o.feature);
  }
  ASSERT_EQ(corrupted.size(), 20u);
  // A point behind the only keyframe that sees it: bad after the adjustment.
  ss::Keyframe& last = s.map.keyframe(3);
  last.features.left.keypoints.emplace_back(100.f, 100.f, 31.f, -1, 0, 0);
  last.features.u_right.push_back(90.f);
  last.features.rules.push_back(ss::kNndr);
  last.points.push_back(-1);
  ss::MapPoint behind;
  behind.position = last.T_map_cam * Eigen::Vector3d(0, 0, -5);
  behind.reference_keyframe = 3;
  const int behind_id = s.map.addPoint(behind);
  s.map.addObservation(behind_id, 3, static_cast<int>(last.features.left.keypoints.size()) - 1);

  const auto ba = ss::localBundleAdjustment(s.map, 3, s.camera);
  ASSERT_TRUE(ba) << ba.error();
  EXPECT_GE(ba->outliers_removed, 21);
  EXPECT_LE(ba->outliers_removed, 23);
  for (const auto& [k, f] : corrupted) {
    EXPECT_EQ(s.map.keyframe(k).points[static_cast<std::size_t>(f)], -1) << "keyframe " << k << " feature " << f;
  }
  int bad = 0;
  for (const ss::MapPoint& p : s.map.points()) {
    bad += p.bad;
    for (const ss::Observation& o : p.observations)
      EXPECT_EQ(s.map.keyframe(o.keyframe).points[static_cast<std::size_t>(o.feature)], p.id);
  }
  EXPECT_TRUE(s.map.point(behind_id).bad);
  EXPECT_TRUE(s.map.point(behind_id).observations.empty());
  EXPECT_EQ(bad, 1) << "points keeping an observation stay good";
  for (int k = 1; k < 4; ++k)
    EXPECT_LT(pp::poseDistance(s.map.keyframe(k).T_map_cam, s.truth[static_cast<std::size_t>(k)]).translation_m, 0.01);
}

TEST(BundleAdjustment, HoldsKeyframesOutsideTheWindowFixed) {
  Scene s = makeScene(6, 500, 0.5, 0.3, 3);
  const pp::Pose kf1 = s.map.keyframe(1).T_map_cam, kf2 = s.map.keyframe(2).T_map_cam;
  ss::BundleAdjustmentOptions o;
  o.window = 3;  // keyframes 3, 4, 5
  const auto ba = ss::localBundleAdjustment(s.map, 5, s.camera, o);
  ASSERT_TRUE(ba) << ba.error();
  EXPECT_EQ(ba->keyframes, 3);
  EXPECT_GE(ba->fixed_keyframes, 2);
  EXPECT_TRUE(s.map.keyframe(1).T_map_cam.isApprox(kf1, 1e-12));
  EXPECT_TRUE(s.map.keyframe(2).T_map_cam.isApprox(kf2, 1e-12));
  EXPECT_LT(ba->final_rms_px, ba->initial_rms_px);
}

TEST(BundleAdjustment, RejectsBadArguments) {
  Scene s = makeScene(2, 50, 0.5, 0.3, 1);
  EXPECT_FALSE(ss::localBundleAdjustment(s.map, 2, s.camera));
  EXPECT_FALSE(ss::localBundleAdjustment(s.map, -1, s.camera));
  ss::BundleAdjustmentOptions o;
  o.window = 0;
  const auto r = ss::localBundleAdjustment(s.map, 1, s.camera, o);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("window"), std::string::npos) << r.error();
}

TEST(BundleAdjustment, TenKeyframeWindowTiming) {
  Scene s = makeScene(10, 2600, 0.7, 0.3, 5);
  const auto start = std::chrono::steady_clock::now();
  const auto ba = ss::localBundleAdjustment(s.map, 9, s.camera);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  ASSERT_TRUE(ba) << ba.error();
  std::printf("[ BA timing ] %d keyframes (%d fixed), %d points, %d observations: %.0f ms, rms %.2f -> %.2f px\n",
              ba->keyframes, ba->fixed_keyframes, ba->points, ba->observations, ms, ba->initial_rms_px,
              ba->final_rms_px);
  EXPECT_GT(ba->points, 1800);
  EXPECT_LT(ms, 10000.0);
  for (int k = 1; k < 10; ++k)
    EXPECT_LT(pp::poseDistance(s.map.keyframe(k).T_map_cam, s.truth[static_cast<std::size_t>(k)]).translation_m, 0.01);
}

namespace {

struct PoseProblem {
  pp::Pose truth;
  std::vector<ss::PoseObservation> observations;
  std::vector<bool> outlier;
};

PoseProblem makePoseProblem(int n, double outlier_fraction, double noise_px, std::mt19937& rng) {
  const pp::StereoCamera camera = testCamera();
  PoseProblem p;
  p.truth = pp::makePose(pp::expSO3(Eigen::Vector3d(0.05, -0.2, 0.02)), Eigen::Vector3d(1.0, -0.2, 0.5));
  std::uniform_real_distribution<double> uu(20, 620), uv(20, 460), uz(3, 15), u01(0, 1), big(15, 40);
  std::normal_distribution<double> noise(0, noise_px);
  const int outliers = static_cast<int>(outlier_fraction * n);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d X_cam = camera.left().unproject(Eigen::Vector2d(uu(rng), uv(rng)), uz(rng));
    const auto px = camera.project(X_cam);
    ss::PoseObservation o;
    o.point_map = p.truth * X_cam;
    o.sigma_px = 1.0;
    o.left_px = px->left + Eigen::Vector2d(noise(rng), noise(rng));
    o.u_right = u01(rng) < 0.3 ? -1.0 : px->u_right + noise(rng);
    const bool bad = i < outliers;
    if (bad) {
      const double angle = 2 * M_PI * u01(rng);
      o.left_px += big(rng) * Eigen::Vector2d(std::cos(angle), std::sin(angle));
    }
    p.observations.push_back(o);
    p.outlier.push_back(bad);
  }
  return p;
}

}  // namespace

TEST(BundleAdjustment, RefinePoseRecoversAPerturbedPoseAndFlagsOutliers) {
  std::mt19937 rng(42);
  const PoseProblem p = makePoseProblem(150, 0.2, 0.5, rng);
  const pp::Pose guess = perturb(p.truth, rng, 0.03, 0.15);
  const auto r = ss::refinePose(p.observations, guess, testCamera());
  ASSERT_TRUE(r) << r.error();
  const pp::PoseDistance d = pp::poseDistance(r->T_map_cam, p.truth);
  EXPECT_LT(d.translation_m, 0.01);
  EXPECT_LT(d.rotation_rad, 0.002);
  ASSERT_EQ(r->inlier.size(), p.observations.size());
  int flagged = 0, missed = 0;
  for (std::size_t i = 0; i < p.outlier.size(); ++i) {
    if (p.outlier[i]) flagged += !r->inlier[i];
    if (!p.outlier[i]) missed += !r->inlier[i];
  }
  EXPECT_EQ(flagged, 30) << "every gross outlier is flagged";
  EXPECT_LE(missed, 2);
  EXPECT_EQ(r->inliers, 150 - flagged - missed);
  EXPECT_LT(r->rms_px, 1.0);
  // The covariance is symmetric positive definite.
  EXPECT_TRUE(r->covariance.isApprox(r->covariance.transpose(), 1e-9));
  const Eigen::LLT<pp::Matrix6d> llt(r->covariance);
  EXPECT_EQ(llt.info(), Eigen::Success);
  EXPECT_LT(std::sqrt(r->covariance.diagonal().tail<3>().maxCoeff()), 0.05);
}

TEST(BundleAdjustment, RefinePoseCovarianceMatchesTheErrors) {
  // Normalised estimation error squared over repeated trials: ~6 for a consistent 6-dof covariance
  // expressed in the camera frame (T_true = T_est * exp(delta)).
  std::mt19937 rng(9);
  double nees = 0;
  const int trials = 40;
  for (int t = 0; t < trials; ++t) {
    const PoseProblem p = makePoseProblem(60, 0.0, 0.8, rng);
    const auto r = ss::refinePose(p.observations, perturb(p.truth, rng, 0.01, 0.05), testCamera());
    ASSERT_TRUE(r) << r.error();
    const pp::Pose delta = r->T_map_cam.inverse() * p.truth;
    pp::Vector6d e;
    e << pp::logSO3(delta.linear()), delta.translation();
    nees += e.dot(r->covariance.ldlt().solve(e));
  }
  nees /= trials;
  EXPECT_GT(nees, 3.0);
  EXPECT_LT(nees, 10.0);
}

TEST(BundleAdjustment, RefinePoseFailsWithTooFewObservations) {
  std::mt19937 rng(1);
  const PoseProblem p = makePoseProblem(9, 0.0, 0.5, rng);
  const auto r = ss::refinePose(p.observations, p.truth, testCamera());
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("at least 10"), std::string::npos) << r.error();
  // Mostly outliers: too few inliers remain.
  const PoseProblem q = makePoseProblem(30, 0.8, 0.5, rng);
  EXPECT_FALSE(ss::refinePose(q.observations, q.truth, testCamera()));
}

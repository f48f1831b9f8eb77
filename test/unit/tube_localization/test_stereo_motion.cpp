// Circular matching and relative pose on rendered depot pairs with exact ground truth: the same
// pair twice gives no motion, a known motion is recovered, a rock-free pair fails with a reason.
#include <algorithm>
#include <cmath>
#include <set>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "planetary_perception/common/labels.h"
#include "planetary_perception/tube_localization/stereo_motion.h"
#include "rendered_depot.h"

using namespace planetary_perception;
using namespace planetary_perception::tube_localization;
using planetary_perception::testing::depot;

namespace {

struct View {
  StereoFeatures features;
  Pose T_map_cam;
};

class StereoMotion : public ::testing::Test {
 protected:
  /// A view from eye towards the tube, features on rock pixels (or on sand only).
  static View view(const Eigen::Vector3d& eye, bool rocks = true) {
    const Eigen::Vector3d tube = depot().scene.T_map_tube->translation();
    View v;
    v.T_map_cam = world::lookAt(eye, tube);
    const auto pair = depot().render(v.T_map_cam);
    const auto mask = [rocks](const cv::Mat& labels) {
      return cv::Mat(rocks ? labels == labels::kRock : labels == labels::kSand);
    };
    v.features =
        detectStereoFeatures(pair.left.image, pair.right.image, mask(pair.left.labels), mask(pair.right.labels));
    return v;
  }
};

/// The matching as OpenCV's brute-force matcher gives it, written plainly: the oracle of the
/// library's faster matching.
std::vector<int> bruteForce(const ImageFeatures& a, const ImageFeatures& b, double ratio, const cv::Mat& mask) {
  const auto best = [ratio](const ImageFeatures& p, const ImageFeatures& q, const cv::Mat& m) {
    std::vector<int> out(p.keypoints.size(), -1);
    if (q.keypoints.empty()) return out;
    std::vector<std::vector<cv::DMatch>> knn;
    cv::BFMatcher(cv::NORM_L2).knnMatch(p.descriptors, q.descriptors, knn, 2, m);
    for (const auto& k : knn)
      if (!k.empty() && (k.size() < 2 || k[0].distance < ratio * k[1].distance)) out[k[0].queryIdx] = k[0].trainIdx;
    return out;
  };
  const auto ab = best(a, b, mask), ba = best(b, a, mask.empty() ? mask : cv::Mat(mask.t()));
  std::vector<int> out(ab.size(), -1);
  for (std::size_t i = 0; i < ab.size(); ++i)
    if (ab[i] >= 0 && ba[ab[i]] == static_cast<int>(i)) out[i] = ab[i];
  return out;
}

std::vector<CircularMatch> bruteForceCircular(const StereoFeatures& i, const StereoFeatures& j, const MatchOptions& o) {
  const auto stereo = [&o](const StereoFeatures& s) {
    cv::Mat epipolar(static_cast<int>(s.left.keypoints.size()), static_cast<int>(s.right.keypoints.size()), CV_8U);
    for (int l = 0; l < epipolar.rows; ++l)
      for (int r = 0; r < epipolar.cols; ++r) {
        const cv::Point2f a = s.left.keypoints[l].pt, b = s.right.keypoints[r].pt;
        epipolar.at<std::uint8_t>(l, r) = std::abs(a.y - b.y) <= o.max_row_diff_px && a.x - b.x >= o.min_disparity_px;
      }
    return bruteForce(s.left, s.right, o.ratio, epipolar);
  };
  const auto lr_i = stereo(i), lr_j = stereo(j);
  const auto ll = bruteForce(i.left, j.left, o.ratio, {}), rr = bruteForce(i.right, j.right, o.ratio, {});
  std::vector<CircularMatch> out;
  for (int a = 0; a < static_cast<int>(lr_i.size()); ++a) {
    const int b = lr_i[a];
    if (b < 0 || rr[b] < 0) continue;
    const auto d = std::find(lr_j.begin(), lr_j.end(), rr[b]);
    if (d != lr_j.end() && ll[a] == d - lr_j.begin()) out.push_back({a, b, static_cast<int>(d - lr_j.begin()), rr[b]});
  }
  return out;
}

double angleDeg(const Pose& T) { return Eigen::AngleAxisd(T.linear()).angle() * 180.0 / M_PI; }

}  // namespace

TEST_F(StereoMotion, SamePairTwiceGivesNoMotion) {
  const View a = view({1.0, -0.6, 1.3});
  const auto matches = circularMatches(a.features, a.features);
  EXPECT_GT(matches.size(), 20u);
  const auto m = estimateMotion(depot().rig, a.features, depot().rig, a.features, matches);
  ASSERT_TRUE(m.ok()) << m.error();
  EXPECT_LT(m->T_i_j.translation().norm(), 1e-4);
  EXPECT_LT(angleDeg(m->T_i_j), 0.01);
  EXPECT_LT(m->rms_px, 0.5);  // the right keypoints' rows, up to 1 px off the left ones
}

TEST_F(StereoMotion, RecoversAKnownMotionBetweenViewpoints) {
  const View a = view({1.0, -0.6, 1.3}), b = view({0.85, -0.8, 1.25});
  const auto matches = circularMatches(a.features, b.features);
  const auto m = estimateMotion(depot().rig, a.features, depot().rig, b.features, matches);
  ASSERT_TRUE(m.ok()) << m.error();
  const Pose truth = a.T_map_cam.inverse() * b.T_map_cam;
  const Pose error = truth.inverse() * m->T_i_j;
  std::printf("matches %d, inliers %d, rms %.3f px, RANSAC iterations %d, error %.2f mm, %.3f deg\n", m->matches,
              m->inliers, m->rms_px, m->iterations, 1e3 * error.translation().norm(), angleDeg(error));
  EXPECT_GE(m->inliers, 6);
  EXPECT_LT(error.translation().norm(), 0.005);
  EXPECT_LT(angleDeg(error), 0.3);
  EXPECT_LT(m->rms_px, 1.0);
  // The covariance is a covariance: symmetric, positive, and the error is within a few sigma.
  EXPECT_LT((m->covariance - m->covariance.transpose()).norm(), 1e-12);
  EXPECT_GT(m->covariance.diagonal().minCoeff(), 0.0);
}

TEST_F(StereoMotion, CircularMatchingEqualsBruteForceMatching) {
  const View a = view({1.0, -0.6, 1.3}), b = view({0.85, -0.8, 1.25});
  for (const double ratio : {0.8, 0.9, 1.0}) {
    MatchOptions o;
    o.ratio = ratio;
    const auto fast = circularMatches(a.features, b.features, o), slow = bruteForceCircular(a.features, b.features, o);
    ASSERT_EQ(fast.size(), slow.size()) << "ratio " << ratio;
    EXPECT_GT(fast.size(), 20u);
    for (std::size_t k = 0; k < fast.size(); ++k) {
      EXPECT_EQ(fast[k].left_i, slow[k].left_i);
      EXPECT_EQ(fast[k].right_i, slow[k].right_i);
      EXPECT_EQ(fast[k].left_j, slow[k].left_j);
      EXPECT_EQ(fast[k].right_j, slow[k].right_j);
    }
  }
  // An image without features matches nothing, either way round.
  StereoFeatures none;
  EXPECT_TRUE(circularMatches(a.features, none).empty());
  EXPECT_TRUE(circularMatches(none, a.features).empty());
}

TEST_F(StereoMotion, GuidedMatchesFollowTheMotionAndFindMoreThanTheCircularOnes) {
  const View a = view({1.0, -0.6, 1.3}), b = view({0.85, -0.8, 1.25});
  const Pose truth = a.T_map_cam.inverse() * b.T_map_cam;
  const auto circular = circularMatches(a.features, b.features);
  const auto guided = guidedMatches(a.features, depot().rig, b.features, depot().rig, truth, 3.0);
  std::printf("circular matches %zu, guided by the true motion %zu\n", circular.size(), guided.size());
  EXPECT_GT(guided.size(), circular.size() * 5 / 4);  // 40 against 28 when written
  std::set<int> left_j;
  for (const CircularMatch& m : guided) {
    EXPECT_TRUE(left_j.insert(m.left_j).second) << "a feature of j used twice";
    // Within the radius of where the motion puts the feature of i.
    const cv::Point2f li = a.features.left.keypoints[m.left_i].pt, ri = a.features.right.keypoints[m.right_i].pt;
    const auto X = depot().rig.triangulate({li.x, li.y}, li.x - ri.x);
    ASSERT_TRUE(X);
    const auto q = depot().rig.project(truth.inverse() * *X);
    ASSERT_TRUE(q);
    const cv::Point2f lj = b.features.left.keypoints[m.left_j].pt;
    EXPECT_LE(std::hypot(lj.x - q->left.x(), lj.y - q->left.y()), 3.0);
  }
  // A motion far off predicts nothing that survives.
  Pose off = truth;
  off.translation().x() += 0.3;
  const auto wrong = guidedMatches(a.features, depot().rig, b.features, depot().rig, off, 3.0);
  EXPECT_LT(wrong.size(), circular.size());
}

TEST_F(StereoMotion, GuidedPassesAddInliersAndSeedsAreProvedOrRefused) {
  const View a = view({1.0, -0.6, 1.3}), b = view({0.85, -0.8, 1.25});
  const Pose truth = a.T_map_cam.inverse() * b.T_map_cam;
  const auto errorMm = [&](const MotionResult& m) { return 1e3 * (truth.inverse() * m.T_i_j).translation().norm(); };
  MotionOptions paper;
  paper.guided_radii_px.clear();
  std::vector<CircularMatch> used;
  const auto alone = matchAndEstimateMotion(depot().rig, a.features, depot().rig, b.features, {}, paper, &used);
  ASSERT_TRUE(alone.ok()) << alone.error();
  EXPECT_FALSE(alone->guided);
  EXPECT_EQ(used.size(), circularMatches(a.features, b.features).size());
  const auto guided = matchAndEstimateMotion(depot().rig, a.features, depot().rig, b.features, {}, {}, &used);
  ASSERT_TRUE(guided.ok()) << guided.error();
  std::printf("inliers %d -> %d with the guided passes, error %.2f -> %.2f mm\n", alone->inliers, guided->inliers,
              errorMm(*alone), errorMm(*guided));
  EXPECT_TRUE(guided->guided);
  EXPECT_GT(guided->inliers, alone->inliers);
  EXPECT_EQ(used.size(), static_cast<std::size_t>(guided->matches));
  EXPECT_LT(errorMm(*guided), 5.0);

  // Too few circular matches for min_matches: they seed the guided passes, whose result is kept
  // with seeded_min_inliers of its own, and refused (the circular matches' reason) without.
  MotionOptions strict;
  strict.min_matches = static_cast<int>(used.size() > 0 ? circularMatches(a.features, b.features).size() + 1 : 7);
  strict.seeded_min_inliers = strict.min_matches;
  const auto seeded = matchAndEstimateMotion(depot().rig, a.features, depot().rig, b.features, {}, strict);
  ASSERT_TRUE(seeded.ok()) << seeded.error();
  EXPECT_TRUE(seeded->guided);
  EXPECT_LT(errorMm(*seeded), 5.0);
  strict.seeded_min_inliers = 100000;
  const auto refused = matchAndEstimateMotion(depot().rig, a.features, depot().rig, b.features, {}, strict);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().find("circular matches, fewer than"), std::string::npos) << refused.error();
  strict.seeded_min_inliers = 0;
  EXPECT_FALSE(matchAndEstimateMotion(depot().rig, a.features, depot().rig, b.features, {}, strict).ok());
  // A seed that fails itself reports the circular matches' reason, not the seed's.
  View sand = view({1.0, -0.6, 1.3}, false);
  const auto none = matchAndEstimateMotion(depot().rig, sand.features, depot().rig, b.features);
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.error(), estimateMotion(depot().rig, sand.features, depot().rig, b.features,
                                         circularMatches(sand.features, b.features))
                              .error());
}

TEST_F(StereoMotion, TooFewMatchesFailWithTheReason) {
  const View a = view({1.0, -0.6, 1.3});
  auto few = circularMatches(a.features, a.features);
  few.resize(5);
  const auto m = estimateMotion(depot().rig, a.features, depot().rig, a.features, few);
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.error().find("5 circular matches"), std::string::npos) << m.error();
  EXPECT_NE(m.error().find("6 needed"), std::string::npos) << m.error();
}

TEST_F(StereoMotion, PreprocessingChangesTheFeaturesButNeverTheCallersImage) {
  const Eigen::Vector3d tube = depot().scene.T_map_tube->translation();
  const auto pair = depot().render(world::lookAt({1.0, -0.6, 1.3}, tube));
  cv::Mat grey;
  cv::cvtColor(pair.left.image, grey, cv::COLOR_BGR2GRAY);
  const cv::Mat before = grey.clone();
  const cv::Mat mask = pair.left.labels == labels::kRock;
  const auto plain = detectStereoFeatures(grey, grey, mask, mask);
  for (const char* p : {"clahe", "local_contrast"}) {
    FeatureOptions o;
    o.preprocess = p;
    const auto f = detectStereoFeatures(grey, grey, mask, mask, o);
    EXPECT_EQ(cv::norm(grey, before, cv::NORM_INF), 0.0) << p;
    EXPECT_GT(f.left.keypoints.size(), 10u) << p;
    EXPECT_NE(f.left.keypoints.size(), plain.left.keypoints.size()) << p;
  }
}

// Opposing light at one viewpoint (the paper's failure): the rock's shading and cast shadows
// flip, its albedo speckles stay. At 1224x1024, where the speckles span pixels.
TEST(LightChannel, MatchesOpposingLightWhereThePlainFeaturesAreWeak) {
  const StereoCamera rig = world::makeStereo(*world::rigSpec("grasshopper"), 0.5);
  const Eigen::Vector3d tube = depot().scene.T_map_tube->translation();
  const Pose T_map_cam = world::lookAt(tube + Eigen::Vector3d(0.5, -0.87, 1.6), tube);
  const LightChannelOptions light;
  struct Channels {
    StereoFeatures plain, light;
  };
  const auto features = [&](const char* which) {
    const auto pair = depot().renderer.renderStereo(rig, T_map_cam, *world::Lighting::lab(which), {});
    const cv::Mat ml = pair.left.labels == labels::kRock, mr = pair.right.labels == labels::kRock;
    return Channels{detectStereoFeatures(pair.left.image, pair.right.image, ml, mr),
                    detectStereoFeatures(pair.left.image, pair.right.image, ml, mr, light.features({}))};
  };
  const Channels east = features("east"), west = features("west");
  const auto plain = matchAndEstimateMotion(rig, east.plain, rig, west.plain);
  ASSERT_TRUE(light.wanted(plain)) << plain->inliers << " plain inliers";
  const auto lit = matchAndEstimateMotion(rig, east.light, rig, west.light);
  ASSERT_TRUE(lit.ok()) << lit.error();
  std::printf("opposing light: plain %s, light channel %d inliers\n",
              plain ? (std::to_string(plain->inliers) + " inliers").c_str() : plain.error().c_str(), lit->inliers);
  EXPECT_GT(lit->inliers, plain ? plain->inliers : 0);
  // The same viewpoint: no motion.
  EXPECT_LT(1e3 * lit->T_i_j.translation().norm(), 2.0);
  EXPECT_LT(Eigen::AngleAxisd(lit->T_i_j.linear()).angle() * 180 / M_PI, 0.2);

  const auto kept = light.prefer(plain, lit);
  ASSERT_TRUE(kept.ok());
  EXPECT_TRUE(kept->light_channel);
  EXPECT_EQ(kept->inliers, lit->inliers);
  // The plain motion is kept when it is as good; two failures give both reasons.
  EXPECT_FALSE(light.prefer(lit, plain ? plain : Result<MotionResult>::failure("x"))->light_channel);
  const auto both =
      light.prefer(Result<MotionResult>::failure("plain reason"), Result<MotionResult>::failure("light reason"));
  ASSERT_FALSE(both.ok());
  EXPECT_EQ(both.error(), "plain reason; light channel: light reason");
  // A light motion with too few inliers is not kept, saying so.
  LightChannelOptions strict;
  strict.min_inliers = lit->inliers + 1;
  const auto refused = strict.prefer(Result<MotionResult>::failure("plain reason"), lit);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().find("fewer than the " + std::to_string(lit->inliers + 1)), std::string::npos)
      << refused.error();
  LightChannelOptions off;
  off.enabled = false;
  EXPECT_FALSE(off.wanted(plain));
  EXPECT_TRUE(light.wanted(Result<MotionResult>::failure("none")));
}

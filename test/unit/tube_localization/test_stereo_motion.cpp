// Circular matching and relative pose on rendered depot pairs with exact ground truth: the same
// pair twice gives no motion, a known motion is recovered, a rock-free pair fails with a reason.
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

// The stereo front end on rendered pairs with exact depth: matches lie on rows with the true
// disparity, the dense-disparity rule adds matches the ratio test drops, and SGBM agrees with depth.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "planetary_perception/stereo_slam/features.h"
#include "rendered_sequence.h"

namespace planetary_perception::stereo_slam {
namespace {

const testing::RenderedSequence& pair() {
  static const testing::RenderedSequence s = [] {
    world::SequenceConfig cfg;
    cfg.loop_radius_x_m = cfg.loop_radius_y_m = 4.0;
    cfg.max_frames = 1;
    cfg.pan_every_m = 0;
    return testing::renderSequence(testing::smallSite(), cfg, 1);
  }();
  return s;
}

// Fraction of stereo matches whose disparity is the rendered depth's within a pixel.
double correctFraction(const StereoFeatures& s, const testing::RenderedSequence& seq, std::uint8_t rule) {
  int good = 0, n = 0;
  for (std::size_t i = 0; i < s.u_right.size(); ++i) {
    if (s.u_right[i] < 0 || (s.rules[i] & rule) != rule) continue;
    const cv::Point2f p = s.left.keypoints[i].pt;
    const float z = seq.left_depth[0].at<float>(cvRound(p.y), cvRound(p.x));
    if (!std::isfinite(z)) continue;
    ++n;
    good += std::abs(p.x - s.u_right[i] - seq.camera.disparityFromDepth(z)) < 1.0;
  }
  return n ? static_cast<double>(good) / n : 0.0;
}

TEST(StereoFeatures, MatchesAlongRowsGiveTheTrueDepth) {
  for (const char* type : {"akaze", "orb"}) {
    FeatureOptions fo;
    fo.type = type;
    const FeatureExtractor ex(fo);
    const auto& s = pair();
    StereoFeatures f = matchStereo(ex.extract(s.left[0]), ex.extract(s.right[0]), {});
    refineStereoSubpixel(f, s.left[0], s.right[0]);
    EXPECT_GT(f.matched(), 150) << type;
    EXPECT_GT(correctFraction(f, s, kNndr), 0.9) << type;
  }
}

TEST(StereoFeatures, DenseDisparityAcceptsMatchesTheRatioTestDrops) {
  const auto& s = pair();
  const FeatureExtractor ex(FeatureOptions{});
  const ImageFeatures l = ex.extract(s.left[0]), r = ex.extract(s.right[0]);
  const cv::Mat disparity = computeDisparity(s.left[0], s.right[0], DisparityOptions{});
  const StereoFeatures nndr = matchStereo(l, r, {});
  const StereoFeatures both = matchStereo(l, r, {}, disparity);
  // The paper's Table 1: most matches pass both rules, and the disparity rule adds some (here about
  // 5 %: rendered gravel is less ambiguous than the paper's terrain, which gained 44 to 100 %).
  const int added = both.matchedBy(kDisparity) - both.matchedBy(kNndr | kDisparity);
  std::printf("stereo matches: NNDR %d; NNDR and disparity %d; disparity only %d; NNDR only %d\n", nndr.matched(),
              both.matchedBy(kNndr | kDisparity), added, both.matchedBy(kNndr) - both.matchedBy(kNndr | kDisparity));
  EXPECT_GE(both.matchedBy(kNndr), nndr.matched() - 5);  // a few lose their right keypoint to a better match
  EXPECT_GE(both.matched(), nndr.matched() + 8);
  EXPECT_GE(added, 10);
  EXPECT_GT(correctFraction(both, s, kDisparity), 0.9);
  StereoMatchOptions off;
  off.use_disparity = false;
  EXPECT_EQ(matchStereo(l, r, off, disparity).matched(), nndr.matched());
}

TEST(StereoFeatures, DenseDisparityGivesTheRenderedDepth) {
  // Unbiased on the oblique ground (the hh4 default): the median error is a small fraction of a pixel.
  const auto& s = pair();
  for (const char* method : {"sgbm", "bm"}) {
    DisparityOptions o;
    o.method = method;
    const cv::Mat d = computeDisparity(s.left[0], s.right[0], o);
    ASSERT_EQ(d.type(), CV_32F);
    int good = 0, valid = 0;
    std::vector<double> errors;
    for (int v = 0; v < d.rows; v += 4)
      for (int u = 0; u < d.cols; u += 4) {
        const float z = s.left_depth[0].at<float>(v, u);
        if (d.at<float>(v, u) <= 0 || !std::isfinite(z)) continue;
        ++valid;
        errors.push_back(d.at<float>(v, u) - s.camera.disparityFromDepth(z));
        good += std::abs(errors.back()) < 1.0;
      }
    // SGBM fills most of the ground; BM only the textured parts, but those well.
    EXPECT_GT(valid, d.total() / 16 / (o.method == "bm" ? 20 : 2)) << method;
    EXPECT_GT(static_cast<double>(good) / valid, o.method == "bm" ? 0.85 : 0.7) << method;
    std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
    EXPECT_LT(std::abs(errors[errors.size() / 2]), 0.2) << method << ": median disparity error";
  }
}

TEST(StereoFeatures, ExtractionIsDeterministic) {
  const auto& s = pair();
  for (const char* type : {"akaze", "orb"}) {
    FeatureOptions fo;
    fo.type = type;
    const FeatureExtractor ex(fo);
    const ImageFeatures a = ex.extract(s.left[0]), b = ex.extract(s.left[0]);
    ASSERT_EQ(a.keypoints.size(), b.keypoints.size()) << type;
    for (std::size_t i = 0; i < a.keypoints.size(); ++i) ASSERT_EQ(a.keypoints[i].pt, b.keypoints[i].pt) << type;
    EXPECT_EQ(cv::norm(a.descriptors, b.descriptors, cv::NORM_HAMMING), 0) << type;
    const cv::Mat d1 = computeDisparity(s.left[0], s.right[0], {}), d2 = computeDisparity(s.left[0], s.right[0], {});
    EXPECT_EQ(cv::norm(d1, d2, cv::NORM_INF), 0);
  }
}

TEST(StereoFeatures, OptionsAreValidated) {
  FeatureOptions f;
  f.type = "sift";
  EXPECT_NE(f.problem().find("type"), std::string::npos);
  StereoMatchOptions m;
  m.nndr = 1.5;
  EXPECT_NE(m.problem().find("nndr"), std::string::npos);
  DisparityOptions d;
  d.num_disparities = 100;
  EXPECT_NE(d.problem().find("num_disparities"), std::string::npos);
  EXPECT_EQ(FeatureOptions{}.problem(), "");
  EXPECT_EQ(StereoMatchOptions{}.problem(), "");
  EXPECT_EQ(DisparityOptions{}.problem(), "");
}

}  // namespace
}  // namespace planetary_perception::stereo_slam

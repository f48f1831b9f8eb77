// The confidence filter of dense disparity and its evaluation: PFM reading, hand-counted scores,
// SSIM and the right-to-left warp on synthetic pairs, the filter on a corrupted patch, and plain
// against filtered SGBM on the real Middlebury 2014 motorcycle pair (quarter resolution).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "planetary_perception/stereo_slam/disparity.h"

namespace planetary_perception::stereo_slam {
namespace {

namespace fs = std::filesystem;

constexpr float kInf = std::numeric_limits<float>::infinity();

// A PFM of `image` (CV_32FC1), rows bottom to top, in either byte order.
void writePfm(const std::string& path, const cv::Mat& image, bool little_endian) {
  std::ofstream out(path, std::ios::binary);
  out << "Pf\n" << image.cols << " " << image.rows << "\n" << (little_endian ? "-1.0" : "1.0") << "\n";
  const std::uint32_t one = 1;
  std::uint8_t first = 0;
  std::memcpy(&first, &one, 1);
  const bool swap = little_endian != (first == 1);
  for (int v = image.rows - 1; v >= 0; --v) {
    for (int u = 0; u < image.cols; ++u) {
      char bytes[4];
      std::memcpy(bytes, &image.at<float>(v, u), 4);
      if (swap) {
        std::swap(bytes[0], bytes[3]);
        std::swap(bytes[1], bytes[2]);
      }
      out.write(bytes, 4);
    }
  }
}

// Smooth random texture (CV_8UC1) of full contrast.
cv::Mat texture(cv::Size size, int seed) {
  cv::Mat noise(size, CV_32FC1);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::UNIFORM, 0.0, 1.0);
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), 1.5);
  cv::normalize(noise, noise, 0, 255, cv::NORM_MINMAX);
  cv::Mat out;
  noise.convertTo(out, CV_8U);
  return out;
}

// A rectified pair of constant integer disparity d: left(u, v) = right(u - d, v).
void shiftedPair(int d, cv::Mat& left, cv::Mat& right) {
  const cv::Mat wide = texture(cv::Size(200 + d, 120), 7);
  right = wide(cv::Rect(d, 0, 200, 120)).clone();
  left = wide(cv::Rect(0, 0, 200, 120)).clone();
}

TEST(DisparityPfm, RoundTripBothByteOrders) {
  cv::Mat image = (cv::Mat_<float>(2, 3) << 1.5f, -2.25f, kInf, 0.0f, 1e6f, 3.125f);
  for (const bool little : {true, false}) {
    const std::string path = (fs::temp_directory_path() / ("pp_test_disparity.pfm")).string();
    writePfm(path, image, little);
    const Result<cv::Mat> read = readPfm(path);
    ASSERT_TRUE(read.ok()) << read.error();
    ASSERT_EQ(read->size(), image.size());
    for (int v = 0; v < 2; ++v)
      for (int u = 0; u < 3; ++u) EXPECT_EQ(read->at<float>(v, u), image.at<float>(v, u)) << v << "," << u;
    fs::remove(path);
  }
  EXPECT_FALSE(readPfm("/nonexistent/x.pfm").ok());
  const std::string bad = (fs::temp_directory_path() / "pp_test_disparity_bad.pfm").string();
  std::ofstream(bad) << "P6\n3 2\n255\n";
  EXPECT_FALSE(readPfm(bad).ok());
  std::ofstream(bad) << "Pf\n3 2\n-1.0\nabc";  // truncated data
  EXPECT_FALSE(readPfm(bad).ok());
  fs::remove(bad);
}

TEST(DisparityScore, HandCounts) {
  const cv::Mat truth = (cv::Mat_<float>(1, 6) << 10, 10, 10, 10, kInf, 10);
  const cv::Mat estimate = (cv::Mat_<float>(1, 6) << 10.5f, 11.5f, 12.5f, 0, 5, 10);
  const cv::Mat mask = (cv::Mat_<std::uint8_t>(1, 6) << 255, 255, 128, 255, 255, 0);
  const DisparityScores s = scoreDisparity(estimate, truth, mask);
  EXPECT_EQ(s.evaluated, 4);            // inf truth and mask 0 are left out
  EXPECT_DOUBLE_EQ(s.bad1, 3.0 / 4.0);  // 1.5, 2.5 and the unknown pixel
  EXPECT_DOUBLE_EQ(s.bad2, 2.0 / 4.0);  // 2.5 and the unknown pixel
  EXPECT_DOUBLE_EQ(s.epe, 4.5 / 3.0);   // the unknown pixel is not in the EPE
  EXPECT_DOUBLE_EQ(s.density, 3.0 / 4.0);
  EXPECT_DOUBLE_EQ(s.bad1_known, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(s.bad2_known, 1.0 / 3.0);
  EXPECT_EQ(scoreDisparity(estimate, truth).evaluated, 5);  // no mask: every finite truth
}

TEST(DisparitySsim, OneWithItselfLowerWithNoise) {
  const cv::Mat image = texture(cv::Size(120, 80), 3);
  const cv::Mat same = ssimMap(image, image);
  ASSERT_EQ(same.type(), CV_32FC1);
  double lo = 0, hi = 0;
  cv::minMaxLoc(same, &lo, &hi);
  EXPECT_NEAR(lo, 1.0, 1e-4);
  EXPECT_NEAR(hi, 1.0, 1e-4);

  cv::Mat noise(image.size(), CV_32FC1), noisy;
  cv::RNG(5).fill(noise, cv::RNG::NORMAL, 0.0, 25.0);
  image.convertTo(noisy, CV_32F);
  noisy += noise;
  const double mean_noisy = cv::mean(ssimMap(image, noisy))[0];
  EXPECT_LT(mean_noisy, 0.8);
  EXPECT_GT(mean_noisy, 0.0);
}

TEST(DisparityWarp, ShiftedPairGivesBackTheLeftImage) {
  cv::Mat left, right;
  shiftedPair(9, left, right);
  cv::Mat disparity(left.size(), CV_32FC1, cv::Scalar(9.0f));
  disparity.col(20) = 0.0f;  // unknown: invalid in the warp
  const cv::Mat warped = warpRightToLeft(right, disparity);
  ASSERT_EQ(warped.type(), CV_32FC1);
  int compared = 0;
  for (int v = 0; v < left.rows; ++v) {
    for (int u = 0; u < left.cols; ++u) {
      const float w = warped.at<float>(v, u);
      if (u < 9 || u == 20) {
        EXPECT_TRUE(std::isnan(w)) << u;  // outside the right image, or unknown disparity
        continue;
      }
      ASSERT_NEAR(w, left.at<std::uint8_t>(v, u), 1e-3) << v << "," << u;
      ++compared;
    }
  }
  EXPECT_EQ(compared, left.rows * (left.cols - 10));
  // A half-pixel disparity interpolates between neighbours.
  disparity.setTo(9.5f);
  const cv::Mat half = warpRightToLeft(right, disparity);
  EXPECT_NEAR(half.at<float>(50, 100), 0.5 * (right.at<std::uint8_t>(50, 90) + right.at<std::uint8_t>(50, 91)), 1e-3);
}

// The pair of disparity 8 with a patch of noise in the right image; left columns [px + 8, px + 8 + pw)
// of rows [py, py + ph) see the noise.
constexpr int kD = 8, kPx = 80, kPy = 40, kPw = 40, kPh = 40;
void corruptedPair(cv::Mat& left, cv::Mat& right) {
  shiftedPair(kD, left, right);
  cv::Mat patch = right(cv::Rect(kPx, kPy, kPw, kPh));
  cv::RNG(11).fill(patch, cv::RNG::UNIFORM, 0, 256);
}

// Fractions of known pixels inside the corrupted region (shrunk by a margin) and outside it.
void knownFractions(const cv::Mat& disparity, int first_column, double& inside, double& outside) {
  const int m = 4;
  const cv::Rect region(kPx + kD + m, kPy + m, kPw - 2 * m, kPh - 2 * m);
  const cv::Rect around(kPx + kD - 8, kPy - 8, kPw + 16, kPh + 16);
  int in = 0, in_known = 0, out = 0, out_known = 0;
  for (int v = 0; v < disparity.rows; ++v) {
    for (int u = first_column; u < disparity.cols; ++u) {
      const bool k = disparity.at<float>(v, u) > 0;
      if (region.contains({u, v})) {
        ++in;
        in_known += k;
      } else if (!around.contains({u, v})) {
        ++out;
        out_known += k;
      }
    }
  }
  inside = static_cast<double>(in_known) / in;
  outside = static_cast<double>(out_known) / out;
}

TEST(DisparityFilter, SsimRemovesACorruptedPatchAndKeepsTheRest) {
  cv::Mat left, right;
  corruptedPair(left, right);
  const cv::Mat truth(left.size(), CV_32FC1, cv::Scalar(static_cast<float>(kD)));
  ConfidenceOptions options;
  options.left_right_check = false;
  const cv::Mat filtered = filterDisparity(left, right, truth, options);
  double inside = 0, outside = 0;
  knownFractions(filtered, kD + 4, inside, outside);
  EXPECT_LT(inside, 0.05);
  EXPECT_GT(outside, 0.98);
}

TEST(DisparityFilter, SgbmWithBothChecksOnACorruptedPatch) {
  cv::Mat left, right;
  corruptedPair(left, right);
  DisparityOptions matcher;
  matcher.num_disparities = 32;
  ASSERT_EQ(ConfidenceOptions().problem(), "");
  const cv::Mat filtered = computeConfidentDisparity(left, right, matcher, ConfidenceOptions());
  double inside = 0, outside = 0;
  knownFractions(filtered, matcher.num_disparities + 8, inside, outside);  // SGBM's left band is unknown
  EXPECT_LT(inside, 0.2);
  EXPECT_GT(outside, 0.8);
  // What is kept is right.
  const cv::Mat truth(left.size(), CV_32FC1, cv::Scalar(static_cast<float>(kD)));
  const DisparityScores s = scoreDisparity(filtered, truth);
  EXPECT_LT(s.bad1_known, 0.01);
}

TEST(DisparityOptionsCheck, Problems) {
  ConfidenceOptions o;
  EXPECT_EQ(o.problem(), "");
  o.window = 4;
  EXPECT_NE(o.problem(), "");
  o = ConfidenceOptions();
  o.min_ssim = 1.5;
  EXPECT_NE(o.problem(), "");
  o = ConfidenceOptions();
  o.lr_max_diff_px = -1;
  EXPECT_NE(o.problem(), "");
}

// Middlebury 2014 motorcycle (quarter resolution). Filtering only turns pixels unknown, so under
// Middlebury's rule (unknown = bad) its bad-2px rate can never be lower than plain SGBM's; the
// test prints both rules and checks the one under which the filter is better: the bad-2px rate
// over the pixels each map estimates.
TEST(DisparityMiddlebury, FilteredSgbmBad2OverEstimatedPixelsBeatsPlainSgbm) {
  const fs::path dir = fs::path(PP_SHARED_DATA_DIR) / "middlebury2014_motorcycle_q";
  if (!fs::exists(dir / "disp0GT.pfm"))
    GTEST_SKIP() << dir << " is absent (the shared Middlebury 2014 motorcycle pair); the real-pair check is skipped";
  const cv::Mat left = cv::imread((dir / "im0.png").string(), cv::IMREAD_GRAYSCALE);
  const cv::Mat right = cv::imread((dir / "im1.png").string(), cv::IMREAD_GRAYSCALE);
  const cv::Mat mask = cv::imread((dir / "mask0nocc.png").string(), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(left.empty() || right.empty() || mask.empty());
  const Result<cv::Mat> truth = readPfm((dir / "disp0GT.pfm").string());
  ASSERT_TRUE(truth.ok()) << truth.error();
  ASSERT_EQ(truth->size(), left.size());

  DisparityOptions matcher;
  matcher.num_disparities = 80;  // calib.txt's ndisp = 70, rounded up to 16
  const cv::Mat plain = computeDisparity(left, right, matcher);
  const cv::Mat filtered = filterDisparity(left, right, plain, ConfidenceOptions(), matcher);
  const DisparityScores p = scoreDisparity(plain, *truth, mask);
  const DisparityScores f = scoreDisparity(filtered, *truth, mask);
  std::printf("Middlebury motorcycle (%d px): unknown = bad: bad1 %.2f%% -> %.2f%%, bad2 %.2f%% -> %.2f%%\n",
              p.evaluated, 100 * p.bad1, 100 * f.bad1, 100 * p.bad2, 100 * f.bad2);
  std::printf(
      "  over estimated pixels: bad1 %.2f%% -> %.2f%%, bad2 %.2f%% -> %.2f%%, EPE %.3f -> %.3f px, "
      "density %.2f%% -> %.2f%%\n",
      100 * p.bad1_known, 100 * f.bad1_known, 100 * p.bad2_known, 100 * f.bad2_known, p.epe, f.epe, 100 * p.density,
      100 * f.density);
  EXPECT_GT(p.evaluated, 100000);
  EXPECT_LT(f.bad2_known, p.bad2_known);
  EXPECT_LT(f.epe, p.epe);
  // Under the strict rule (unknown = bad) the filter cannot win: it only removes pixels (printed above).
}

}  // namespace
}  // namespace planetary_perception::stereo_slam

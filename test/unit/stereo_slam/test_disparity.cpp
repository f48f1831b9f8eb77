// The confidence filter of dense disparity and its evaluation: PFM reading, hand-counted scores,
// SSIM and the right-to-left warp on synthetic pairs, the filter on a corrupted patch, hole filling
// on hand-made rows, the full-width matcher, and plain against filtered (and filtered then filled)
// SGBM on the real Middlebury 2014 motorcycle pair (quarter resolution).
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

// One row of a disparity map (0: unknown).
cv::Mat row(const std::vector<float>& values) { return cv::Mat(values, true).reshape(1, 1); }

std::vector<float> values(const cv::Mat& m) { return std::vector<float>(m.begin<float>(), m.end<float>()); }

TEST(DisparityFill, FillsFromTheBackgroundSide) {
  HoleFillOptions o;
  o.median_window = 1;  // the scanline fill alone
  ASSERT_EQ(o.problem(), "");
  // Foreground (30) right of the hole, then left of it: the lower side (10) wins either way.
  EXPECT_EQ(values(fillDisparityHoles(row({10, 10, 0, 0, 0, 30, 30}), o)),
            (std::vector<float>{10, 10, 10, 10, 10, 30, 30}));
  EXPECT_EQ(values(fillDisparityHoles(row({30, 0, 0, 12.5f, 0, 12}), o)),
            (std::vector<float>{30, 12.5f, 12.5f, 12.5f, 12, 12}));
  // NaN and negative pixels are unknown as well.
  const float nan = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(values(fillDisparityHoles(row({20, nan, -3, 21}), o)), (std::vector<float>{20, 20, 20, 21}));
}

TEST(DisparityFill, RespectsTheMaximumGap) {
  HoleFillOptions o;
  o.median_window = 1;
  o.max_gap_px = 4;
  const cv::Mat five = row({8, 0, 0, 0, 0, 0, 9});
  EXPECT_EQ(values(fillDisparityHoles(five, o)), values(five));  // 5 > 4: stays unknown
  o.max_gap_px = 5;
  EXPECT_EQ(values(fillDisparityHoles(five, o)), (std::vector<float>{8, 8, 8, 8, 8, 8, 9}));
}

TEST(DisparityFill, LeavesBorderRunsAndEmptyRowsUnknown) {
  HoleFillOptions o;
  o.median_window = 1;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  // Runs touching the left or right border have one side only; NaN comes back as 0 (unknown).
  EXPECT_EQ(values(fillDisparityHoles(row({0, nan, 7, 0, 7, 0, 0}), o)), (std::vector<float>{0, 0, 7, 7, 7, 0, 0}));
  EXPECT_EQ(values(fillDisparityHoles(row({0, 0, 0, 0}), o)), (std::vector<float>{0, 0, 0, 0}));
}

TEST(DisparityFill, MedianSmoothsFilledPixelsOnly) {
  // Three rows with a hole in the middle one; the row fill gives it 5 (the lower side), and the
  // 3 x 3 median over the rows above and below (20) overrules it. Measured pixels stay as they are.
  cv::Mat d(3, 5, CV_32FC1, cv::Scalar(20.0f));
  d.at<float>(1, 0) = 5.0f;
  d.at<float>(1, 1) = d.at<float>(1, 2) = 0.0f;
  const cv::Mat filled = fillDisparityHoles(d, HoleFillOptions());
  EXPECT_FLOAT_EQ(filled.at<float>(1, 0), 5.0f);
  EXPECT_FLOAT_EQ(filled.at<float>(1, 2), 20.0f);
  for (int v = 0; v < 3; ++v)
    for (int u = 0; u < 5; ++u)
      if (d.at<float>(v, u) > 0) {
        EXPECT_FLOAT_EQ(filled.at<float>(v, u), d.at<float>(v, u)) << v << "," << u;
      }
  HoleFillOptions bad;
  bad.max_gap_px = 0;
  EXPECT_NE(bad.problem(), "");
  bad = HoleFillOptions();
  bad.median_window = 4;
  EXPECT_NE(bad.problem(), "");
}

TEST(DisparityFullWidth, MatchesTheBandThePlainMatcherLeavesUnknown) {
  cv::Mat left, right;
  shiftedPair(kD, left, right);
  DisparityOptions matcher;
  matcher.num_disparities = 32;
  const cv::Mat plain = computeDisparity(left, right, matcher);
  const cv::Mat full = computeFullWidthDisparity(left, right, matcher);
  ASSERT_EQ(full.size(), left.size());
  // Columns [kD + margin, num_disparities): matchable (their match is in the right image), but
  // outside OpenCV's search band.
  int band = 0, plain_known = 0, full_right = 0;
  for (int v = 4; v < left.rows - 4; ++v) {
    for (int u = kD + 4; u < matcher.num_disparities; ++u) {
      ++band;
      plain_known += plain.at<float>(v, u) > 0;
      full_right += std::abs(full.at<float>(v, u) - kD) <= 1.0f;
    }
  }
  EXPECT_LT(plain_known, band / 20);
  EXPECT_GT(full_right, band * 9 / 10);
}

/// A Middlebury 2014 pair: images, the non-occluded mask and the ground truth; empty Mats when a
/// file does not read.
struct MiddleburyPair {
  cv::Mat left, right, mask, truth;
  bool ok() const { return !left.empty() && !right.empty() && !mask.empty() && !truth.empty(); }
};

MiddleburyPair loadMiddlebury(const fs::path& dir) {
  MiddleburyPair p{cv::imread((dir / "im0.png").string(), cv::IMREAD_GRAYSCALE),
                   cv::imread((dir / "im1.png").string(), cv::IMREAD_GRAYSCALE),
                   cv::imread((dir / "mask0nocc.png").string(), cv::IMREAD_GRAYSCALE), cv::Mat()};
  if (const Result<cv::Mat> truth = readPfm((dir / "disp0GT.pfm").string())) p.truth = *truth;
  return p;
}

// Middlebury 2014 motorcycle (quarter resolution). Filtering only turns pixels unknown, so under
// Middlebury's rule (unknown = bad) its bad-2px rate can never be lower than plain SGBM's; the
// test prints both rules and checks the one under which the filter is better: the bad-2px rate
// over the pixels each map estimates.
TEST(DisparityMiddlebury, FilteredSgbmBad2OverEstimatedPixelsBeatsPlainSgbm) {
  const fs::path dir = fs::path(PP_SHARED_DATA_DIR) / "middlebury2014_motorcycle_q";
  if (!fs::exists(dir / "disp0GT.pfm"))
    GTEST_SKIP() << dir << " is absent (the shared Middlebury 2014 motorcycle pair); the real-pair check is skipped";
  const MiddleburyPair pair = loadMiddlebury(dir);
  ASSERT_TRUE(pair.ok()) << "cannot read the pair in " << dir;
  const cv::Mat &left = pair.left, &right = pair.right, &mask = pair.mask;
  ASSERT_EQ(pair.truth.size(), left.size());

  DisparityOptions matcher;
  matcher.num_disparities = 80;  // calib.txt's ndisp = 70, rounded up to 16
  const cv::Mat plain = computeDisparity(left, right, matcher);
  const cv::Mat filtered = filterDisparity(left, right, plain, ConfidenceOptions(), matcher);
  const DisparityScores p = scoreDisparity(plain, pair.truth, mask);
  const DisparityScores f = scoreDisparity(filtered, pair.truth, mask);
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

// The same pair under Middlebury's rule (unknown = bad): the filtered map with its holes filled
// beats plain SGBM of the same settings, both for the matcher as the SLAM runs it and over the
// full width (against the full-width matcher alone).
TEST(DisparityMiddlebury, FilteredAndFilledSgbmBad2BeatsPlainSgbm) {
  const fs::path dir = fs::path(PP_SHARED_DATA_DIR) / "middlebury2014_motorcycle_q";
  if (!fs::exists(dir / "disp0GT.pfm"))
    GTEST_SKIP() << dir << " is absent (the shared Middlebury 2014 motorcycle pair); the real-pair check is skipped";
  const MiddleburyPair pair = loadMiddlebury(dir);
  ASSERT_TRUE(pair.ok()) << "cannot read the pair in " << dir;
  const cv::Mat &left = pair.left, &right = pair.right, &mask = pair.mask;

  DisparityOptions matcher;
  matcher.num_disparities = 80;
  for (const bool full_width : {false, true}) {
    const cv::Mat plain =
        full_width ? computeFullWidthDisparity(left, right, matcher) : computeDisparity(left, right, matcher);
    const cv::Mat filled = fillDisparityHoles(filterDisparity(left, right, plain, ConfidenceOptions(), matcher));
    const DisparityScores p = scoreDisparity(plain, pair.truth, mask);
    const DisparityScores f = scoreDisparity(filled, pair.truth, mask);
    std::printf(
        "Middlebury motorcycle%s, plain -> filtered + filled: bad1 %.2f%% -> %.2f%%, bad2 %.2f%% -> %.2f%%, "
        "EPE %.3f -> %.3f px, density %.2f%% -> %.2f%%\n",
        full_width ? " (full width)" : "", 100 * p.bad1, 100 * f.bad1, 100 * p.bad2, 100 * f.bad2, p.epe, f.epe,
        100 * p.density, 100 * f.density);
    EXPECT_LT(f.bad2, p.bad2) << (full_width ? "full width" : "plain matcher");
    EXPECT_GT(f.density, p.density);
  }
}

}  // namespace
}  // namespace planetary_perception::stereo_slam

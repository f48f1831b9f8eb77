// Confidence filtering and evaluation of dense disparity (issue 9, dense mapping). The dense
// mapping paper rejects the pixels of an SGBM map whose photometric check fails: the left image is
// compared with the right image warped into the left view by the disparity, and pixels whose local
// structural similarity (SSIM) is below 0.4 are dropped. An explicit left-right check (the right
// view's disparity from the same matcher on mirrored images) removes occlusions and mismatches.
// scoreDisparity and readPfm measure a map against Middlebury 2014 ground truth.
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "planetary_perception/common/result.h"
#include "planetary_perception/stereo_slam/features.h"

namespace planetary_perception::stereo_slam {

/// The right image seen from the left view: I_{R->L}(u, v) = I_R(u - d(u, v), v), bilinear.
/// right: CV_8UC1 or CV_32FC1; disparity: CV_32FC1 of the left image, the same size. Returns
/// CV_32FC1 in the right image's units, NaN where d <= 0 (or not finite) or u - d falls outside.
cv::Mat warpRightToLeft(const cv::Mat& right, const cv::Mat& disparity);

/// Local SSIM of two single-channel images of intensities in 0..255 (CV_8U, or CV_32F in the same
/// units), with a Gaussian window of window x window pixels (sigma = 1.5 * window / 11, the
/// standard 11 px / 1.5 window scaled) and the standard constants (0.01 * 255)^2, (0.03 * 255)^2.
/// Non-finite pixels of either image are left out of every window (the weights of the others are
/// renormalised); NaN where a window has no finite pixel pair. Returns CV_32FC1.
cv::Mat ssimMap(const cv::Mat& a, const cv::Mat& b, int window = 7);

struct ConfidenceOptions {
  double min_ssim = 0.4;         ///< the paper's L_SSIM threshold; <= -1 disables the photometric check
  int window = 7;                ///< SSIM window (odd)
  bool left_right_check = true;  ///< explicit check against the right view's disparity
  double lr_max_diff_px = 1.0;   ///< |d_L(u) - d_R(u - d_L(u))| allowed
  /// The right view's disparity of the left-right check over the full width
  /// (computeFullWidthDisparity): the matcher leaves a band of num_disparities columns at the right
  /// view's right border unsearched, and without this every left pixel that maps into it fails the
  /// check (a band of the left image that was matched fine).
  bool lr_full_width = true;

  std::string problem() const;
};

/// computeDisparity over the full width: OpenCV's matchers leave the first num_disparities columns
/// unknown (not every candidate fits in the right image), so both images are padded on the left by
/// num_disparities replicated columns and the result is cropped back. Pixels whose true match lies
/// outside the right image get a guess from the padding, left to the confidence filter.
cv::Mat computeFullWidthDisparity(const cv::Mat& left, const cv::Mat& right, const DisparityOptions& matcher);

/// The disparity with unconfident pixels set to 0 (unknown): those whose SSIM between the left
/// image and the right image warped by the disparity is below min_ssim and, with
/// left_right_check, those whose right-view disparity (matcher(flip(right), flip(left)), flipped
/// back; `matcher` must be the options that produced `disparity`) is unknown or disagrees by more
/// than lr_max_diff_px. left, right: CV_8UC1; disparity: CV_32FC1 (<= 0: unknown).
cv::Mat filterDisparity(const cv::Mat& left, const cv::Mat& right, const cv::Mat& disparity,
                        const ConfidenceOptions& options, const DisparityOptions& matcher = DisparityOptions());

/// computeDisparity followed by filterDisparity with the same matcher options.
cv::Mat computeConfidentDisparity(const cv::Mat& left, const cv::Mat& right, const DisparityOptions& matcher,
                                  const ConfidenceOptions& confidence);

/// Hole filling after the confidence filter, as SGM does (Hirschmueller 2008): each run of unknown
/// pixels along a row is given the lower (background) of the two valid disparities that bound it,
/// because a hole next to a depth edge is mostly an occlusion of the far surface. The filled map is
/// for full-density consumers and the dense benchmark; 3-D points should come from the confident
/// (unfilled) map, since a filled pixel is a guess, not a measurement.
struct HoleFillOptions {
  int max_gap_px = 64;    ///< longer runs stay unknown (too little evidence of one surface across them)
  int median_window = 3;  ///< odd; a median of the known neighbours smooths filled pixels only; <= 1: none

  std::string problem() const;
};

/// The disparity (CV_32FC1, <= 0 or not finite: unknown) with the runs of unknown pixels that are
/// bounded on both sides in the row and at most max_gap_px long filled with min(left, right) of
/// the bounding disparities, then the filled pixels (only) replaced by the median of the known
/// pixels in their median_window x median_window neighbourhood. Runs that touch the image border
/// or are too long stay 0 (unknown). Known input pixels are returned unchanged.
cv::Mat fillDisparityHoles(const cv::Mat& disparity, const HoleFillOptions& options = HoleFillOptions());

/// Accuracy of a disparity map against ground truth, over the evaluated pixels: finite truth and
/// mask != 0. Under the Middlebury rule used by bad1/bad2, a pixel the estimate leaves unknown
/// (<= 0 or not finite) counts as bad; its error is not in the EPE. bad1_known/bad2_known are the
/// rates over the evaluated pixels the estimate knows (the rule that favours sparse maps).
struct DisparityScores {
  double bad1 = 0, bad2 = 0;              ///< fraction with |error| > 1 px / > 2 px, or unknown
  double epe = 0;                         ///< mean |error| (px) over known evaluated pixels
  double density = 0;                     ///< known fraction of the evaluated pixels
  double bad1_known = 0, bad2_known = 0;  ///< fraction with |error| > 1 px / > 2 px among the known
  int evaluated = 0;                      ///< pixels with finite truth and mask != 0
};

/// estimate, truth: CV_32FC1 of one size; mask: CV_8UC1 of that size, or empty for every pixel.
DisparityScores scoreDisparity(const cv::Mat& estimate, const cv::Mat& truth, const cv::Mat& mask = cv::Mat());

/// Reads a greyscale PFM (Middlebury's disparity format): "Pf", width height, scale (negative:
/// little-endian floats), rows stored bottom to top. Returns CV_32FC1, top row first.
Result<cv::Mat> readPfm(const std::string& path);

}  // namespace planetary_perception::stereo_slam

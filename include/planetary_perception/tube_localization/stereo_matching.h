// Features of a rectified stereo pair on rock pixels, and the four-way "circular" matching of the
// tube-localization paper (Eq. 6) between two pairs i and j:
//
//     I_i^L <-> I_i^R
//       |         |        a match is kept only when following the circle from a feature of
//     I_j^L <-> I_j^R      I_i^L leads back to the same feature
//
// Left-right matches must lie within `max_row_diff_px` rows (the epipolar constraint of rectified
// pairs) with a positive disparity; every leg is a mutual nearest neighbour passing Lowe's ratio
// test. Deterministic: no randomness, brute-force L2 matching (one matrix product per image pair,
// left-right candidates only within their rows).
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include "planetary_perception/common/camera_model.h"
#include "planetary_perception/common/se3.h"

namespace planetary_perception::tube_localization {

struct FeatureOptions {
  int max_features = 4000;           ///< per image, strongest first (0: all)
  double contrast_threshold = 0.02;  ///< SIFT's (OpenCV's default 0.04 finds few on rocks at 612 px)
  int mask_erode_px = 2;             ///< shrink the rock mask so that no descriptor straddles sand
  /// Before SIFT: "none", "clahe" (contrast-limited histogram equalisation, 8x8 tiles) or
  /// "local_contrast" (each pixel minus its local mean over its local standard deviation, a
  /// Gaussian window of `local_sigma_px`) or "log_highpass" (the logarithm minus its Gaussian
  /// blur of `local_sigma_px`), which take out part of the shading a light change brings.
  std::string preprocess = "none";
  double local_sigma_px = 8.0;
};

/// Keypoints and SIFT descriptors of one image, on the non-zero pixels of mask (empty: all).
struct ImageFeatures {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;  ///< CV_32F, one row per keypoint
};

struct StereoFeatures {
  ImageFeatures left, right;
};

/// mono8 or bgr8 images; masks mono8 (non-zero = usable, e.g. rock) or empty.
StereoFeatures detectStereoFeatures(const cv::Mat& left, const cv::Mat& right, const cv::Mat& mask_left,
                                    const cv::Mat& mask_right, const FeatureOptions& options = {});

struct MatchOptions {
  double ratio = 0.9;            ///< Lowe's ratio test on every leg (0.9 beat 0.8: see the README)
  double max_row_diff_px = 1.0;  ///< left-right rows (the paper: 1 px)
  double min_disparity_px = 0.5;
};

/// Indices of one feature in each of the four images.
struct CircularMatch {
  int left_i, right_i, left_j, right_j;
};

std::vector<CircularMatch> circularMatches(const StereoFeatures& i, const StereoFeatures& j,
                                           const MatchOptions& options = {});

/// The left-right leg of a pair: for each left feature its mutual match on the right (-1 where
/// none), within the epipolar band. The overloads below take it, so that a caller matching one
/// pair several times computes it once.
std::vector<int> stereoMatches(const StereoFeatures& pair, const MatchOptions& options = {});
std::vector<CircularMatch> circularMatches(const StereoFeatures& i, const std::vector<int>& stereo_i,
                                           const StereoFeatures& j, const std::vector<int>& stereo_j,
                                           const MatchOptions& options = {});

/// Matches a motion predicts (beyond the paper): each left-right match of pair i, triangulated and
/// moved into pair j by T_i_j, against the left-right matches of pair j that lie within radius_px
/// of its projection in both of j's images; of those, the nearest in descriptor distance (left
/// plus right) passing the ratio test among them, each match of j used once (the nearest wins).
/// More than the circular matching keeps (whose ratio test over the whole image refuses features
/// that look like others elsewhere: rock texture, a scale change), and all near the motion.
std::vector<CircularMatch> guidedMatches(const StereoFeatures& i, const StereoCamera& camera_i, const StereoFeatures& j,
                                         const StereoCamera& camera_j, const Pose& T_i_j, double radius_px,
                                         const MatchOptions& options = {});
std::vector<CircularMatch> guidedMatches(const StereoFeatures& i, const std::vector<int>& stereo_i,
                                         const StereoCamera& camera_i, const StereoFeatures& j,
                                         const std::vector<int>& stereo_j, const StereoCamera& camera_j,
                                         const Pose& T_i_j, double radius_px, const MatchOptions& options = {});

}  // namespace planetary_perception::tube_localization

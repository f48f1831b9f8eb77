// The front end of stereo SLAM on one rectified pair (the construction-mapping paper, Section
// 3.2.3): AKAZE (or ORB) features in both images, matched along rows. A left feature's nearest
// neighbour in the right image is accepted by either rule: the nearest-neighbour distance ratio
// (NNDR, 0.6), or agreement of its disparity with a dense disparity map (within 3 px), which keeps
// the ambiguous matches of homogeneous terrain that NNDR throws away. The dense map (SGBM with a
// left-right check) is computed at keyframes only, to limit the cost.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include "planetary_perception/common/camera_model.h"

namespace planetary_perception::stereo_slam {

struct FeatureOptions {
  std::string type = "akaze";       ///< "akaze" (the paper's) or "orb"
  double akaze_threshold = 0.0001;  ///< detector response threshold (the paper's Table 1 tries 1e-3 to 1e-5)
  int akaze_octaves = 3;
  int orb_features = 1000;  ///< per image
  int orb_levels = 4;
  double orb_scale_factor = 1.2;
  int max_features = 1000;  ///< keep the strongest, spread over a grid of cells (0: all)
  int grid_cells_x = 8, grid_cells_y = 6;

  std::string problem() const;
};

/// Keypoints and binary descriptors (CV_8U rows) of one image.
struct ImageFeatures {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
};

class FeatureExtractor {
 public:
  explicit FeatureExtractor(const FeatureOptions& options);
  /// grey: CV_8UC1 (colour is converted by the caller).
  ImageFeatures extract(const cv::Mat& grey) const;
  const FeatureOptions& options() const { return options_; }

 private:
  FeatureOptions options_;
  cv::Ptr<cv::Feature2D> detector_;
};

struct StereoMatchOptions {
  double nndr = 0.6;                  ///< the paper's distance ratio
  bool use_disparity = true;          ///< accept by dense-disparity agreement too, where a map is given
  double disparity_tolerance_px = 3;  ///< the paper's "difference ratio of 3"
  double row_tolerance_px = 2.0;      ///< |v_left - v_right| of a candidate, at octave 0 (scaled by keypoint size)
  double min_disparity_px = 0.5;
  double max_disparity_px = 160;
  int max_hamming = 100;  ///< a match farther than this is never accepted (bits)

  std::string problem() const;
};

/// Hamming distance of row ia of a and row ib of b (binary descriptors of the same width).
int hamming(const cv::Mat& a, int ia, const cv::Mat& b, int ib);

/// Which rule accepted a stereo match (both can).
enum StereoRule : std::uint8_t { kNone = 0, kNndr = 1, kDisparity = 2 };

/// Features of a rectified stereo pair: the left image's features with, for each, the matched
/// right column (negative: no stereo match) and the rules that accepted it.
struct StereoFeatures {
  ImageFeatures left;
  std::vector<float> u_right;       ///< per left keypoint; < 0 when unmatched
  std::vector<std::uint8_t> rules;  ///< StereoRule bits per left keypoint
  int matched() const;
  int matchedBy(std::uint8_t rule_mask) const;  ///< matches accepted by every rule in the mask
};

/// Matches left features to right ones along rows. disparity: CV_32F dense disparity of the left
/// image (<= 0 or NaN: unknown), or empty for NNDR only.
StereoFeatures matchStereo(const ImageFeatures& left, const ImageFeatures& right, const StereoMatchOptions& options,
                           const cv::Mat& disparity = cv::Mat());

/// Refines the right column of each stereo match to subpixel precision by SAD block matching along
/// the row (+- search_px about the matched keypoint, a parabola through the minimum), as ORB-SLAM
/// does: detector positions alone give depth errors of a pixel's worth at range.
void refineStereoSubpixel(StereoFeatures& features, const cv::Mat& left, const cv::Mat& right, int half_window = 5,
                          int search_px = 3);

struct DisparityOptions {
  std::string method = "sgbm";  ///< "sgbm" or "bm"
  /// SGBM's paths: "hh4" (4 directions, full passes), "sgbm" (OpenCV's default 5-direction single
  /// pass), "3way", "hh" (8 directions). The single-pass modes under-estimate the disparity of a
  /// ground plane seen obliquely (by 0.7 px / 0.25 px on the world's sites); hh4 does not.
  std::string sgbm_mode = "hh4";
  int num_disparities = 64;  ///< multiple of 16
  int block_size = 5;        ///< odd
  int uniqueness_ratio = 10;
  int lr_max_diff_px = 1;  ///< left-right consistency (SGBM disp12MaxDiff; < 0 disables)
  int speckle_window = 100;
  int speckle_range = 2;
  double scale = 1.0;  ///< compute at this fraction of the resolution (disparities rescaled)

  std::string problem() const;
};

/// Dense disparity of the left image, CV_32F in pixels of the full resolution; unknown pixels 0.
/// left, right: CV_8UC1, same size.
cv::Mat computeDisparity(const cv::Mat& left, const cv::Mat& right, const DisparityOptions& options);

}  // namespace planetary_perception::stereo_slam

#include "planetary_perception/stereo_slam/features.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/hal/hal.hpp>
#include <opencv2/imgproc.hpp>

namespace planetary_perception::stereo_slam {

std::string FeatureOptions::problem() const {
  if (type != "akaze" && type != "orb") return "type must be akaze or orb";
  if (!(akaze_threshold > 0)) return "akaze_threshold must be positive";
  if (akaze_octaves < 1 || akaze_octaves > 8) return "akaze_octaves must be in [1, 8]";
  if (orb_features < 10) return "orb_features must be at least 10";
  if (orb_levels < 1 || orb_levels > 12) return "orb_levels must be in [1, 12]";
  if (!(orb_scale_factor > 1.0 && orb_scale_factor <= 2.0)) return "orb_scale_factor must be in (1, 2]";
  if (max_features < 0) return "max_features must be zero or positive";
  if (grid_cells_x < 1 || grid_cells_y < 1) return "grid_cells_x and grid_cells_y must be positive";
  return "";
}

FeatureExtractor::FeatureExtractor(const FeatureOptions& options) : options_(options) {
  if (options.type == "orb") {
    // Over-detect, then spread over the grid: ORB's own retention clusters on the strongest texture.
    const int n =
        options.max_features > 0 ? std::max(options.orb_features, 3 * options.max_features / 2) : options.orb_features;
    detector_ = cv::ORB::create(n, static_cast<float>(options.orb_scale_factor), options.orb_levels, 19, 0, 2,
                                cv::ORB::FAST_SCORE, 31, 20);
  } else {
    detector_ = cv::AKAZE::create(cv::AKAZE::DESCRIPTOR_MLDB, 0, 3, static_cast<float>(options.akaze_threshold),
                                  options.akaze_octaves, 4, cv::KAZE::DIFF_PM_G2);
  }
}

namespace {

// The strongest keypoints, at most max_total, with an equal quota per grid cell first so that
// texture-poor parts of the image (sand) keep some features; the rest by response.
std::vector<cv::KeyPoint> spreadOverGrid(std::vector<cv::KeyPoint> kps, const cv::Size& size, int max_total,
                                         int cells_x, int cells_y) {
  if (max_total <= 0 || static_cast<int>(kps.size()) <= max_total) return kps;
  // Stable order by response, ties by position, so that the selection is deterministic.
  std::sort(kps.begin(), kps.end(), [](const cv::KeyPoint& a, const cv::KeyPoint& b) {
    if (a.response != b.response) return a.response > b.response;
    if (a.pt.y != b.pt.y) return a.pt.y < b.pt.y;
    return a.pt.x < b.pt.x;
  });
  const int cells = cells_x * cells_y;
  const int quota = std::max(1, max_total / cells);
  std::vector<int> used(static_cast<std::size_t>(cells), 0);
  std::vector<bool> taken(kps.size(), false);
  std::vector<cv::KeyPoint> out;
  out.reserve(static_cast<std::size_t>(max_total));
  for (std::size_t i = 0; i < kps.size(); ++i) {
    const int cx = std::clamp(static_cast<int>(kps[i].pt.x * cells_x / size.width), 0, cells_x - 1);
    const int cy = std::clamp(static_cast<int>(kps[i].pt.y * cells_y / size.height), 0, cells_y - 1);
    int& u = used[static_cast<std::size_t>(cy * cells_x + cx)];
    if (u < quota) {
      ++u;
      taken[i] = true;
      out.push_back(kps[i]);
    }
  }
  for (std::size_t i = 0; i < kps.size() && static_cast<int>(out.size()) < max_total; ++i)
    if (!taken[i]) out.push_back(kps[i]);
  return out;
}

}  // namespace

ImageFeatures FeatureExtractor::extract(const cv::Mat& grey) const {
  ImageFeatures f;
  detector_->detect(grey, f.keypoints);
  f.keypoints = spreadOverGrid(std::move(f.keypoints), grey.size(), options_.max_features, options_.grid_cells_x,
                               options_.grid_cells_y);
  detector_->compute(grey, f.keypoints, f.descriptors);
  return f;
}

std::string StereoMatchOptions::problem() const {
  if (!(nndr > 0 && nndr <= 1)) return "nndr must be in (0, 1]";
  if (!(disparity_tolerance_px > 0)) return "disparity_tolerance_px must be positive";
  if (!(row_tolerance_px > 0)) return "row_tolerance_px must be positive";
  if (!(min_disparity_px >= 0 && max_disparity_px > min_disparity_px))
    return "min_disparity_px must be >= 0 and below max_disparity_px";
  if (max_hamming < 1) return "max_hamming must be positive";
  return "";
}

int StereoFeatures::matched() const {
  return static_cast<int>(std::count_if(u_right.begin(), u_right.end(), [](float u) { return u >= 0; }));
}

int StereoFeatures::matchedBy(std::uint8_t rule_mask) const {
  return static_cast<int>(
      std::count_if(rules.begin(), rules.end(), [rule_mask](std::uint8_t r) { return (r & rule_mask) == rule_mask; }));
}

int hamming(const cv::Mat& a, int ia, const cv::Mat& b, int ib) {
  // OpenCV's SIMD kernel without cv::norm's per-call Mat overhead (this runs millions of times).
  return cv::hal::normHamming(a.ptr<uchar>(ia), b.ptr<uchar>(ib), a.cols);
}

StereoFeatures matchStereo(const ImageFeatures& left, const ImageFeatures& right, const StereoMatchOptions& options,
                           const cv::Mat& disparity) {
  StereoFeatures out;
  out.left = left;
  const std::size_t n = left.keypoints.size();
  out.u_right.assign(n, -1.0f);
  out.rules.assign(n, kNone);
  if (n == 0 || right.keypoints.empty()) return out;

  // Right keypoints by integer row, so that a left keypoint looks at a few rows only.
  int rows = 0;
  for (const auto& k : right.keypoints) rows = std::max(rows, static_cast<int>(std::lround(k.pt.y)) + 1);
  for (const auto& k : left.keypoints) rows = std::max(rows, static_cast<int>(std::lround(k.pt.y)) + 1);
  std::vector<std::vector<int>> by_row(static_cast<std::size_t>(rows));
  for (std::size_t j = 0; j < right.keypoints.size(); ++j)
    by_row[static_cast<std::size_t>(std::lround(right.keypoints[j].pt.y))].push_back(static_cast<int>(j));

  const bool with_disparity = options.use_disparity && !disparity.empty() && disparity.type() == CV_32F;
  std::vector<int> best_distance(n, std::numeric_limits<int>::max());
  std::vector<int> right_of(n, -1);
  for (std::size_t i = 0; i < n; ++i) {
    const cv::KeyPoint& kl = left.keypoints[i];
    const double tol = options.row_tolerance_px * (1.0 + 0.5 * std::max(0, kl.octave & 0xff));
    const int r0 = std::max(0, static_cast<int>(std::floor(kl.pt.y - tol)));
    const int r1 = std::min(rows - 1, static_cast<int>(std::ceil(kl.pt.y + tol)));
    int best = std::numeric_limits<int>::max(), second = std::numeric_limits<int>::max(), best_j = -1;
    for (int r = r0; r <= r1; ++r)
      for (int j : by_row[static_cast<std::size_t>(r)]) {
        const cv::KeyPoint& kr = right.keypoints[static_cast<std::size_t>(j)];
        const double d = kl.pt.x - kr.pt.x;
        if (d < options.min_disparity_px || d > options.max_disparity_px) continue;
        if (std::abs(kr.pt.y - kl.pt.y) > tol) continue;
        const int h = hamming(left.descriptors, static_cast<int>(i), right.descriptors, j);
        if (h < best) {
          second = best;
          best = h;
          best_j = j;
        } else if (h < second) {
          second = h;
        }
      }
    if (best_j < 0 || best > options.max_hamming) continue;
    std::uint8_t rule = kNone;
    if (second == std::numeric_limits<int>::max() || best < options.nndr * second) rule |= kNndr;
    if (with_disparity) {
      const int u = static_cast<int>(std::lround(kl.pt.x)), v = static_cast<int>(std::lround(kl.pt.y));
      if (u >= 0 && v >= 0 && u < disparity.cols && v < disparity.rows) {
        const float dense = disparity.at<float>(v, u);
        const double d = kl.pt.x - right.keypoints[static_cast<std::size_t>(best_j)].pt.x;
        if (std::isfinite(dense) && dense > 0 && std::abs(d - dense) <= options.disparity_tolerance_px)
          rule |= kDisparity;
      }
    }
    if (rule == kNone) continue;
    out.rules[i] = rule;
    right_of[i] = best_j;
    best_distance[i] = best;
  }
  // One right keypoint serves one left keypoint: the closest descriptor keeps it.
  std::vector<int> owner(right.keypoints.size(), -1);
  for (std::size_t i = 0; i < n; ++i) {
    const int j = right_of[i];
    if (j < 0) continue;
    int& o = owner[static_cast<std::size_t>(j)];
    if (o < 0 || best_distance[i] < best_distance[static_cast<std::size_t>(o)]) o = static_cast<int>(i);
  }
  for (std::size_t i = 0; i < n; ++i) {
    const int j = right_of[i];
    if (j >= 0 && owner[static_cast<std::size_t>(j)] == static_cast<int>(i))
      out.u_right[i] = right.keypoints[static_cast<std::size_t>(j)].pt.x;
    else
      out.rules[i] = kNone;
  }
  return out;
}

void refineStereoSubpixel(StereoFeatures& features, const cv::Mat& left, const cv::Mat& right, int half_window,
                          int search_px) {
  const int w = half_window;
  for (std::size_t i = 0; i < features.u_right.size(); ++i) {
    if (features.u_right[i] < 0) continue;
    const cv::Point2f pl = features.left.keypoints[i].pt;
    const int ul = static_cast<int>(std::lround(pl.x)), v = static_cast<int>(std::lround(pl.y));
    const int ur0 = static_cast<int>(std::lround(features.u_right[i]));
    if (v - w < 0 || v + w >= left.rows || ul - w < 0 || ul + w >= left.cols || ur0 - w - search_px < 0 ||
        ur0 + w + search_px >= right.cols)
      continue;
    const cv::Mat patch = left(cv::Rect(ul - w, v - w, 2 * w + 1, 2 * w + 1));
    std::vector<double> sad(static_cast<std::size_t>(2 * search_px + 1));
    for (int k = -search_px; k <= search_px; ++k)
      sad[static_cast<std::size_t>(k + search_px)] =
          cv::norm(patch, right(cv::Rect(ur0 + k - w, v - w, 2 * w + 1, 2 * w + 1)), cv::NORM_L1);
    const auto it = std::min_element(sad.begin(), sad.end());
    const int b = static_cast<int>(it - sad.begin());
    if (b == 0 || b == 2 * search_px) continue;  // the minimum must be bracketed
    const double s0 = sad[static_cast<std::size_t>(b - 1)], s1 = sad[static_cast<std::size_t>(b)],
                 s2 = sad[static_cast<std::size_t>(b + 1)];
    const double denom = s0 - 2 * s1 + s2;
    const double delta = denom > 0 ? 0.5 * (s0 - s2) / denom : 0.0;
    // The subpixel keypoint offset of the left feature carries over to the right one.
    const double u = ur0 + (b - search_px) + std::clamp(delta, -0.5, 0.5) + (pl.x - ul);
    if (pl.x - u > 0) features.u_right[i] = static_cast<float>(u);
  }
}

std::string DisparityOptions::problem() const {
  if (method != "sgbm" && method != "bm") return "method must be sgbm or bm";
  if (sgbm_mode != "hh4" && sgbm_mode != "sgbm" && sgbm_mode != "3way" && sgbm_mode != "hh")
    return "sgbm_mode must be hh4, sgbm, 3way or hh";
  if (num_disparities < 16 || num_disparities % 16 != 0) return "num_disparities must be a positive multiple of 16";
  if (block_size < 3 || block_size % 2 == 0 || block_size > 51) return "block_size must be odd, in [3, 51]";
  if (method == "bm" && block_size < 5) return "block_size must be at least 5 for bm";
  if (uniqueness_ratio < 0 || uniqueness_ratio > 100) return "uniqueness_ratio must be in [0, 100]";
  if (speckle_window < 0) return "speckle_window must be zero or positive";
  if (speckle_range < 0) return "speckle_range must be zero or positive";
  if (!(scale > 0 && scale <= 1)) return "scale must be in (0, 1]";
  return "";
}

cv::Mat computeDisparity(const cv::Mat& left, const cv::Mat& right, const DisparityOptions& options) {
  cv::Mat l = left, r = right;
  if (options.scale < 1.0) {
    cv::resize(left, l, cv::Size(), options.scale, options.scale, cv::INTER_AREA);
    cv::resize(right, r, cv::Size(), options.scale, options.scale, cv::INTER_AREA);
  }
  const int nd = std::max(16, (static_cast<int>(options.num_disparities * options.scale) + 15) / 16 * 16);
  cv::Mat raw;
  if (options.method == "bm") {
    auto bm = cv::StereoBM::create(nd, options.block_size);
    bm->setUniquenessRatio(options.uniqueness_ratio);
    bm->setDisp12MaxDiff(options.lr_max_diff_px);
    bm->setSpeckleWindowSize(options.speckle_window);
    bm->setSpeckleRange(options.speckle_range * 16);
    bm->compute(l, r, raw);
  } else {
    const int b = options.block_size;
    const int mode = options.sgbm_mode == "hh4"    ? cv::StereoSGBM::MODE_HH4
                     : options.sgbm_mode == "3way" ? cv::StereoSGBM::MODE_SGBM_3WAY
                     : options.sgbm_mode == "hh"   ? cv::StereoSGBM::MODE_HH
                                                   : cv::StereoSGBM::MODE_SGBM;
    auto sgbm = cv::StereoSGBM::create(0, nd, b, 8 * b * b, 32 * b * b, options.lr_max_diff_px, 0,
                                       options.uniqueness_ratio, options.speckle_window, options.speckle_range, mode);
    sgbm->compute(l, r, raw);
  }
  cv::Mat disparity;
  raw.convertTo(disparity, CV_32F, 1.0 / 16.0);
  cv::threshold(disparity, disparity, 0.0, 0.0, cv::THRESH_TOZERO);  // invalid (negative) -> 0
  if (options.scale < 1.0) {
    cv::resize(disparity, disparity, left.size(), 0, 0, cv::INTER_NEAREST);
    disparity *= 1.0 / options.scale;
  }
  return disparity;
}

}  // namespace planetary_perception::stereo_slam

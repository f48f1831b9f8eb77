#include "planetary_perception/tube_localization/stereo_matching.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <optional>

#include <opencv2/core/hal/hal.hpp>
#include <opencv2/imgproc.hpp>

namespace planetary_perception::tube_localization {

namespace {

ImageFeatures detect(const cv::Mat& image, const cv::Mat& mask, const FeatureOptions& o) {
  cv::Mat grey;
  if (image.channels() == 3)
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  else
    grey = o.preprocess == "none" ? image : image.clone();  // never modify the caller's image
  if (o.preprocess == "clahe") {
    cv::createCLAHE(2.0, {8, 8})->apply(grey, grey);
  } else if (o.preprocess == "local_contrast") {
    cv::Mat f, mean, sq, var;
    grey.convertTo(f, CV_32F);
    cv::GaussianBlur(f, mean, {0, 0}, o.local_sigma_px);
    cv::GaussianBlur(f.mul(f), sq, {0, 0}, o.local_sigma_px);
    cv::sqrt(cv::max(sq - mean.mul(mean), 1.0f), var);
    cv::Mat n = (f - mean) / var;
    n.convertTo(grey, CV_8U, 40.0, 128.0);  // about +-3 sigma over the 8-bit range
  } else if (o.preprocess == "log_highpass") {
    // Image = albedo x shading: in the log the shading is an added, smooth term, which the
    // high-pass removes, and a rock's speckles keep their contrast in its shadow.
    cv::Mat f, smooth;
    grey.convertTo(f, CV_32F);
    cv::log(f + 2.0f, f);  // +2: no log of 0
    cv::GaussianBlur(f, smooth, {0, 0}, o.local_sigma_px);
    cv::Mat(f - smooth).convertTo(grey, CV_8U, 120.0, 128.0);  // +-1 over the 8-bit range
  }
  cv::Mat m;
  if (!mask.empty() && o.mask_erode_px > 0)
    cv::erode(mask, m,
              cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * o.mask_erode_px + 1, 2 * o.mask_erode_px + 1}));
  else
    m = mask;
  ImageFeatures f;
  auto sift = cv::SIFT::create(o.max_features, 3, o.contrast_threshold);
  sift->detectAndCompute(grey, m, f.keypoints, f.descriptors);
  return f;
}

/// The two nearest candidates of one descriptor, by L2 distance.
struct NearestTwo {
  int first = -1;
  float d1 = INFINITY, d2 = INFINITY;
  void offer(int index, float d) {
    if (d < d1)
      d2 = d1, d1 = d, first = index;
    else if (d < d2)
      d2 = d;
  }
  /// The nearest when it passes Lowe's ratio test (a lone candidate passes), else -1.
  int passing(double ratio) const { return first >= 0 && (d2 == INFINITY || d1 < ratio * d2) ? first : -1; }
};

/// The L2 distance BFMatcher computes, bit for bit.
float distance(const cv::Mat& a, int ia, const cv::Mat& b, int ib) {
  return std::sqrt(cv::hal::normL2Sqr_(a.ptr<float>(ia), b.ptr<float>(ib), a.cols));
}

/// Mutual nearest neighbours a -> b passing the ratio test both ways, -1 where none.
std::vector<int> mutual(const std::vector<NearestTwo>& ab, const std::vector<NearestTwo>& ba, double ratio) {
  std::vector<int> out(ab.size(), -1);
  for (std::size_t ia = 0; ia < ab.size(); ++ia)
    if (const int ib = ab[ia].passing(ratio); ib >= 0 && ba[ib].passing(ratio) == static_cast<int>(ia)) out[ia] = ib;
  return out;
}

/// For each row of d (approximate squared distances), its three smallest columns offered to
/// near[row] with their exact distances: the ranking needs only to hold the true two nearest
/// among the three, which float rounding of |a|^2 + |b|^2 - 2ab (about 1e-6 of a distance) keeps.
void offerNearest(const cv::Mat& d, const cv::Mat& a, const cv::Mat& b, std::vector<NearestTwo>& near) {
  near.assign(d.rows, {});
  for (int r = 0; r < d.rows; ++r) {
    const float* row = d.ptr<float>(r);
    int best[3] = {-1, -1, -1};
    float value[3] = {INFINITY, INFINITY, INFINITY};
    for (int c = 0; c < d.cols; ++c) {
      if (!(row[c] < value[2])) continue;
      int k = 2;
      for (; k > 0 && row[c] < value[k - 1]; --k) value[k] = value[k - 1], best[k] = best[k - 1];
      value[k] = row[c], best[k] = c;
    }
    for (const int c : best)
      if (c >= 0) near[r].offer(c, distance(a, r, b, c));
  }
}

/// Brute-force mutual matching a -> b, as BFMatcher's knnMatch both ways would give (but for
/// ties within float rounding), from one matrix product instead of two distance passes: several
/// times faster on SIFT's 128 floats.
std::vector<int> mutualMatches(const ImageFeatures& a, const ImageFeatures& b, double ratio) {
  if (a.keypoints.empty() || b.keypoints.empty()) return std::vector<int>(a.keypoints.size(), -1);
  cv::Mat norm_a, norm_b, d;
  cv::reduce(a.descriptors.mul(a.descriptors), norm_a, 1, cv::REDUCE_SUM);
  cv::reduce(b.descriptors.mul(b.descriptors), norm_b, 1, cv::REDUCE_SUM);
  cv::gemm(a.descriptors, b.descriptors, -2.0, cv::noArray(), 0.0, d, cv::GEMM_2_T);
  d += cv::repeat(norm_a, 1, d.cols);
  d += cv::repeat(norm_b.t(), d.rows, 1);
  std::vector<NearestTwo> ab, ba;
  offerNearest(d, a.descriptors, b.descriptors, ab);
  offerNearest(d.t(), b.descriptors, a.descriptors, ba);
  return mutual(ab, ba, ratio);
}

}  // namespace

StereoFeatures detectStereoFeatures(const cv::Mat& left, const cv::Mat& right, const cv::Mat& mask_left,
                                    const cv::Mat& mask_right, const FeatureOptions& options) {
  return {detect(left, mask_left, options), detect(right, mask_right, options)};
}

// The right features sorted by row, so that each left feature meets only those of its own rows.
std::vector<int> stereoMatches(const StereoFeatures& s, const MatchOptions& o) {
  const auto& left = s.left.keypoints;
  const auto& right = s.right.keypoints;
  std::vector<int> by_row(right.size());
  std::iota(by_row.begin(), by_row.end(), 0);
  std::stable_sort(by_row.begin(), by_row.end(), [&](int p, int q) { return right[p].pt.y < right[q].pt.y; });
  std::vector<NearestTwo> lr(left.size()), rl(right.size());
  for (int il = 0; il < static_cast<int>(left.size()); ++il) {
    const cv::Point2f& l = left[il].pt;
    // One pixel of slack beyond the band; the exact test below decides.
    auto it = std::lower_bound(by_row.begin(), by_row.end(), l.y - o.max_row_diff_px - 1,
                               [&](int ir, double y) { return right[ir].pt.y < y; });
    for (; it != by_row.end() && right[*it].pt.y <= l.y + o.max_row_diff_px + 1; ++it) {
      const cv::Point2f& r = right[*it].pt;
      if (!(std::abs(l.y - r.y) <= o.max_row_diff_px && l.x - r.x >= o.min_disparity_px)) continue;
      const float d = distance(s.left.descriptors, il, s.right.descriptors, *it);
      lr[il].offer(*it, d);
      rl[*it].offer(il, d);
    }
  }
  return mutual(lr, rl, o.ratio);
}

std::vector<CircularMatch> circularMatches(const StereoFeatures& i, const StereoFeatures& j, const MatchOptions& o) {
  return circularMatches(i, stereoMatches(i, o), j, stereoMatches(j, o), o);
}

std::vector<CircularMatch> circularMatches(const StereoFeatures& i, const std::vector<int>& lr_i,
                                           const StereoFeatures& j, const std::vector<int>& lr_j,
                                           const MatchOptions& o) {
  const std::vector<int> ll = mutualMatches(i.left, j.left, o.ratio);
  const std::vector<int> rr = mutualMatches(i.right, j.right, o.ratio);
  std::vector<int> rl_j(j.right.keypoints.size(), -1);  // right_j -> left_j
  for (int k = 0; k < static_cast<int>(lr_j.size()); ++k)
    if (lr_j[k] >= 0) rl_j[lr_j[k]] = k;
  std::vector<CircularMatch> out;
  for (int a = 0; a < static_cast<int>(lr_i.size()); ++a) {
    // Li -> Ri -> Rj -> Lj -> Li.
    const int b = lr_i[a];
    if (b < 0 || rr[b] < 0) continue;
    const int c = rr[b];
    const int d = rl_j[c];
    if (d < 0 || ll[a] != d) continue;
    out.push_back({a, b, d, c});
  }
  return out;
}

std::vector<CircularMatch> guidedMatches(const StereoFeatures& i, const StereoCamera& ci, const StereoFeatures& j,
                                         const StereoCamera& cj, const Pose& T_i_j, double radius_px,
                                         const MatchOptions& o) {
  return guidedMatches(i, stereoMatches(i, o), ci, j, stereoMatches(j, o), cj, T_i_j, radius_px, o);
}

std::vector<CircularMatch> guidedMatches(const StereoFeatures& i, const std::vector<int>& lr_i, const StereoCamera& ci,
                                         const StereoFeatures& j, const std::vector<int>& lr_j, const StereoCamera& cj,
                                         const Pose& T_i_j, double radius_px, const MatchOptions& o) {
  // Pair j's left-right matches bucketed by their left pixel, cells of the radius.
  const double cell = std::max(radius_px, 1.0);
  std::map<std::pair<int, int>, std::vector<int>> buckets;
  for (int d = 0; d < static_cast<int>(lr_j.size()); ++d)
    if (lr_j[d] >= 0) {
      const cv::Point2f& p = j.left.keypoints[d].pt;
      buckets[{static_cast<int>(std::floor(p.x / cell)), static_cast<int>(std::floor(p.y / cell))}].push_back(d);
    }
  const Pose T_j_i = T_i_j.inverse();
  struct Candidate {
    int left_i, right_i;
    float distance;
  };
  std::vector<std::optional<Candidate>> best_for_j(lr_j.size());  // one match of i per match of j
  for (int a = 0; a < static_cast<int>(lr_i.size()); ++a) {
    const int b = lr_i[a];
    if (b < 0) continue;
    const cv::Point2f& l = i.left.keypoints[a].pt;
    const auto X = ci.triangulate({l.x, l.y}, l.x - i.right.keypoints[b].pt.x);
    if (!X) continue;
    const auto q = cj.project(T_j_i * *X);
    if (!q) continue;
    NearestTwo near;
    const int cx = static_cast<int>(std::floor(q->left.x() / cell)),
              cy = static_cast<int>(std::floor(q->left.y() / cell));
    for (int y = cy - 1; y <= cy + 1; ++y)
      for (int x = cx - 1; x <= cx + 1; ++x) {
        const auto it = buckets.find({x, y});
        if (it == buckets.end()) continue;
        for (const int d : it->second) {
          const cv::Point2f& lj = j.left.keypoints[d].pt;
          const cv::Point2f& rj = j.right.keypoints[lr_j[d]].pt;
          if (std::hypot(lj.x - q->left.x(), lj.y - q->left.y()) > radius_px ||
              std::hypot(rj.x - q->u_right, rj.y - q->left.y()) > radius_px)
            continue;
          near.offer(d, distance(i.left.descriptors, a, j.left.descriptors, d) +
                            distance(i.right.descriptors, b, j.right.descriptors, lr_j[d]));
        }
      }
    const int d = near.passing(o.ratio);
    if (d >= 0 && (!best_for_j[d] || near.d1 < best_for_j[d]->distance)) best_for_j[d] = Candidate{a, b, near.d1};
  }
  std::vector<CircularMatch> out;
  for (int d = 0; d < static_cast<int>(best_for_j.size()); ++d)
    if (best_for_j[d]) out.push_back({best_for_j[d]->left_i, best_for_j[d]->right_i, d, lr_j[d]});
  std::sort(out.begin(), out.end(), [](const CircularMatch& p, const CircularMatch& q) { return p.left_i < q.left_i; });
  return out;
}

}  // namespace planetary_perception::tube_localization

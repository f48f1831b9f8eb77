#include "planetary_perception/tube_localization/stereo_matching.h"

#include <algorithm>
#include <cmath>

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

/// For each feature of a, the nearest of b (or -1) passing the ratio test; mask (rows a, columns
/// b, CV_8U, empty: all) limits the candidates.
std::vector<int> bestMatches(const ImageFeatures& a, const ImageFeatures& b, double ratio, const cv::Mat& mask) {
  std::vector<int> best(a.keypoints.size(), -1);
  if (a.keypoints.empty() || b.keypoints.empty()) return best;
  std::vector<std::vector<cv::DMatch>> knn;
  cv::BFMatcher(cv::NORM_L2).knnMatch(a.descriptors, b.descriptors, knn, 2, mask);
  for (const auto& m : knn)
    if (!m.empty() && (m.size() < 2 || m[0].distance < ratio * m[1].distance)) best[m[0].queryIdx] = m[0].trainIdx;
  return best;
}

/// Mutual best matches a -> b, -1 where none.
std::vector<int> mutualMatches(const ImageFeatures& a, const ImageFeatures& b, double ratio,
                               const cv::Mat& mask = cv::Mat()) {
  const std::vector<int> ab = bestMatches(a, b, ratio, mask);
  const std::vector<int> ba = bestMatches(b, a, ratio, mask.empty() ? mask : cv::Mat(mask.t()));
  std::vector<int> out(a.keypoints.size(), -1);
  for (int ia = 0; ia < static_cast<int>(ab.size()); ++ia)
    if (ab[ia] >= 0 && ba[ab[ia]] == ia) out[ia] = ab[ia];
  return out;
}

std::vector<int> stereoMatches(const StereoFeatures& s, const MatchOptions& o) {
  cv::Mat epipolar =
      cv::Mat::zeros(static_cast<int>(s.left.keypoints.size()), static_cast<int>(s.right.keypoints.size()), CV_8U);
  for (int il = 0; il < epipolar.rows; ++il)
    for (int ir = 0; ir < epipolar.cols; ++ir) {
      const cv::Point2f& l = s.left.keypoints[il].pt;
      const cv::Point2f& r = s.right.keypoints[ir].pt;
      epipolar.at<std::uint8_t>(il, ir) = std::abs(l.y - r.y) <= o.max_row_diff_px && l.x - r.x >= o.min_disparity_px;
    }
  return mutualMatches(s.left, s.right, o.ratio, epipolar);
}

}  // namespace

StereoFeatures detectStereoFeatures(const cv::Mat& left, const cv::Mat& right, const cv::Mat& mask_left,
                                    const cv::Mat& mask_right, const FeatureOptions& options) {
  return {detect(left, mask_left, options), detect(right, mask_right, options)};
}

std::vector<CircularMatch> circularMatches(const StereoFeatures& i, const StereoFeatures& j, const MatchOptions& o) {
  const std::vector<int> lr_i = stereoMatches(i, o);
  const std::vector<int> lr_j = stereoMatches(j, o);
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

}  // namespace planetary_perception::tube_localization

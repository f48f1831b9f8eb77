#include "planetary_perception/stereo_slam/disparity.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <utility>
#include <vector>

#include <opencv2/imgproc.hpp>

namespace planetary_perception::stereo_slam {

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

bool known(float d) { return std::isfinite(d) && d > 0.0f; }

// Weighted (Gaussian, zero outside the image) sum of each pixel's window.
cv::Mat windowSum(const cv::Mat& src, const cv::Mat& kernel) {
  cv::Mat out;
  cv::sepFilter2D(src, out, CV_32F, kernel, kernel, cv::Point(-1, -1), 0.0, cv::BORDER_CONSTANT);
  return out;
}

bool littleEndianHost() {
  const std::uint32_t one = 1;
  std::uint8_t first = 0;
  std::memcpy(&first, &one, 1);
  return first == 1;
}

}  // namespace

cv::Mat warpRightToLeft(const cv::Mat& right, const cv::Mat& disparity) {
  CV_Assert(right.channels() == 1 && disparity.type() == CV_32FC1 && right.size() == disparity.size());
  cv::Mat r;
  right.convertTo(r, CV_32F);
  cv::Mat out(r.size(), CV_32FC1, cv::Scalar(kNaN));
  const int w = r.cols;
  for (int v = 0; v < r.rows; ++v) {
    const float* d = disparity.ptr<float>(v);
    const float* src = r.ptr<float>(v);
    float* dst = out.ptr<float>(v);
    for (int u = 0; u < w; ++u) {
      if (!known(d[u])) continue;
      const double x = u - static_cast<double>(d[u]);
      if (x < 0.0 || x > w - 1) continue;
      // Rectified: the sample lies on the same row, so bilinear is linear along it.
      const int x0 = std::min(static_cast<int>(std::floor(x)), std::max(0, w - 2));
      const double t = x - x0;
      dst[u] = static_cast<float>(x0 + 1 < w ? (1.0 - t) * src[x0] + t * src[x0 + 1] : src[x0]);
    }
  }
  return out;
}

cv::Mat ssimMap(const cv::Mat& a, const cv::Mat& b, int window) {
  CV_Assert(a.channels() == 1 && b.channels() == 1 && a.size() == b.size() && window >= 1 && window % 2 == 1);
  cv::Mat fa, fb;
  a.convertTo(fa, CV_32F);
  b.convertTo(fb, CV_32F);
  // Pixels where both are finite take part; the others get weight 0 (and value 0, not NaN).
  cv::Mat valid(fa.size(), CV_32FC1);
  for (int v = 0; v < fa.rows; ++v) {
    float* pa = fa.ptr<float>(v);
    float* pb = fb.ptr<float>(v);
    float* m = valid.ptr<float>(v);
    for (int u = 0; u < fa.cols; ++u) {
      const bool ok = std::isfinite(pa[u]) && std::isfinite(pb[u]);
      m[u] = ok ? 1.0f : 0.0f;
      if (!ok) pa[u] = pb[u] = 0.0f;
    }
  }
  const cv::Mat kernel = cv::getGaussianKernel(window, 1.5 * window / 11.0, CV_32F);
  const cv::Mat weight = windowSum(valid, kernel);
  const cv::Mat sa = windowSum(fa, kernel), sb = windowSum(fb, kernel);
  const cv::Mat saa = windowSum(fa.mul(fa), kernel), sbb = windowSum(fb.mul(fb), kernel);
  const cv::Mat sab = windowSum(fa.mul(fb), kernel);

  const double c1 = std::pow(0.01 * 255.0, 2), c2 = std::pow(0.03 * 255.0, 2);
  cv::Mat out(fa.size(), CV_32FC1, cv::Scalar(kNaN));
  for (int v = 0; v < fa.rows; ++v) {
    for (int u = 0; u < fa.cols; ++u) {
      const double w = weight.at<float>(v, u);
      if (w < 1e-6) continue;
      const double ma = sa.at<float>(v, u) / w, mb = sb.at<float>(v, u) / w;
      const double vaa = std::max(0.0, saa.at<float>(v, u) / w - ma * ma);
      const double vbb = std::max(0.0, sbb.at<float>(v, u) / w - mb * mb);
      const double vab = sab.at<float>(v, u) / w - ma * mb;
      out.at<float>(v, u) =
          static_cast<float>((2 * ma * mb + c1) * (2 * vab + c2) / ((ma * ma + mb * mb + c1) * (vaa + vbb + c2)));
    }
  }
  return out;
}

std::string ConfidenceOptions::problem() const {
  if (!(min_ssim >= -1.0 && min_ssim <= 1.0)) return "min_ssim must be in [-1, 1] (-1: no photometric check)";
  if (window < 3 || window % 2 == 0 || window > 51) return "window must be odd, in [3, 51]";
  if (!(lr_max_diff_px >= 0)) return "lr_max_diff_px must be zero or positive";
  return "";
}

cv::Mat computeFullWidthDisparity(const cv::Mat& left, const cv::Mat& right, const DisparityOptions& matcher) {
  CV_Assert(left.type() == CV_8UC1 && right.type() == CV_8UC1 && left.size() == right.size());
  const int pad = matcher.num_disparities;
  cv::Mat pl, pr;
  cv::copyMakeBorder(left, pl, 0, 0, pad, 0, cv::BORDER_REPLICATE);
  cv::copyMakeBorder(right, pr, 0, 0, pad, 0, cv::BORDER_REPLICATE);
  return computeDisparity(pl, pr, matcher)(cv::Rect(pad, 0, left.cols, left.rows)).clone();
}

cv::Mat filterDisparity(const cv::Mat& left, const cv::Mat& right, const cv::Mat& disparity,
                        const ConfidenceOptions& options, const DisparityOptions& matcher) {
  CV_Assert(left.type() == CV_8UC1 && right.type() == CV_8UC1 && disparity.type() == CV_32FC1);
  CV_Assert(left.size() == right.size() && left.size() == disparity.size());
  cv::Mat out = disparity.clone();
  if (options.min_ssim > -1.0) {
    const cv::Mat ssim = ssimMap(left, warpRightToLeft(right, disparity), options.window);
    for (int v = 0; v < out.rows; ++v) {
      float* d = out.ptr<float>(v);
      const float* s = ssim.ptr<float>(v);
      for (int u = 0; u < out.cols; ++u)
        if (known(d[u]) && !(s[u] >= options.min_ssim)) d[u] = 0.0f;  // NaN SSIM fails too
    }
  }
  if (options.left_right_check) {
    // The right view's disparity: the same matcher with the images mirrored, so that the right
    // image plays the left one and disparities stay positive; mirrored back.
    cv::Mat fl, fr, flipped, disparity_right;
    cv::flip(left, fl, 1);
    cv::flip(right, fr, 1);
    flipped = options.lr_full_width ? computeFullWidthDisparity(fr, fl, matcher) : computeDisparity(fr, fl, matcher);
    cv::flip(flipped, disparity_right, 1);
    for (int v = 0; v < out.rows; ++v) {
      float* d = out.ptr<float>(v);
      const float* dr = disparity_right.ptr<float>(v);
      for (int u = 0; u < out.cols; ++u) {
        if (!known(d[u])) continue;
        const long ur = std::lround(u - static_cast<double>(d[u]));
        if (ur < 0 || ur >= out.cols || !known(dr[ur]) || std::abs(d[u] - dr[ur]) > options.lr_max_diff_px) d[u] = 0.0f;
      }
    }
  }
  return out;
}

cv::Mat computeConfidentDisparity(const cv::Mat& left, const cv::Mat& right, const DisparityOptions& matcher,
                                  const ConfidenceOptions& confidence) {
  return filterDisparity(left, right, computeDisparity(left, right, matcher), confidence, matcher);
}

std::string HoleFillOptions::problem() const {
  if (max_gap_px < 1) return "max_gap_px must be at least 1";
  if (median_window > 1 && (median_window % 2 == 0 || median_window > 31))
    return "median_window must be odd and at most 31 (<= 1: no median)";
  return "";
}

cv::Mat fillDisparityHoles(const cv::Mat& disparity, const HoleFillOptions& options) {
  CV_Assert(disparity.type() == CV_32FC1);
  cv::Mat out = disparity.clone();
  cv::Mat filled(out.size(), CV_8UC1, cv::Scalar(0));
  for (int v = 0; v < out.rows; ++v) {
    float* d = out.ptr<float>(v);
    std::uint8_t* f = filled.ptr<std::uint8_t>(v);
    for (int u = 0; u < out.cols; ++u)
      if (!known(d[u])) d[u] = 0.0f;  // one encoding of unknown (NaN, negatives -> 0)
    int u = 0;
    while (u < out.cols) {
      if (known(d[u])) {
        ++u;
        continue;
      }
      const int begin = u;
      while (u < out.cols && !known(d[u])) ++u;
      // [begin, u) is unknown; a run touching a border has one side only: no background to trust.
      if (begin == 0 || u == out.cols || u - begin > options.max_gap_px) continue;
      const float background = std::min(d[begin - 1], d[u]);
      for (int k = begin; k < u; ++k) {
        d[k] = background;
        f[k] = 1;
      }
    }
  }
  const int r = options.median_window / 2;
  if (r < 1) return out;
  // The scanline fill leaves horizontal streaks; a median across rows (of the filled map, so that
  // neighbouring fills vote too) removes them without touching the measured pixels.
  const cv::Mat source = out.clone();
  std::vector<float> values;
  for (int v = 0; v < out.rows; ++v) {
    for (int u = 0; u < out.cols; ++u) {
      if (!filled.at<std::uint8_t>(v, u)) continue;
      values.clear();
      for (int y = std::max(0, v - r); y <= std::min(out.rows - 1, v + r); ++y)
        for (int x = std::max(0, u - r); x <= std::min(out.cols - 1, u + r); ++x)
          if (const float s = source.at<float>(y, x); known(s)) values.push_back(s);
      auto mid = values.begin() + static_cast<long>(values.size() / 2);
      std::nth_element(values.begin(), mid, values.end());
      out.at<float>(v, u) = *mid;  // values holds the pixel itself, so it is never empty
    }
  }
  return out;
}

DisparityScores scoreDisparity(const cv::Mat& estimate, const cv::Mat& truth, const cv::Mat& mask) {
  CV_Assert(estimate.type() == CV_32FC1 && truth.type() == CV_32FC1 && estimate.size() == truth.size());
  CV_Assert(mask.empty() || (mask.type() == CV_8UC1 && mask.size() == truth.size()));
  long evaluated = 0, n_known = 0, bad1_known = 0, bad2_known = 0;
  double error_sum = 0;
  for (int v = 0; v < truth.rows; ++v) {
    const float* e = estimate.ptr<float>(v);
    const float* t = truth.ptr<float>(v);
    const std::uint8_t* m = mask.empty() ? nullptr : mask.ptr<std::uint8_t>(v);
    for (int u = 0; u < truth.cols; ++u) {
      if (!std::isfinite(t[u]) || (m && m[u] == 0)) continue;
      ++evaluated;
      if (!known(e[u])) continue;
      ++n_known;
      const double error = std::abs(static_cast<double>(e[u]) - t[u]);
      error_sum += error;
      bad1_known += error > 1.0;
      bad2_known += error > 2.0;
    }
  }
  DisparityScores s;
  s.evaluated = static_cast<int>(evaluated);
  if (evaluated == 0) return s;
  const long unknown = evaluated - n_known;
  s.bad1 = static_cast<double>(bad1_known + unknown) / evaluated;
  s.bad2 = static_cast<double>(bad2_known + unknown) / evaluated;
  s.density = static_cast<double>(n_known) / evaluated;
  if (n_known > 0) {
    s.epe = error_sum / n_known;
    s.bad1_known = static_cast<double>(bad1_known) / n_known;
    s.bad2_known = static_cast<double>(bad2_known) / n_known;
  }
  return s;
}

Result<cv::Mat> readPfm(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Result<cv::Mat>::failure("cannot open " + path);
  std::string magic;
  int width = 0, height = 0;
  double scale = 0;
  in >> magic >> width >> height >> scale;
  if (!in) return Result<cv::Mat>::failure(path + ": not a PFM file (bad header)");
  if (magic == "PF") return Result<cv::Mat>::failure(path + ": colour PFM (PF); only greyscale (Pf) is supported");
  if (magic != "Pf") return Result<cv::Mat>::failure(path + ": not a PFM file (magic '" + magic + "')");
  if (width <= 0 || height <= 0 || width > 100000 || height > 100000 || scale == 0 || !std::isfinite(scale))
    return Result<cv::Mat>::failure(path + ": bad PFM size or scale");
  in.get();  // the single whitespace character that ends the header
  cv::Mat image(height, width, CV_32FC1);
  for (int row = height - 1; row >= 0; --row) {  // stored bottom to top
    in.read(reinterpret_cast<char*>(image.ptr<float>(row)), static_cast<std::streamsize>(width) * 4);
    if (!in) return Result<cv::Mat>::failure(path + ": truncated PFM data");
  }
  if ((scale < 0) != littleEndianHost()) {
    for (int v = 0; v < height; ++v) {
      auto* bytes = image.ptr<std::uint8_t>(v);
      for (int u = 0; u < width; ++u) {
        std::swap(bytes[4 * u], bytes[4 * u + 3]);
        std::swap(bytes[4 * u + 1], bytes[4 * u + 2]);
      }
    }
  }
  return Result<cv::Mat>::success(image);
}

}  // namespace planetary_perception::stereo_slam

// Normalised cross-correlation of two images over a mask, for the world tests.
#pragma once

#include <opencv2/core.hpp>

namespace planetary_perception::world::test {

inline double ncc(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask) {
  cv::Scalar ma, sa, mb, sb;
  cv::meanStdDev(a, ma, sa, mask);
  cv::meanStdDev(b, mb, sb, mask);
  cv::Mat fa, fb;
  a.convertTo(fa, CV_64F);
  b.convertTo(fb, CV_64F);
  cv::Mat prod = (fa - ma[0]).mul(fb - mb[0]);
  return cv::mean(prod, mask)[0] / (sa[0] * sb[0]);
}

}  // namespace planetary_perception::world::test

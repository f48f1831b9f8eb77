// Test images for the registration tests.
#pragma once

#include <cstdint>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace planetary_perception::toolpoint::test {

// A textured image: smoothed noise at two scales, so that every patch is distinctive.
inline cv::Mat texture(int w, int h, int seed) {
  cv::Mat a(h, w, CV_32F), b(h, w, CV_32F);
  cv::theRNG().state = static_cast<std::uint64_t>(seed);
  cv::randu(a, 0, 1);
  cv::randu(b, 0, 1);
  cv::GaussianBlur(a, a, cv::Size(0, 0), 2.0);
  cv::GaussianBlur(b, b, cv::Size(0, 0), 8.0);
  cv::Mat out;
  cv::normalize(a + 2 * b, out, 0, 255, cv::NORM_MINMAX);
  out.convertTo(out, CV_8U);
  return out;
}

}  // namespace planetary_perception::toolpoint::test

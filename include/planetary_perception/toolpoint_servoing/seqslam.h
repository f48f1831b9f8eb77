// Intra-image SeqSLAM correspondences (the toolpoint-registration paper's Algorithm 1, after
// Milford et al. 2014): patch-normalised images; q patches of s x s pixels evenly spaced along a
// diagonal trajectory of extent z in the query are compared with the whole reference; the q
// difference maps, aligned along the trajectory, are summed, and the minimum is the match of the
// trajectory's first point.
//
// The fast path computes exactly the sum of squared differences by FFT correlation: the q patches
// of a trajectory form one composite template G, and
//   sum_k SSD(T_k, I at x + o_k) = sum_k |T_k|^2 + sum_k box_s(I^2)(x + o_k) - 2 (I * G)(x),
// so each trajectory costs one correlation of the reference with G, and two trajectories share
// one complex FFT pair (the template's real and imaginary parts). The paper's sum of absolute
// differences is kept as a direct, slow path for comparison.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "planetary_perception/toolpoint_servoing/registration.h"

namespace planetary_perception::toolpoint {

/// (I - mean) / max(std, min_std) over size x size patches; I CV_32F in [0, 1]. Pixels where
/// `valid` (CV_8U, optional) is zero become 0.
cv::Mat patchNormalise(const cv::Mat& image, int size, double min_std, const cv::Mat& valid = cv::Mat());

/// MIND (Heinrich et al., Medical Image Analysis 2012) of a CV_32F image: per pixel and for each of
/// the 8 neighbours at one pixel, exp(-D / V), D the Gaussian-weighted (sigma 1 px) squared
/// difference between the image and its shift to that neighbour, V the mean of the 8 D; each pixel's
/// channels scaled to a maximum of 1. CV_32FC(8). It describes structure, not brightness, so that a
/// visible and a thermal image of one scene agree (SRIF: 54 and 71 % of 41 px patches matched
/// within 3 px, against 10 and 8 % for intensity).
cv::Mat mindDescriptor(const cv::Mat& image);

/// One correspondence per trajectory of the query whose patches all lie in query_valid (CV_8U,
/// optional) and outside the border; in the pixels of the (already pre-processed) images, CV_32F
/// or CV_32FC(n) (the squared or absolute differences summed over the channels).
/// `predicted` (optional) maps query pixels to where the prior expects them in the reference, for
/// options.search_radius_px > 0.
std::vector<Correspondence> seqslamCorrespondences(const cv::Mat& query_normalised, const cv::Mat& reference_normalised,
                                                   const SeqSlamOptions& options,
                                                   const cv::Mat& query_valid = cv::Mat(),
                                                   const Similarity* predicted = nullptr);

}  // namespace planetary_perception::toolpoint

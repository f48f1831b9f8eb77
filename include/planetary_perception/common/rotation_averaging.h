// Rotation averaging after Markley, Cheng, Crassidis and Oshman, "Averaging quaternions",
// JGCD 30(4), 2007: the average of unit quaternions q_i with weights w_i is the eigenvector of the
// largest eigenvalue of M = sum_i w_i q_i q_i^T (4x4). It is blind to the sign of each q_i
// (q and -q are one rotation), which arithmetic averaging of quaternions is not.
// The tube-localization paper averages its motion-capture tube orientations this way.
#pragma once

#include <vector>

#include <Eigen/Geometry>

#include "planetary_perception/common/result.h"
#include "planetary_perception/common/se3.h"

namespace planetary_perception {

/// Weighted average rotation; weights empty means all 1. Fails on no input, a weight that is
/// negative or not finite, a mismatched number of weights, or a non-finite quaternion.
/// The result has w >= 0.
Result<Eigen::Quaterniond> averageQuaternions(const std::vector<Eigen::Quaterniond>& q,
                                              const std::vector<double>& weights = {});

/// Average pose: arithmetic mean of translations, Markley mean of rotations (the paper's Sec. 4).
Result<Pose> averagePoses(const std::vector<Pose>& poses);

}  // namespace planetary_perception

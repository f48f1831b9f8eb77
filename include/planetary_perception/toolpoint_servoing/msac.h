// MSAC (Torr and Zisserman 2000) for a 2-D similarity: minimal samples of two correspondences,
// each model scored by the truncated squared error sum_i min(e_i^2, T^2), the best refined by
// least squares on its inliers. Deterministic given the seed.
#pragma once

#include <vector>

#include "planetary_perception/common/result.h"
#include "planetary_perception/toolpoint_servoing/registration.h"

namespace planetary_perception::toolpoint {

struct MsacResult {
  Similarity model;          ///< query -> reference
  std::vector<int> inliers;  ///< indices into the correspondences
};

/// Fails when there are fewer than two correspondences or no model has two inliers.
Result<MsacResult> estimateSimilarityMsac(const std::vector<Correspondence>& correspondences,
                                          const MsacOptions& options);

/// Least-squares similarity (closed form, complex-number form of Umeyama's) of the given pairs.
Similarity fitSimilarity(const std::vector<Correspondence>& correspondences, const std::vector<int>& indices);

}  // namespace planetary_perception::toolpoint

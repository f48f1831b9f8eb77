// Pose-graph optimisation with Ceres over keyframe poses (the loop-closing step): odometry edges
// between consecutive / covisible keyframes and loop edges from geometric verification. After it,
// correctMap() moves every map point rigidly with its reference keyframe.
#pragma once

#include <map>
#include <vector>

#include "planetary_perception/common/result.h"
#include "planetary_perception/common/se3.h"
#include "planetary_perception/stereo_slam/map.h"

namespace planetary_perception::stereo_slam {

struct PoseGraphEdge {
  int from, to;                                 ///< keyframe ids
  Pose T_from_to;                               ///< measured pose of `to` in `from`'s frame
  Matrix6d information = Matrix6d::Identity();  ///< of (rotation vector, translation) of the residual
};

struct PoseGraphOptions {
  int max_iterations = 50;
  double huber = 0;  ///< robust loss on edge residuals (0: none)
};

struct PoseGraphStats {
  int poses = 0, edges = 0, iterations = 0;
  double initial_cost = 0, final_cost = 0;
};

/// Optimises poses (keyframe id -> T_map_cam) in place; the pose `fixed` is held constant.
Result<PoseGraphStats> optimizePoseGraph(std::map<int, Pose>& poses, const std::vector<PoseGraphEdge>& edges, int fixed,
                                         const PoseGraphOptions& options = {});

/// The edges of a map's graph: consecutive keyframes and covisible pairs (min_shared points), each
/// measured from the current poses (so that they hold the map's local shape), with information
/// identity * shared points. The caller appends its loop edges.
std::vector<PoseGraphEdge> mapGraphEdges(const SlamMap& map, int min_shared = 30);

/// Applies optimised keyframe poses to the map: sets them and moves each point with its reference
/// keyframe (p' = T'_map_ref * T_map_ref^-1 * p).
void correctMap(SlamMap& map, const std::map<int, Pose>& corrected);

}  // namespace planetary_perception::stereo_slam

// A query set: camera images with their sky masks, intrinsics and true pose, for evaluation, the
// demo and the tests. Written by skyline_render_queries (rendered on a DEM) or by hand for real
// photographs. Folder layout:
//   queries.yaml       camera_info: <file>, dem_identity: <optional>, queries: [{image, sky_mask, x_m,
//                      y_m, heading_deg, pitch_deg, roll_deg}, ...] (paths relative to the folder;
//                      heading: REP 103 yaw of the optical axis, 0 = east, counter-clockwise)
//   camera_info.yaml   ROS camera_info YAML
//   images/NNNN.png, masks/NNNN.png (255 = sky)
#pragma once

#include <string>
#include <vector>

#include "planetary_perception/common/camera_model.h"
#include "planetary_perception/common/result.h"

namespace planetary_perception::skyline {

struct Query {
  std::string image, sky_mask;  ///< absolute paths once loaded
  double x_m = 0, y_m = 0;      ///< true position (dem frame)
  double heading_deg = 0, pitch_deg = 0, roll_deg = 0;
};

struct QuerySet {
  std::string folder;
  CameraInfo camera_info;
  std::string dem_identity;  ///< of the DEM the queries were rendered on (empty: unknown)
  std::vector<Query> queries;
};

/// Reads and checks queries.yaml and its camera_info (every listed file must exist).
Result<QuerySet> loadQuerySet(const std::string& folder);
/// Writes queries.yaml and camera_info.yaml (query paths relative to the folder).
Status saveQuerySet(const QuerySet& set);

}  // namespace planetary_perception::skyline

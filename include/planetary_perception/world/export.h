// Ground truth of a scene's terrain for map-accuracy checks: the top surface (sand, rocks, tube)
// as a DEM (GeoTIFF through common/dem.h, metres in the map frame) and as a point cloud (PCD).
#pragma once

#include <string>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <opencv2/core.hpp>

#include "planetary_perception/common/dem.h"
#include "planetary_perception/common/result.h"
#include "planetary_perception/world/renderer.h"

namespace planetary_perception::world {

/// The DEM is common to the world (ground truth) and the dense map (measured).
using Dem = planetary_perception::Dem;
/// The `source` its GeoTIFFs record (writeDemGeoTiff).
inline constexpr const char* kGroundTruthDemSource = "planetary_perception synthetic world (ground truth)";

/// The top surface of the renderer's scene sampled every cell_m over its ground.
Dem groundTruthDem(const Renderer& renderer, double cell_m);

/// The DEM's cells as points (x, y, z in the map frame), NaN cells left out.
pcl::PointCloud<pcl::PointXYZ> demPointCloud(const Dem& dem);
/// demPointCloud as a binary PCD.
Status writeDemPointCloud(const Dem& dem, const std::string& path);

}  // namespace planetary_perception::world

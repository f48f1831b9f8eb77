// Ground truth of a scene's terrain for map-accuracy checks: the top surface (sand, rocks, tube)
// as a DEM (GeoTIFF through GDAL, metres in the map frame) and as a point cloud (PCD).
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "planetary_perception/common/result.h"
#include "planetary_perception/world/renderer.h"

namespace planetary_perception::world {

/// A DEM on a regular grid: row 0 at the north edge (y_max), NaN where nothing is.
struct Dem {
  cv::Mat height;      ///< CV_32FC1 [m]
  double x0_m = 0;     ///< east coordinate of column 0's centre
  double y_max_m = 0;  ///< north coordinate of row 0's centre
  double cell_m = 0.1;
};

/// The top surface of the renderer's scene sampled every cell_m over its ground.
Dem groundTruthDem(const Renderer& renderer, double cell_m);

/// Float32 GeoTIFF with the grid's geotransform, nodata = NaN, and no geographic CRS (a local
/// metric frame, recorded in the metadata as frame=map).
Status writeDemGeoTiff(const Dem& dem, const std::string& path);
Result<Dem> readDemGeoTiff(const std::string& path);

/// Binary PCD of the DEM's cells as points (x, y, z in the map frame), NaN cells left out.
Status writeDemPointCloud(const Dem& dem, const std::string& path);

}  // namespace planetary_perception::world

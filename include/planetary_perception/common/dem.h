// A digital elevation model on a regular north-up grid, in a local metric frame (the map frame),
// and its GeoTIFF file through GDAL. The world writes ground-truth DEMs, the dense map measured ones.
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "planetary_perception/common/result.h"

namespace planetary_perception {

/// Row 0 at the north edge (y_max), NaN where nothing is.
struct Dem {
  cv::Mat height;      ///< CV_32FC1 [m]
  double x0_m = 0;     ///< east coordinate of column 0's centre
  double y_max_m = 0;  ///< north coordinate of row 0's centre
  double cell_m = 0.1;
};

/// Float32 GeoTIFF with the grid's geotransform, nodata = NaN, and no geographic CRS (a local
/// metric frame, recorded in the metadata as frame=map, with `source` saying what made it).
Status writeDemGeoTiff(const Dem& dem, const std::string& path, const std::string& source);
Result<Dem> readDemGeoTiff(const std::string& path);

}  // namespace planetary_perception

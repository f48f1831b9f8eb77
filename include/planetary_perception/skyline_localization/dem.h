// Digital elevation models for skyline localization: any raster GDAL reads (GeoTIFF, ESRI ASCII
// grid, ...), reprojected to a local metric frame when it is geographic, with nodata kept as NaN
// and bilinear height lookup; and synthetic DEMs (fractal mountains, crater rims, plains) for tests.
// Frame "dem": x east, y north, z up, metres (REP 103).
#pragma once

#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

#include "planetary_perception/common/result.h"

namespace planetary_perception::skyline {

struct Dem {
  cv::Mat height;        ///< CV_32FC1 [m], row 0 at the north edge; NaN = no data
  double x0_m = 0;       ///< east coordinate of column 0's centre
  double y_max_m = 0;    ///< north coordinate of row 0's centre
  double cell_m = 1;     ///< square cells
  std::string frame;     ///< how the metric frame was made (e.g. "tmerc about 40.15N 105.45W")
  std::string identity;  ///< fingerprint of the grid and its heights: equal DEMs, equal identities

  int cols() const { return height.cols; }
  int rows() const { return height.rows; }
  double xMax() const { return x0_m + (cols() - 1) * cell_m; }
  double yMin() const { return y_max_m - (rows() - 1) * cell_m; }
  bool contains(double x, double y) const;
  /// Bilinear height at (x, y); NaN outside the grid or next to a no-data sample.
  double heightAt(double x, double y) const;
  /// Recomputes identity from the grid and the heights.
  void fingerprint();
};

struct DemLoadOptions {
  /// Metric frame for geographic rasters: "tmerc" (transverse Mercator about the DEM's centre, a
  /// local east-north frame with its origin there) or "utm" (the centre's UTM zone).
  std::string projection = "tmerc";
  /// Cell of the reprojected grid [m]; 0 = the source's smaller cell side.
  double cell_m = 0;
  /// CRS of a raster that carries none ("EPSG:4326", any GDAL user input), "auto" (a raster
  /// without CRS whose bounds fit longitudes and latitudes with cells under 0.01 is taken as
  /// WGS 84, else as metric) or "metric" (already metric: x east, y north).
  std::string source_crs = "auto";

  std::string problem() const;
};

/// Loads and reprojects a DEM; fails naming the file and what is wrong (unreadable, no band, no
/// valid height, a non-north-up geotransform, a failed reprojection).
Result<Dem> loadDem(const std::string& path, const DemLoadOptions& options = {});

/// Float32 GeoTIFF in the DEM's metric frame (no CRS), nodata NaN: loadDem reads it back equal.
Status saveDem(const Dem& dem, const std::string& path);

struct SyntheticDemConfig {
  std::string kind = "mountains";  ///< "mountains" (fractal ridges), "craters" (rims on a plain), "plains"
  double size_m = 6000;            ///< square extent
  double cell_m = 30;
  double relief_m = 400;  ///< peak-to-valley height of the mountains or crater rims (plains: roughness)
  std::uint64_t seed = 1;

  std::string problem() const;
};

/// The same config gives the same DEM, bit for bit; centred on (0, 0).
Result<Dem> syntheticDem(const SyntheticDemConfig& config);

}  // namespace planetary_perception::skyline

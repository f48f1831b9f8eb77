// A digital elevation model from a map's points (the dense-mapping paper exports a 0.3 m DEM and
// its hillshade): per cell the maximum and mean height, holes filled from their neighbours within
// a limit, a hillshade by Horn's slope and aspect, and GeoTIFF and PNG files.
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "planetary_perception/common/dem.h"
#include "planetary_perception/dense_mapping/cloud.h"

namespace planetary_perception::dense_mapping {

struct DemOptions {
  double resolution_m = 0.3;
  int fill_max_cells =
      2;  ///< a hole is filled (mean of the cells with data within this many cells) when it has any; 0: none
  double sun_azimuth_deg = 315;   ///< hillshade light, clockwise from north (+y)
  double sun_elevation_deg = 45;  ///< above the horizon
  std::string problem() const;
};

/// Grids of one shape (row 0 at the north edge), NaN where no point fell and no fill reached.
struct DemLayers {
  Dem max;                    ///< the highest point per cell: the top surface
  Dem mean;                   ///< the mean height per cell
  cv::Mat count;              ///< CV_32SC1: points per cell (0 in filled cells)
  cv::Mat filled;             ///< CV_8UC1: 255 where the height was filled, not measured
  int cellsWithData() const;  ///< finite cells of max (measured or filled)
};

/// The grid over the points' x, y extent (map frame, z up per REP 103), cell edges on multiples of
/// the resolution. Fails when there is no finite point.
Result<DemLayers> buildDem(const Cloud& points, const DemOptions& options);

/// Horn's hillshade of a DEM: 255 * (cos(zenith) cos(slope) + sin(zenith) sin(slope)
/// cos(azimuth - aspect)), clipped to 1..255; 0 where the cell or a neighbour needed is NaN.
cv::Mat hillshade(const Dem& dem, double sun_azimuth_deg, double sun_elevation_deg);

struct DemFiles {
  std::string dem_path;        ///< folder/dem.tif: the max layer, float32 metres, nodata NaN
  std::string mean_path;       ///< folder/dem_mean.tif
  std::string hillshade_path;  ///< folder/hillshade.png
};

/// Writes the layers into folder (created if missing); fails naming the file that could not be
/// written, and then writes nothing more.
Result<DemFiles> writeDem(const DemLayers& dem, const std::string& folder, double sun_azimuth_deg,
                          double sun_elevation_deg);

}  // namespace planetary_perception::dense_mapping

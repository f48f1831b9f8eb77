// The skyline database: panoramas rendered on a grid of candidate positions, stored in one binary
// file with the grid, the DEM's identity and the render options, so that a database meets only the
// DEM and options it was made for.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "planetary_perception/skyline_localization/panorama.h"

namespace planetary_perception::skyline {

/// Candidates on a regular grid about a centre (dem frame); row 0 at the south.
struct CandidateGrid {
  double centre_x_m = 0, centre_y_m = 0;
  double span_x_m = 2000, span_y_m = 2000;  ///< 2 km x 2 km at 100 m: 21 x 21 = 441 (the paper)
  double spacing_m = 100;

  int cols() const;
  int rows() const;
  int size() const { return cols() * rows(); }
  Eigen::Vector2d position(int index) const;
  std::string problem() const;
  bool operator==(const CandidateGrid& o) const;
};

struct SkylineDatabase {
  CandidateGrid grid;
  PanoramaOptions render;
  std::string dem_identity;
  /// Per candidate: valid (on the DEM, with data), ground height, and its panorama's elevations
  /// quantised to kElevationUnitRad (candidate-major, render.bins() per candidate).
  std::vector<std::uint8_t> valid;
  std::vector<float> ground_z_m;
  std::vector<std::int16_t> elevation;

  static constexpr double kElevationUnitRad = 1e-4;  ///< 0.0057 degrees
  const std::int16_t* skyline(int candidate) const {
    return elevation.data() + static_cast<std::size_t>(candidate) * render.bins();
  }
  std::size_t memoryBytes() const;
};

struct BuildOptions {
  int threads = 0;  ///< 0 = all cores
  bool progress = true;
};

/// Renders every candidate (in parallel); candidates off the DEM are stored as invalid. Fails on
/// invalid options or when no candidate is valid.
Result<SkylineDatabase> buildDatabase(const Dem& dem, const CandidateGrid& grid, const PanoramaOptions& render,
                                      const BuildOptions& options = {});

Status saveDatabase(const SkylineDatabase& db, const std::string& path);
/// Reads and checks a database file (magic, version, sizes); fails naming the file.
Result<SkylineDatabase> loadDatabase(const std::string& path);
/// Empty when db was built from this DEM with these options, else what differs.
std::string mismatch(const SkylineDatabase& db, const Dem& dem, const PanoramaOptions& render,
                     const CandidateGrid* grid = nullptr);

}  // namespace planetary_perception::skyline

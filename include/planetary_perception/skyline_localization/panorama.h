// 360-degree horizon panoramas rendered from a DEM: for a position and camera height, the
// elevation angle of the skyline (and its range) at every azimuth. Rays are marched outwards cell
// by cell over a max-height pyramid: a pyramid block whose highest point cannot rise above the
// horizon found so far is skipped whole, so most of the terrain is never visited; in the DEM cells
// that remain, the highest elevation of the bilinear surface along the ray is found in closed form.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "planetary_perception/skyline_localization/dem.h"

namespace planetary_perception::skyline {

struct PanoramaOptions {
  double azimuth_step_deg = 0.05;     ///< must divide 360
  double view_horizon_m = 5000;       ///< farthest terrain that counts
  bool curvature = false;             ///< lower far terrain by d^2 / (2 R)
  double planet_radius_m = 3389.5e3;  ///< Mars
  double camera_height_m = 2.0;       ///< above the ground (Perseverance's Mastcam-Z is about 2 m)

  int bins() const;
  std::string problem() const;
  bool operator==(const PanoramaOptions& o) const;
};

/// Bin i looks along yaw = i * step, counter-clockwise from east (REP 103: 0 = east, 90 = north).
struct Panorama {
  double azimuth_step_rad = 0;
  std::vector<float> elevation_rad;  ///< highest terrain above the horizontal; -pi/2 where no terrain is
  std::vector<float> range_m;        ///< distance to that terrain; 0 where none

  int bins() const { return static_cast<int>(elevation_rad.size()); }
};

class PanoramaRenderer {
 public:
  /// Keeps a reference: the DEM must outlive the renderer. Options must be valid.
  PanoramaRenderer(const Dem& dem, const PanoramaOptions& options);

  /// The panorama seen from camera_height_m above the ground at (x, y); fails off the DEM or on
  /// no data.
  Result<Panorama> render(double x_m, double y_m) const;
  /// The same from an eye at the given height (z, dem frame).
  Panorama renderFrom(double x_m, double y_m, double eye_z_m) const;
  /// The same without the pyramid: every DEM cell along every ray (the reference of tests and
  /// benchmarks; identical up to rounding).
  Panorama renderExhaustive(double x_m, double y_m, double eye_z_m) const;

  const PanoramaOptions& options() const { return options_; }

 private:
  Panorama march(double x_m, double y_m, double eye_z_m, bool skip) const;
  struct Level {
    cv::Mat max;  // CV_32FC1, highest sample of each 2^k x 2^k block (NaN-free: no data = -inf)
    double cell_m;
  };
  const Dem& dem_;
  PanoramaOptions options_;
  std::vector<Level> pyramid_;
};

/// Equirectangular terrain mask for display: CV_8UC1, 255 where terrain, 0 sky; column c looks
/// along the compass azimuth c * 360 / width (clockwise from north, as a viewer turning right),
/// row r at elevation max_el - r * (max_el - min_el) / (rows - 1).
cv::Mat terrainMask(const Panorama& panorama, int width, int rows, double min_elevation_deg, double max_elevation_deg);

}  // namespace planetary_perception::skyline

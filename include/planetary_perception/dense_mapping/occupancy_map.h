// An OctoMap (octomap::ColorOcTree) of dense points: occupied at the points, free along the rays
// from the camera to them. Two insertions: ray casting per point (OctoMap's insertPointCloud, as
// octomap_server does), and a discretised one that casts one ray per distinct end voxel and
// updates every voxel once per cloud (the speed the dense map needs).
#pragma once

#include <memory>
#include <string>

#include <Eigen/Core>

#include "planetary_perception/dense_mapping/cloud.h"

namespace octomap {
class ColorOcTree;
}

namespace planetary_perception::dense_mapping {

struct OccupancyMapOptions {
  double resolution_m = 0.05;
  double max_range_m = 12.0;  ///< points farther from the origin are left out (< 0: none)
  bool discretised = true;    ///< false: a ray per point (OctoMap's insertPointCloud)
  double prob_hit = 0.7, prob_miss = 0.4;
  double clamp_min = 0.12, clamp_max = 0.97;
  std::string problem() const;
};

class OccupancyMap {
 public:
  explicit OccupancyMap(const OccupancyMapOptions& options = OccupancyMapOptions());
  ~OccupancyMap();
  OccupancyMap(OccupancyMap&&) noexcept;
  OccupancyMap& operator=(OccupancyMap&&) noexcept;

  /// Inserts points (map frame) seen from origin (the camera centre); the colour of an occupied
  /// voxel is the mean of the points that fell in it.
  void insert(const Cloud& points, const Eigen::Vector3d& origin);
  void clear();

  /// Centres (and colour) of the occupied leaves, at the finest resolution, in a fixed order.
  Cloud occupiedCentres() const;
  std::size_t occupiedCount() const;
  std::size_t memoryBytes() const;

  /// .bt (binary: occupancy only, octovis opens it) or .ot (full: with colour), by extension.
  Status write(const std::string& path) const;
  /// Reads a .bt or .ot written by write() (or by OctoMap tools); the options' resolution becomes
  /// the file's (OctoMap files do not store the sensor model: the probabilities are OctoMap's defaults).
  static Result<OccupancyMap> read(const std::string& path);

  const octomap::ColorOcTree& tree() const { return *tree_; }
  const OccupancyMapOptions& options() const { return options_; }

 private:
  OccupancyMapOptions options_;
  std::unique_ptr<octomap::ColorOcTree> tree_;
};

}  // namespace planetary_perception::dense_mapping

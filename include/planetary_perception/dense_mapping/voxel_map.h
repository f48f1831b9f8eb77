// A voxel map that fuses dense points (the dense-mapping paper's Section 3.2.2): each voxel keeps
// how many clouds (keyframes) hit it, and the sums of its points' colours and positions; voxels
// seen by fewer than min_hits clouds are not part of the map (a mismatch of one keyframe, dense
// as it may be, does not make a surface). Insertions can be undone exactly (integer sums), so
// that a keyframe moved by a loop closure is re-fused.
#pragma once

#include <cstdint>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "planetary_perception/dense_mapping/cloud.h"

namespace planetary_perception::dense_mapping {

struct VoxelMapOptions {
  double resolution_m = 0.05;
  int min_hits = 2;      ///< voxels hit by fewer clouds are left out of occupied()
  bool centroid = true;  ///< occupied() gives each voxel's mean point (false: its centre)
  std::string problem() const;
};

class VoxelMap {
 public:
  explicit VoxelMap(const VoxelMapOptions& options = VoxelMapOptions());

  /// One cloud (a keyframe's points): one hit to every voxel it has a finite point in, and each
  /// point's colour and position to its voxel's sums.
  void insert(const Cloud& points);
  /// Undoes insert(points) exactly (voxels that drop to no hits disappear).
  void remove(const Cloud& points);
  void clear();

  /// The mean point (or the centre) and mean colour of each voxel with at least min_hits hits, in
  /// a fixed order (by voxel index), so that equal maps give equal clouds.
  Cloud occupied() const;
  std::size_t voxelCount() const;     ///< voxels hit at least once
  std::size_t occupiedCount() const;  ///< voxels with at least min_hits hits
  std::size_t memoryBytes() const;    ///< an estimate of the map's heap use
  const VoxelMapOptions& options() const { return options_; }

 private:
  struct Voxel {
    std::uint32_t hits = 0;  ///< clouds
    std::uint32_t points = 0;
    std::uint32_t r = 0, g = 0, b = 0;  ///< colour sums
    std::int64_t x = 0, y = 0, z = 0;   ///< position sums, in 0.1 mm steps from the voxel's corner
  };
  std::uint64_t key(const Point& p) const;
  /// The cloud's finite points as (voxel key, index), sorted by key.
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed(const Cloud& points) const;
  void add(const Cloud& points, int sign);
  VoxelMapOptions options_;
  std::unordered_map<std::uint64_t, Voxel> voxels_;
};

}  // namespace planetary_perception::dense_mapping

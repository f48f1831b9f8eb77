// The dense map of the stereo SLAM (the dense-mapping paper's Section 3.2): at each keyframe the
// disparity is filtered for confidence, turned into points in the camera frame (kept, so that a
// keyframe moved by a loop closure is re-fused) and fused into a voxel map and an OctoMap at the
// keyframe's pose; the DEM and the files come from the fused voxels.
#pragma once

#include <map>
#include <memory>
#include <optional>
#include <string>

#include "planetary_perception/common/config.h"
#include "planetary_perception/dense_mapping/cloud.h"
#include "planetary_perception/dense_mapping/dem.h"
#include "planetary_perception/dense_mapping/occupancy_map.h"
#include "planetary_perception/dense_mapping/voxel_map.h"
#include "planetary_perception/stereo_slam/disparity.h"

namespace planetary_perception::dense_mapping {

struct DenseMapOptions {
  stereo_slam::ConfidenceOptions confidence;  ///< applied to each keyframe's disparity
  CloudOptions cloud;
  VoxelMapOptions voxels;
  bool octomap = true;  ///< also fuse into an OctoMap (free space by ray casting)
  OccupancyMapOptions occupancy;
  DemOptions dem;
  double refuse_translation_m = 0.005;  ///< a keyframe that moves more than this is re-fused
  double refuse_rotation_deg = 0.1;
  std::string problem() const;

  /// From a config map (config/stereo_slam.yaml's "dense_map" section); throws ConfigError naming the key.
  static DenseMapOptions fromConfig(ConfigReader& r);
};

class DenseMap {
 public:
  /// Fails when the options are invalid.
  static Result<std::unique_ptr<DenseMap>> create(const StereoCamera& camera, const DenseMapOptions& options);

  /// Fuses keyframe `id` seen at T_map_cam (left optical frame): `disparity` (CV_32FC1, made by
  /// `matcher` from left and right, rectified, CV_8UC1 or CV_8UC3 BGR: the points' colour) is
  /// filtered, turned into points and inserted. A keyframe id already in the map is replaced. Returns the points
  /// inserted; fails (changing nothing) on images of the wrong size or type.
  Result<int> addKeyframe(int id, const Pose& T_map_cam, const cv::Mat& left, const cv::Mat& right,
                          const cv::Mat& disparity, const stereo_slam::DisparityOptions& matcher);

  /// New poses of keyframes (after a loop closure or bundle adjustment); those that moved more
  /// than refuse_translation_m / refuse_rotation_deg are re-fused: out of the voxel map and back in
  /// at the new pose, exactly. The OctoMap, whose updates do not undo, is rebuilt from every
  /// keyframe when one moved and rebuild_octomap is set (the node sets it after loop closures, not
  /// after each bundle adjustment's millimetres, as a rebuild costs every keyframe's insertion).
  /// Unknown ids are ignored. Returns the keyframes re-fused.
  int updatePoses(const std::map<int, Pose>& T_map_cam, bool rebuild_octomap = true);

  void clear();
  bool empty() const { return keyframes_.empty(); }
  int keyframeCount() const { return static_cast<int>(keyframes_.size()); }
  std::size_t pointCount() const;  ///< dense points kept over all keyframes

  /// The fused map: voxel centres seen at least min_hits times, with their mean colour.
  Cloud occupied() const { return voxels_.occupied(); }
  const VoxelMap& voxels() const { return voxels_; }
  /// Null when options.octomap is false.
  const OccupancyMap* octomap() const { return octomap_.get(); }

  /// The DEM of the fused map (resolution_m <= 0: the options'). Fails when the map is empty.
  Result<DemLayers> dem(double resolution_m = 0) const;

  /// Saves by the path's extension: .bt / .ot the OctoMap, .pcd / .ply the fused voxels. Fails
  /// (naming why, with nothing mapped lost) on an unknown extension, an unwritable path, an empty
  /// map or .bt/.ot without an OctoMap.
  Status save(const std::string& path) const;

  /// Heap use of the voxel map, the OctoMap and the kept keyframe points.
  std::size_t memoryBytes() const;
  const DenseMapOptions& options() const { return options_; }

 private:
  DenseMap(const StereoCamera& camera, const DenseMapOptions& options);
  struct KeyframeCloud {
    Pose T_map_cam;
    Cloud points;  ///< in the camera frame
  };
  void insert(const KeyframeCloud& kf);
  void rebuildOctomap();

  StereoCamera camera_;
  DenseMapOptions options_;
  std::map<int, KeyframeCloud> keyframes_;  ///< by id: a fixed order for the OctoMap's rebuild
  VoxelMap voxels_;
  std::unique_ptr<OccupancyMap> octomap_;
};

}  // namespace planetary_perception::dense_mapping

// The depot map: what Mars 2020 leaves for the Fetch rover at a sample depot. A folder with
//
//   depot_map.yaml      format, version, frame (the map {O}), references and tubes:
//     references: [{id, left, right, mask_left, mask_right, camera_info_left, camera_info_right,
//                   T_map_cam: {xyz_m, quaternion_xyzw}}]   (T_O_C of the left optical frame)
//     tubes:      [{id, T_map_tube: {...}}]                  (T_O_T)
//   <files>             rectified images (mono8 or bgr8 PNG), rock masks (mono8, non-zero = rock,
//                       segmented by operators), ROS camera_info YAML; paths relative to the folder
//   features/<id>.yml.gz  the cached SIFT features of each reference (written on first use);
//                       <id>.<preprocess>.yml.gz those of a preprocessing (the light channel's)
//
// The loader checks everything it can without decoding images (fields, files present, camera_info
// readable and a rectified pair, unique ids); loadReferenceImages checks sizes against camera_info.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "planetary_perception/common/camera_model.h"
#include "planetary_perception/common/result.h"
#include "planetary_perception/common/se3.h"
#include "planetary_perception/tube_localization/stereo_matching.h"

namespace planetary_perception::tube_localization {

struct DepotReference {
  std::string id;
  std::string left, right, mask_left, mask_right, camera_info_left, camera_info_right;  ///< relative paths
  CameraInfo info_left, info_right;
  Pose T_map_cam;  ///< left optical frame in the map
};

struct DepotTube {
  std::string id;
  Pose T_map_tube;
};

struct DepotMap {
  std::string folder;
  std::string frame_id = "map";
  std::vector<DepotReference> references;
  std::vector<DepotTube> tubes;

  std::string path(const std::string& relative) const { return folder + "/" + relative; }
};

/// Reads and checks folder/depot_map.yaml; the error names the file, the field or the missing file.
Result<DepotMap> loadDepotMap(const std::string& folder);

/// Writes map.folder/depot_map.yaml (the files it names must be there already).
Status saveDepotMap(const DepotMap& map);

struct ReferenceImages {
  cv::Mat left, right;            ///< as stored (mono8 or bgr8)
  cv::Mat mask_left, mask_right;  ///< mono8
};

/// Reads one reference's images and masks; fails naming the file that is unreadable or whose size
/// differs from its camera_info.
Result<ReferenceImages> loadReferenceImages(const DepotMap& map, const DepotReference& reference);

/// The features of a reference: from its cache (features/<id>.yml.gz) when the cache was written by
/// this version, with these options, from these very files; otherwise detected and cached again.
/// A cache that cannot be written is not an error (note says so).
struct CachedFeatures {
  StereoFeatures features;
  bool from_cache = false;
  std::string note;  ///< why the cache was not used or not written; empty when all went well
};
Result<CachedFeatures> referenceFeatures(const DepotMap& map, const DepotReference& reference,
                                         const FeatureOptions& options = {});

}  // namespace planetary_perception::tube_localization

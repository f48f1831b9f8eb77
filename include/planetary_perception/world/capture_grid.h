// The capture grid of the tube-localization paper as a dataset generator, and its reader:
// rock densities x distances from the tube x view angles on a half circle centred on the tube x
// camera heights x lighting settings x rigs, cameras looking at the tube; and conditions of the
// same scenes years later: the tube half or fully buried under drifting sand (drifts in the lee of
// the rocks too), or everything under a thin dust layer.
//
// View angle a places the camera at tube + d (cos a, -sin a) horizontally (0 = east of the tube,
// 90 = south, 180 = west) and `height` above the sand under it.
//
// Folder layout (every pose is T_map_X: X's frame into the depot map {O}):
//   index.yaml                 scale, rigs (camera_info files, baseline), scenes (scene file,
//                              tube id and T_map_tube), captures (parameters, files, T_map_cam
//                              of the left optical frame)
//   index.csv                  the captures, one line each
//   cameras/<rig>_{left,right}.yaml   ROS camera_info of the rectified pair
//   <scene>/scene.yaml         the SceneConfig that regenerates the scene; <scene> is the density
//                              ("dense"), or density_condition ("dense_tube_buried")
//   <scene>/<capture>/{left,right}.png, labels_{left,right}.png, depth_left.tiff
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "planetary_perception/common/camera_model.h"
#include "planetary_perception/common/result.h"
#include "planetary_perception/common/se3.h"
#include "planetary_perception/world/scene.h"

namespace planetary_perception::world {

struct CaptureGridConfig {
  std::vector<std::string> densities{"dense", "sparse"};
  std::vector<double> distances_m{1.0, 2.0};
  std::vector<double> angles_deg{0, 20, 40, 60, 70, 80, 90, 100, 110, 120, 140, 160, 180};
  std::vector<double> heights_m{0.8, 1.6};
  std::vector<std::string> lights{"all", "north", "east", "south", "west"};
  std::vector<std::string> rigs{"grasshopper", "flea"};
  std::vector<std::string> conditions{"clean"};  ///< clean, tube_half_buried, tube_buried, dusty
  double scale = 0.5;                            ///< resolution scale of the 2448x2048 cameras
  std::uint64_t seed = 1;
  int jobs = 2;
  bool labels = true;
  bool depth = true;
  bool progress = true;

  /// Empty when usable, else what is wrong (naming the option).
  std::string problem() const;
  std::size_t size() const;
};

/// The condition names, and the scene key of a density in a condition ("dense", "dense_dusty").
const std::vector<std::string>& conditionNames();
std::string sceneKey(const std::string& density, const std::string& condition);
/// The depot scene of a density in a condition: the same rocks and tube, the tube under a drift
/// of half or one and a half times its diameter (and 3 cm drifts behind rocks), or dust (0.5).
SceneConfig conditionScene(SceneConfig scene, const std::string& condition);

struct Capture {
  std::string id;
  std::string density, light, rig;
  std::string condition = "clean";
  double distance_m = 0, angle_deg = 0, height_m = 0;
  Pose T_map_cam;         ///< left optical frame
  int visible_rocks = 0;  ///< rocks of 10 cm or more covering at least 0.05 % of the left image
  std::string left, right, labels_left, labels_right, depth_left;  ///< paths relative to the folder
};

struct CaptureDataset {
  std::string folder;
  double scale = 0.5;
  struct Rig {
    CameraInfo left, right;
    double baseline_m = 0;
  };
  std::map<std::string, Rig> rigs;
  struct SceneEntry {
    std::string scene_file;
    std::string tube_id;
    Pose T_map_tube;
  };
  std::map<std::string, SceneEntry> scenes;  ///< by scene key
  std::vector<Capture> captures;

  /// The scene a capture shows.
  const SceneEntry& scene(const Capture& c) const { return scenes.at(sceneKey(c.density, c.condition)); }

  /// Path of a file of the dataset (relative paths are relative to the folder).
  std::string path(const std::string& relative) const { return folder + "/" + relative; }
};

/// A slice of a capture dataset: each list names the values a capture may have (empty: any).
struct CaptureFilter {
  std::vector<std::string> densities, conditions, lights, rigs;
  std::vector<double> distances_m, angles_deg, heights_m;

  bool matches(const Capture& c) const;
};

/// Renders and writes the grid; progress on stderr. Fails naming what could not be written.
Result<CaptureDataset> writeCaptureGrid(const CaptureGridConfig& config, const std::string& folder);

/// Reads index.yaml and the camera_info files; fails naming the file and field that is wrong.
Result<CaptureDataset> loadCaptureDataset(const std::string& folder);

}  // namespace planetary_perception::world

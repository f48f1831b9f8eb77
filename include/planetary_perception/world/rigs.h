// The stereo rigs of the papers, as rectified pinhole pairs.
//   grasshopper   colour 2448x2048, baseline 10 cm, 27 deg horizontal field of view
//   flea          mono   2448x2048, baseline 30 cm, 37 deg   (tube-localization paper)
//   construction  mono    484x366,  baseline 20 cm, 66 deg   (construction-mapping rover)
// grasshopper and flea share one plate: the flea's left camera sits 10 cm to the left of and
// 6 cm above the grasshopper's left camera, looking the same way.
#pragma once

#include <string>
#include <vector>

#include "planetary_perception/common/camera_model.h"
#include "planetary_perception/common/result.h"
#include "planetary_perception/common/se3.h"

namespace planetary_perception::world {

struct RigSpec {
  std::string name;
  int width, height;
  double hfov_deg;
  double baseline_m;
  bool colour;
  Pose T_plate_left;  ///< left optical frame on the camera plate (plate = grasshopper left optical)
};

/// "grasshopper", "flea" or "construction".
Result<RigSpec> rigSpec(const std::string& name);
std::vector<std::string> rigNames();

/// The rectified pair at a resolution scale (0.5: 1224x1024 for the 2448x2048 cameras).
StereoCamera makeStereo(const RigSpec& spec, double scale = 1.0);

/// ROS camera_info of both cameras (P_right(0,3) = -fx * baseline); names <rig>_left/_right.
std::pair<CameraInfo, CameraInfo> stereoCameraInfo(const StereoCamera& stereo, const std::string& name);

}  // namespace planetary_perception::world

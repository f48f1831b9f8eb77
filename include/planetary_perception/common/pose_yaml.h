// Poses in configuration and dataset files: {xyz_m: [x, y, z], and rpy_rad: [r, p, y] (fixed
// axes, R = Rz Ry Rx) or quaternion_xyzw: [x, y, z, w]}.
#pragma once

#include <yaml-cpp/yaml.h>

#include "planetary_perception/common/config.h"
#include "planetary_perception/common/se3.h"

namespace planetary_perception {

/// Reads xyz_m and one of rpy_rad / quaternion_xyzw from a map (throws ConfigError naming the key).
Pose readPose(ConfigReader& reader);

/// Writes xyz_m and quaternion_xyzw (17 significant digits) as the values of the current map.
void emitPose(YAML::Emitter& out, const Pose& T);

}  // namespace planetary_perception

// Reading and writing camera calibration in the ROS camera_info YAML format
// (what camera_calibration writes and camera_info_manager reads).
#pragma once

#include <string>

#include "planetary_perception/common/camera_model.h"
#include "planetary_perception/common/result.h"

namespace planetary_perception {

/// Parses camera_info YAML text; the error names the file (source) and the field that is wrong.
Result<CameraInfo> parseCameraInfoYaml(const std::string& text, const std::string& source = "<string>");
Result<CameraInfo> readCameraInfoYaml(const std::string& path);

std::string cameraInfoToYaml(const CameraInfo& info);
/// Writes atomically (temporary file then rename), so a failed write never leaves half a file.
Status writeCameraInfoYaml(const CameraInfo& info, const std::string& path);

}  // namespace planetary_perception

#include "planetary_perception/world/rigs.h"

#include <cmath>

namespace planetary_perception::world {

std::vector<std::string> rigNames() { return {"grasshopper", "flea", "construction"}; }

Result<RigSpec> rigSpec(const std::string& name) {
  if (name == "grasshopper") return Result<RigSpec>::success({name, 2448, 2048, 27.0, 0.10, true, Pose::Identity()});
  if (name == "flea")
    return Result<RigSpec>::success(
        {name, 2448, 2048, 37.0, 0.30, false, makePose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.10, -0.06, 0))});
  if (name == "construction") return Result<RigSpec>::success({name, 484, 366, 66.0, 0.20, false, Pose::Identity()});
  return Result<RigSpec>::failure("unknown rig '" + name + "' (grasshopper, flea, construction)");
}

StereoCamera makeStereo(const RigSpec& spec, double scale) {
  const int w = static_cast<int>(std::lround(spec.width * scale)),
            h = static_cast<int>(std::lround(spec.height * scale));
  const double f = 0.5 * w / std::tan(0.5 * spec.hfov_deg * M_PI / 180.0);
  const double cx = 0.5 * (w - 1), cy = 0.5 * (h - 1);
  return StereoCamera(PinholeCamera(f, f, cx, cy, w, h), spec.baseline_m, cx);
}

std::pair<CameraInfo, CameraInfo> stereoCameraInfo(const StereoCamera& stereo, const std::string& name) {
  CameraInfo left = stereo.left().toCameraInfo(name + "_left");
  CameraInfo right = stereo.right().toCameraInfo(name + "_right");
  right.P(0, 3) = -stereo.left().fx() * stereo.baseline();
  return {left, right};
}

}  // namespace planetary_perception::world

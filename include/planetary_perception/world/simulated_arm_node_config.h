// Parameters of the simulated_arm node (config/simulated_arm.yaml): the simulated arm's world
// (world::SimulatedArmConfig), its light and modality, where the toolpoint camera starts, how the
// arm's tf is published (frame names, the camera's mount on the toolpoint, a calibration error)
// and how often images are rendered.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "planetary_perception/common/config.h"
#include "planetary_perception/common/frames.h"
#include "planetary_perception/common/se3.h"
#include "planetary_perception/world/simulated_arm.h"

namespace planetary_perception::world {

struct SimulatedArmNodeConfig {
  SimulatedArmConfig arm;
  std::string light = "ideal";  ///< ideal: the toolpoint camera under the context camera's sun; changed: changed_sun
  double changed_sun_azimuth_deg = 280.0, changed_sun_elevation_deg = 35.0;
  /// The toolpoint camera's optical centre in arm_base [m] and its roll about its (downward) axis.
  Eigen::Vector3d start_xyz_m{0.05, -0.04, 0.6};
  double start_roll_deg = 0.0;
  /// Error of the published arm_base -> toolpoint: tf says T_true * T_error (the arm's calibration).
  Pose T_calibration_error = Pose::Identity();
  /// toolpoint -> toolpoint camera optical frame (as config/rover_frames.yaml's).
  Pose T_toolpoint_camera = poseFromXyzRpy({-0.05, 0.0, 0.03}, {-M_PI / 2, 0.0, -M_PI / 2});
  /// "config": published as static tf from camera_mount; "tf": read from tf (rover_frames publishes it).
  std::string camera_mount_source = "config";
  std::string arm_base_frame = frames::kArmBase;
  std::string toolpoint_frame = frames::kToolpoint;
  std::string toolpoint_camera_frame = frames::kToolpointCameraOptical;
  /// The simulated context camera (static tf from arm_base): a frame of its own when another node
  /// publishes the rover's mast_camera_optical_frame.
  std::string context_camera_frame = frames::kMastCameraOptical;
  /// Toolpoint images, periodically (a servo's first registration waits for one newer than its goal).
  double image_rate_hz = 1.0;
  bool publish_after_move = true;  ///< a toolpoint image after each setpoint and each stop of a twist
  double tf_rate_hz = 20.0;        ///< arm_base -> toolpoint, also along a running twist
  double twist_timeout_s = 3.0;    ///< a twist not renewed (or zeroed) for this long stops the arm

  static SimulatedArmNodeConfig fromConfig(ConfigReader& r) {
    SimulatedArmNodeConfig c;
    SimulatedArmConfig& a = c.arm;
    int seed = static_cast<int>(a.seed);
    r.read("seed", seed, nonNegative<int>());
    a.seed = static_cast<std::uint64_t>(seed);
    r.read("relief_m", a.relief_m, inRange(0.0, 0.049));
    r.read("surface_half_size_m", a.surface_half_size_m, inRange(0.06, 5.0));
    r.read("surface_resolution_m", a.surface_resolution_m, inRange(0.001, 0.02));
    r.read("light", c.light, oneOf({"ideal", "changed"}));
    ConfigReader sun = r.child("changed_sun");
    sun.read("azimuth_deg", c.changed_sun_azimuth_deg, inRange(-360.0, 360.0));
    sun.read("elevation_deg", c.changed_sun_elevation_deg, inRange(0.01, 90.0));
    std::string modality = "visible";
    r.read("modality", modality, oneOf({"visible", "albedo"}));
    a.tool_modality = modality == "albedo" ? Modality::kAlbedo : Modality::kVisible;
    ConfigReader ctx = r.child("context_camera");
    ctx.read("x_m", a.context_x_m);
    ctx.read("y_m", a.context_y_m);
    ctx.read("height_m", a.context_height_m, inRange(0.06, 9.99));
    ctx.read("hfov_deg", a.context_hfov_deg, inRange(1.01, 119.99));
    ctx.read("width", a.context_width, inRange(32, 10000));
    ctx.read("height", a.context_height, inRange(32, 10000));
    ctx.read("sun_azimuth_deg", a.context_sun_azimuth_deg, inRange(-360.0, 360.0));
    ctx.read("sun_elevation_deg", a.context_sun_elevation_deg, inRange(0.01, 90.0));
    ConfigReader tool = r.child("toolpoint_camera");
    tool.read("hfov_deg", a.tool_hfov_deg, inRange(1.01, 119.99));
    tool.read("width", a.tool_width, inRange(32, 10000));
    tool.read("height", a.tool_height, inRange(32, 10000));
    int noise_seed = static_cast<int>(a.noise_seed);
    tool.read("noise_seed", noise_seed, nonNegative<int>());
    a.noise_seed = static_cast<std::uint64_t>(noise_seed);
    if (c.light == "changed") {
      a.tool_sun_azimuth_deg = c.changed_sun_azimuth_deg;
      a.tool_sun_elevation_deg = c.changed_sun_elevation_deg;
    } else {
      a.tool_sun_azimuth_deg = a.context_sun_azimuth_deg;
      a.tool_sun_elevation_deg = a.context_sun_elevation_deg;
    }
    ConfigReader ws = r.child("workspace");
    readVector3(ws, "min_m", a.workspace_min);
    readVector3(ws, "max_m", a.workspace_max);
    if (!(a.workspace_min.array() < a.workspace_max.array()).all())
      ws.fail("max_m", "must be larger than min_m in x, y and z");
    if (!(a.workspace_min.z() > 0.02)) ws.fail("min_m", "z must keep the camera above the surface (> 0.02 m)");
    ConfigReader start = r.child("start_pose");
    readVector3(start, "xyz_m", c.start_xyz_m);
    start.read("roll_deg", c.start_roll_deg, inRange(-180.0, 180.0));
    if (!(c.start_xyz_m.array() >= a.workspace_min.array()).all() ||
        !(c.start_xyz_m.array() <= a.workspace_max.array()).all())
      start.fail("xyz_m", "must lie in the workspace (workspace/min_m .. workspace/max_m)");
    c.T_calibration_error = readPose(r.child("tf_calibration_error"), c.T_calibration_error);
    c.T_toolpoint_camera = readPose(r.child("camera_mount"), c.T_toolpoint_camera);
    r.read("camera_mount_source", c.camera_mount_source, oneOf({"config", "tf"}));
    ConfigReader f = r.child("frames");
    f.read("arm_base", c.arm_base_frame, frameId());
    f.read("toolpoint", c.toolpoint_frame, frameId());
    f.read("toolpoint_camera", c.toolpoint_camera_frame, frameId());
    f.read("context_camera", c.context_camera_frame, frameId());
    r.read("image_rate_hz", c.image_rate_hz, inRange(0.01, 100.0));
    r.read("publish_after_move", c.publish_after_move);
    r.read("tf_rate_hz", c.tf_rate_hz, inRange(1.0, 1000.0));
    r.read("twist_timeout_s", c.twist_timeout_s, positive<double>());
    if (const std::string why = a.problem(); !why.empty()) throw ConfigError(why);
    return c;
  }

 private:
  static void readVector3(ConfigReader& r, const std::string& key, Eigen::Vector3d& v) {
    std::vector<double> xyz{v.x(), v.y(), v.z()};
    r.read(key, xyz, finiteVector(3));
    v = Eigen::Vector3d(xyz[0], xyz[1], xyz[2]);
  }
  /// {xyz_m: [x, y, z], rpy_rad: [r, p, y]} (fixed axes, as rover_frames), each defaulting to the pose's.
  static Pose readPose(ConfigReader r, const Pose& fallback) {
    Eigen::Vector3d xyz = fallback.translation(), rpy = rpyFromRotation(fallback.linear());
    readVector3(r, "xyz_m", xyz);
    readVector3(r, "rpy_rad", rpy);
    return poseFromXyzRpy(xyz, rpy);
  }
};

}  // namespace planetary_perception::world

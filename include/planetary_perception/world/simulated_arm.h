// A simulated arm with a toolpoint camera over a rock surface, for the toolpoint servo's tests,
// trials and demo: it integrates commanded camera moves (clipped to a workspace box) and renders
// what the toolpoint camera sees with the world's renderer, under its own light and optionally in
// the "albedo" modality (a stand-in for an instrument that images material, not light). A mast
// ("context") camera looks down at the same surface from farther away, under another light.
//
// Frames: the surface is the plane z = 0 of `arm_base` (x, y on the surface, z up); both cameras
// look down. Poses are T_base_<camera optical frame> (z forward, x right, y down).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include <opencv2/core.hpp>

#include "planetary_perception/common/camera_model.h"
#include "planetary_perception/common/result.h"
#include "planetary_perception/common/se3.h"
#include "planetary_perception/world/renderer.h"

namespace planetary_perception::world {

struct SimulatedArmConfig {
  std::uint64_t seed = 1;  ///< the rock surface
  double relief_m = 0.004;
  /// Square patch of rock with relief, centred on the base's origin; beyond it the rock's texture
  /// goes on over a flat plane. The default covers the context view from 1.5 m.
  double surface_half_size_m = 0.85;
  double surface_resolution_m = 0.002;  ///< heightfield cell (the texture is finer: per pixel)

  double context_x_m = 0, context_y_m = 0;  ///< mast camera's optical centre over the surface
  double context_height_m = 1.5;            ///< above the surface, looking straight down
  double context_hfov_deg = 54.0;
  int context_width = 960, context_height = 720;
  double context_sun_azimuth_deg = 100.0, context_sun_elevation_deg = 55.0;

  double tool_hfov_deg = 54.0;  ///< the paper's Table 4 camera
  int tool_width = 960, tool_height = 720;
  double tool_sun_azimuth_deg = 100.0, tool_sun_elevation_deg = 55.0;  ///< changed light: another direction
  Modality tool_modality = Modality::kVisible;
  std::uint64_t noise_seed = 3;  ///< image noise of the toolpoint camera

  /// Workspace of the toolpoint camera's optical centre in arm_base [m].
  Eigen::Vector3d workspace_min{-0.5, -0.5, 0.1}, workspace_max{0.5, 0.5, 1.6};

  std::string problem() const;
};

class SimulatedArm {
 public:
  /// Generates the surface; fails when the configuration is unusable.
  static Result<std::unique_ptr<SimulatedArm>> create(const SimulatedArmConfig& config);
  ~SimulatedArm();

  /// A camera looking straight down from (x, y, height) with roll about its axis.
  static Pose downLooking(double x_m, double y_m, double height_m, double roll_rad);

  const PinholeCamera& contextCamera() const { return context_camera_; }
  const PinholeCamera& toolCamera() const { return tool_camera_; }
  const Pose& contextPose() const { return T_base_context_; }
  const Pose& toolPose() const { return T_base_tool_; }

  /// Places the toolpoint camera (clipped to the workspace; false when it had to be).
  bool setToolPose(const Pose& T_base_tool);
  /// Applies a move in the current camera frame: T_base_tool := T_base_tool * delta (clipped).
  bool move(const Pose& delta);

  cv::Mat renderContext() const;  ///< bgr8
  /// mono8 (the paper's x-ray sensor is greyscale); each call draws fresh sensor noise, so calls
  /// must not overlap (one arm per thread).
  cv::Mat renderTool() const;

  /// Where a context pixel's surface point (z = 0) appears in the current toolpoint view.
  Eigen::Vector2d contextToTool(const Eigen::Vector2d& context_px) const;
  /// The surface point (z = 0) under a context pixel, in arm_base.
  Eigen::Vector3d surfacePoint(const Eigen::Vector2d& context_px) const;

 private:
  SimulatedArm() = default;
  SimulatedArmConfig config_;
  struct World;
  std::unique_ptr<World> world_;
  PinholeCamera context_camera_{1, 1, 0, 0, 1, 1}, tool_camera_{1, 1, 0, 0, 1, 1};
  Pose T_base_context_ = Pose::Identity(), T_base_tool_ = Pose::Identity();
  mutable std::uint64_t tool_frames_ = 0;
};

}  // namespace planetary_perception::world

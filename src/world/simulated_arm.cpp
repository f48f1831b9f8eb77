#include "planetary_perception/world/simulated_arm.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "planetary_perception/world/noise.h"
#include "planetary_perception/world/scene.h"

namespace planetary_perception::world {

namespace {

constexpr double kDeg = M_PI / 180.0;

PinholeCamera pinhole(double hfov_deg, int w, int h) {
  const double f = 0.5 * w / std::tan(0.5 * hfov_deg * kDeg);
  return PinholeCamera(f, f, 0.5 * (w - 1), 0.5 * (h - 1), w, h);
}

// Where a pixel's ray meets the plane z = 0 of arm_base (the cameras look down, so it does unless
// the ray is level or points up: then the point at 1 km along the ray, far outside any view).
Eigen::Vector3d rayOnSurface(const PinholeCamera& camera, const Pose& T_base_cam, const Eigen::Vector2d& px) {
  const Eigen::Vector3d eye = T_base_cam.translation();
  const Eigen::Vector3d ray = T_base_cam.linear() * camera.unproject(px);
  if (ray.z() > -1e-12) return eye + 1000.0 * ray.normalized();
  return eye + ray * (-eye.z() / ray.z());
}

}  // namespace

// The scene must outlive its renderer: both in one heap object that never moves.
struct SimulatedArm::World {
  explicit World(const SceneConfig& config) : scene(generateScene(config)), renderer(scene) {}
  Scene scene;
  Renderer renderer;
};

std::string SimulatedArmConfig::problem() const {
  if (!(relief_m >= 0 && relief_m < 0.05)) return "relief_m must be in [0, 0.05)";
  if (!(surface_half_size_m > 0.05 && surface_half_size_m <= 5.0)) return "surface_half_size_m must be in (0.05, 5]";
  if (!(surface_resolution_m >= 0.001 && surface_resolution_m <= 0.02))
    return "surface_resolution_m must be in [0.001, 0.02]";
  if (!(context_height_m > 0.05 && context_height_m < 10)) return "context_height_m must be in (0.05, 10)";
  if (!std::isfinite(context_x_m) || !std::isfinite(context_y_m)) return "context_x_m and context_y_m must be finite";
  if (!(context_hfov_deg > 1 && context_hfov_deg < 120)) return "context_hfov_deg must be in (1, 120)";
  if (!(tool_hfov_deg > 1 && tool_hfov_deg < 120)) return "tool_hfov_deg must be in (1, 120)";
  if (context_width < 32 || context_height < 32) return "the context image must be at least 32 x 32";
  if (tool_width < 32 || tool_height < 32) return "the toolpoint image must be at least 32 x 32";
  if (!(context_sun_elevation_deg > 0 && context_sun_elevation_deg <= 90 && tool_sun_elevation_deg > 0 &&
        tool_sun_elevation_deg <= 90))
    return "sun elevations must be in (0, 90] deg";
  if (!(workspace_min.array() < workspace_max.array()).all()) return "workspace_min must be below workspace_max";
  if (!(workspace_min.z() > 0.02)) return "workspace_min.z must keep the camera above the surface (> 0.02 m)";
  return "";
}

Result<std::unique_ptr<SimulatedArm>> SimulatedArm::create(const SimulatedArmConfig& config) {
  using R = Result<std::unique_ptr<SimulatedArm>>;
  if (const std::string p = config.problem(); !p.empty()) return R::failure("simulated arm: " + p);
  // Bedrock with millimetre relief, as the close-ups (closeup.cpp) have.
  SceneConfig sc;
  sc.seed = config.seed;
  sc.ground = "rock";
  sc.size_x_m = sc.size_y_m = 2 * config.surface_half_size_m;
  sc.resolution_m = config.surface_resolution_m;
  sc.dune_amplitude_m = config.relief_m;
  sc.dune_wavelength_m = 0.08;
  sc.ripple_amplitude_m = 0.0;
  sc.roughness_m = 0.25 * config.relief_m;
  sc.rocks_per_m2 = sc.pebbles_per_m2 = sc.cluster_rocks_per_m2 = 0.0;
  sc.tube = false;

  std::unique_ptr<SimulatedArm> arm(new SimulatedArm());
  arm->config_ = config;
  arm->world_ = std::make_unique<World>(sc);
  arm->context_camera_ = pinhole(config.context_hfov_deg, config.context_width, config.context_height);
  arm->tool_camera_ = pinhole(config.tool_hfov_deg, config.tool_width, config.tool_height);
  arm->T_base_context_ = downLooking(config.context_x_m, config.context_y_m, config.context_height_m, 0.0);
  arm->setToolPose(downLooking(0.0, 0.0, 0.5 * (config.workspace_min.z() + config.workspace_max.z()), 0.0));
  return R::success(std::move(arm));
}

SimulatedArm::~SimulatedArm() = default;

Pose SimulatedArm::downLooking(double x_m, double y_m, double height_m, double roll_rad) {
  // Optical z = -base z (down), optical x = base x and optical y = -base y at roll 0; roll turns
  // the camera about its optical axis (the image content turns the other way).
  Eigen::Matrix3d R;
  R << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  R = R * Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return makePose(R, Eigen::Vector3d(x_m, y_m, height_m));
}

bool SimulatedArm::setToolPose(const Pose& T_base_tool) {
  const Eigen::Vector3d t = T_base_tool.translation();
  const Eigen::Vector3d clipped = t.cwiseMax(config_.workspace_min).cwiseMin(config_.workspace_max);
  T_base_tool_ = makePose(T_base_tool.linear(), clipped);
  return clipped == t;
}

bool SimulatedArm::move(const Pose& delta) { return setToolPose(T_base_tool_ * delta); }

cv::Mat SimulatedArm::renderContext() const {
  RenderOptions opt;
  opt.noise_seed = mix64(config_.noise_seed + 0xC0C0ULL);
  return world_->renderer
      .render(context_camera_, T_base_context_,
              Lighting::sun(config_.context_sun_azimuth_deg, config_.context_sun_elevation_deg), opt)
      .image;
}

cv::Mat SimulatedArm::renderTool() const {
  RenderOptions opt;
  opt.colour = false;
  opt.modality = config_.tool_modality;
  opt.noise_seed = mix64(config_.noise_seed + 0x70ULL * ++tool_frames_);
  return world_->renderer
      .render(tool_camera_, T_base_tool_, Lighting::sun(config_.tool_sun_azimuth_deg, config_.tool_sun_elevation_deg),
              opt)
      .image;
}

Eigen::Vector3d SimulatedArm::surfacePoint(const Eigen::Vector2d& context_px) const {
  return rayOnSurface(context_camera_, T_base_context_, context_px);
}

Eigen::Vector2d SimulatedArm::contextToTool(const Eigen::Vector2d& context_px) const {
  const Eigen::Vector3d p_tool = T_base_tool_.inverse() * surfacePoint(context_px);
  // Behind the toolpoint camera (cannot happen over the workspace): no pixel, NaN.
  const auto px = tool_camera_.project(p_tool);
  return px ? *px : Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
}

}  // namespace planetary_perception::world

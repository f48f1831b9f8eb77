// A CPU renderer for synthetic scenes: z-buffer rasterisation of the sand heightfield and the
// object meshes, Lambertian shading under directional lights with hard cast shadows (shadow
// maps), ambient sky light, procedural textures evaluated at each visible point (fine enough for
// SIFT and AKAZE on rocks, with octaves cut at the pixel footprint), a sky above the horizon,
// exposure and sensor noise. Outputs the image, per-pixel labels, depth and object ids.
//
// Thread safety: render() may be called from several threads on one Renderer (shadow maps are
// built once per light, under a lock).
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "planetary_perception/common/camera_model.h"
#include "planetary_perception/common/result.h"
#include "planetary_perception/world/scene.h"

namespace planetary_perception::world {

struct DirectionalLight {
  double azimuth_deg = 135.0;   ///< towards the light, clockwise from north (map +y)
  double elevation_deg = 45.0;  ///< above the horizon
  double irradiance = 1.0;
  /// Unit vector from the scene towards the light, map frame.
  Eigen::Vector3d direction() const;
};

struct Lighting {
  std::vector<DirectionalLight> lights;
  double ambient = 0.12;  ///< diffuse sky light, relative to one light of irradiance 1

  static Lighting sun(double azimuth_deg, double elevation_deg);
  /// The testbed's ceiling light groups of the tube-localization paper: "all", "north", "east",
  /// "south" or "west" (a group stands 55 degrees above the horizon in its direction).
  static Result<Lighting> lab(const std::string& which);
};

enum class Modality {
  kVisible,  ///< shaded by the lights, what a camera sees
  kAlbedo,   ///< reflectance alone in another spectral mix, no shading or shadows: a stand-in for
             ///< an instrument that images material (x-ray / PIXL-like) rather than light
};

struct RenderOptions {
  bool colour = true;  ///< bgr8, else mono8
  Modality modality = Modality::kVisible;
  bool shadows = true;
  bool auto_exposure = true;  ///< scale so that the 99.5th percentile maps to 235 DN
  double exposure = 1.0;      ///< DN = exposure * 255 * radiance, when not auto
  double read_noise_dn = 1.2;
  double shot_noise = 0.03;  ///< variance of the shot noise per DN of signal
  std::uint64_t noise_seed = 0;
  /// Rays that miss the modelled terrain below the horizon meet a flat plain (depots, sites);
  /// false: they see sky, as beyond the edge of a DEM.
  bool plain_beyond_terrain = true;
};

struct RenderedImage {
  cv::Mat image;          ///< CV_8UC3 (BGR) or CV_8UC1
  cv::Mat labels;         ///< CV_8UC1, labels::kSand / kRock / kTube / kSky
  cv::Mat depth;          ///< CV_32FC1, z along the optical axis [m]; +inf on sky (REP 118)
  cv::Mat object_id;      ///< CV_32SC1: -1 sky, 0 sand, 1 + index into Scene::objects
  double exposure = 1.0;  ///< the exposure used (pass it on to render the other camera of a pair)
};

class Renderer {
 public:
  /// Keeps a reference: the scene must outlive the renderer.
  explicit Renderer(const Scene& scene);
  ~Renderer();

  /// One camera whose optical frame is at T_map_cam (z forward, x right, y down).
  RenderedImage render(const PinholeCamera& camera, const Pose& T_map_cam, const Lighting& lighting,
                       const RenderOptions& options) const;

  struct StereoPair {
    RenderedImage left, right;
  };
  /// A rectified pair with one exposure (from the left image when auto) and independent noise.
  StereoPair renderStereo(const StereoCamera& rig, const Pose& T_map_left, const Lighting& lighting,
                          const RenderOptions& options) const;

  /// Height of the top surface (sand or objects) on a grid seen from straight above: a DEM.
  /// CV_32FC1, row 0 at y_max (north up), NaN where nothing is.
  cv::Mat topSurface(double x0_m, double y0_m, double cell_m, int cols, int rows) const;

  const Scene& scene() const { return scene_; }

 private:
  struct ShadowMap;
  const ShadowMap& shadowMap(const DirectionalLight& light) const;

  const Scene& scene_;
  mutable std::mutex mutex_;
  mutable std::map<std::pair<long, long>, std::unique_ptr<ShadowMap>> shadow_maps_;
};

/// The rocks of at least min_size_m that cover at least min_fraction of a rendered image
/// (the "rocks visible per viewpoint" of the tube-localization paper's densities).
int visibleRocks(const Scene& scene, const RenderedImage& view, double min_size_m = 0.10, double min_fraction = 5e-4);

/// The optical frame of a camera at eye looking at target (z forward, x right, y down), with up
/// the world direction that appears up in the image.
Pose lookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
            const Eigen::Vector3d& up = Eigen::Vector3d::UnitZ());

}  // namespace planetary_perception::world

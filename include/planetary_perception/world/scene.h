// Synthetic planetary scenes with exact ground truth: a sand heightfield (dunes, ripples,
// craters, mounds, drifts) with rocks and a sample tube on it. The same config (seed included)
// gives the same scene, bit for bit. Frame: map {O}, x east, y north, z up, metres.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "planetary_perception/common/config.h"
#include "planetary_perception/common/result.h"
#include "planetary_perception/common/se3.h"

namespace planetary_perception::world {

/// Parameters of a scene. Presets: depot(dense), depot(sparse) (the 4 m x 6 m testbed of the
/// tube-localization paper) and site() (a 40 m x 50 m construction site for SLAM).
struct SceneConfig {
  std::uint64_t seed = 1;
  double size_x_m = 4.0;        ///< extent along east
  double size_y_m = 6.0;        ///< extent along north
  double resolution_m = 0.01;   ///< heightfield cell
  std::string ground = "sand";  ///< "sand", or "rock" for a bedrock surface (close-ups)

  // Sand relief.
  double dune_amplitude_m = 0.03;
  double dune_wavelength_m = 2.0;
  double ripple_amplitude_m = 0.003;
  double ripple_wavelength_m = 0.09;
  double ripple_direction_deg = 30.0;  ///< crest normal, clockwise from north
  double roughness_m = 0.0005;

  // Rocks of diameter >= 10 cm (landmarks) and pebbles (2 to 8 cm).
  double rocks_per_m2 = 1.2;
  double rock_min_diameter_m = 0.10;
  double rock_max_diameter_m = 0.30;
  double rock_burial_min = 0.10;  ///< fraction of a rock's height below the sand
  double rock_burial_max = 0.35;
  double pebbles_per_m2 = 4.0;
  double rock_free_radius_m = 0.12;  ///< no rock this close to the tube
  /// Extra rocks clustered about the tube (a Gaussian of this peak density and radius), as a
  /// depot sits among rocks: every viewpoint of the capture grid then sees a few.
  double cluster_rocks_per_m2 = 0.0;
  double cluster_radius_m = 0.45;

  // Large relief.
  int craters = 0;
  double crater_min_radius_m = 1.0;
  double crater_max_radius_m = 4.0;
  int mounds = 0;
  double mound_min_radius_m = 1.0;
  double mound_max_radius_m = 3.0;
  double mound_max_height_m = 0.8;

  // The sample tube (about 15 cm long, 1.5 cm in diameter), lying on the sand.
  bool tube = true;
  std::string tube_id = "0";
  std::vector<double> tube_xy_m;  ///< empty: the centre of the scene
  double tube_yaw_deg = 20.0;     ///< tube axis, counter-clockwise from east
  double tube_length_m = 0.15;
  double tube_diameter_m = 0.015;
  double tube_drift_m = 0.0;  ///< sand drift over the tube, above the local ground (>= diameter buries it)

  // Wind-blown sand piled against the lee of rocks, up to drift_height_m.
  double drift_height_m = 0.0;
  double wind_from_deg = 270.0;  ///< wind direction (from), clockwise from north

  double dust = 0.0;  ///< thin dust layer: 0 none, 1 everything takes the dust's albedo

  static SceneConfig depot(bool dense, std::uint64_t seed = 1);
  static SceneConfig site(std::uint64_t seed = 1);
  /// "depot-dense", "depot-sparse" or "site"; fails naming the choices for another name.
  static Result<SceneConfig> preset(const std::string& name, std::uint64_t seed = 1);

  /// Reads and checks every field (throws ConfigError naming the key).
  static SceneConfig fromConfig(ConfigReader& reader);
  /// The same from a YAML file, unknown keys rejected; errors name the file and the key.
  static SceneConfig fromFile(const std::string& path);
  /// YAML that fromConfig reads back into the same config.
  std::string toYaml() const;
};

/// A height map z(x, y) on a regular grid, bilinear between samples.
struct Heightfield {
  double x0_m = 0, y0_m = 0, resolution_m = 0.01;
  int nx = 0, ny = 0;
  std::vector<float> z;  ///< row-major, z[iy * nx + ix] at (x0 + ix * res, y0 + iy * res)

  float at(int ix, int iy) const { return z[static_cast<std::size_t>(iy) * nx + ix]; }
  double height(double x, double y) const;
  /// Upward unit normal from the bilinear surface's slopes.
  Eigen::Vector3d normal(double x, double y) const;
  bool contains(double x, double y) const;
  double xMax() const { return x0_m + (nx - 1) * resolution_m; }
  double yMax() const { return y0_m + (ny - 1) * resolution_m; }
};

struct Mesh {
  std::vector<Eigen::Vector3f> vertices;   ///< map frame
  std::vector<Eigen::Vector3f> normals;    ///< unit, per vertex
  std::vector<Eigen::Vector3i> triangles;  ///< counter-clockwise seen from outside
};

enum class Material : std::uint8_t { kSand, kRock, kMetal };

/// A rock or the tube.
struct SceneObject {
  std::string name;
  std::uint8_t label;  ///< labels::kRock or labels::kTube
  Material material;
  Mesh mesh;
  Pose T_map_object;       ///< object frame: textures are attached to it
  Eigen::Vector3f albedo;  ///< mean RGB reflectance
  std::uint64_t texture_seed;
  double size_m;  ///< largest extent (rock diameter, tube length)
};

struct Scene {
  SceneConfig config;
  Heightfield ground;
  std::vector<SceneObject> objects;
  std::optional<Pose> T_map_tube;  ///< tube frame: x along the axis, origin at its centre
  Eigen::AlignedBox3d bounds;

  /// Height of the top surface at (x, y): sand or any object on it.
  double groundHeight(double x, double y) const { return ground.height(x, y); }
};

Scene generateScene(const SceneConfig& config);

/// A bare terrain of the given heights (NaN no-data filled with the lowest height), no objects:
/// a digital elevation model to render views of (skyline queries). config.seed picks its textures.
Scene terrainScene(Heightfield ground, std::uint64_t seed = 1);

}  // namespace planetary_perception::world

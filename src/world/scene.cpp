#include "planetary_perception/world/scene.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "planetary_perception/common/labels.h"
#include "planetary_perception/world/noise.h"

namespace planetary_perception::world {

namespace {

constexpr double kDeg = M_PI / 180.0;

// ---- icosphere ---------------------------------------------------------------------------------

Mesh icosphere(int subdivisions) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  Mesh m;
  for (const auto& v : std::vector<Eigen::Vector3d>{{-1, t, 0},
                                                    {1, t, 0},
                                                    {-1, -t, 0},
                                                    {1, -t, 0},
                                                    {0, -1, t},
                                                    {0, 1, t},
                                                    {0, -1, -t},
                                                    {0, 1, -t},
                                                    {t, 0, -1},
                                                    {t, 0, 1},
                                                    {-t, 0, -1},
                                                    {-t, 0, 1}})
    m.vertices.push_back(v.normalized().cast<float>());
  m.triangles = {{0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                 {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                 {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<int, int>, int> midpoint;
    auto mid = [&](int a, int b) {
      auto key = std::minmax(a, b);
      auto it = midpoint.find(key);
      if (it != midpoint.end()) return it->second;
      m.vertices.push_back((m.vertices[a] + m.vertices[b]).normalized());
      return midpoint[key] = static_cast<int>(m.vertices.size()) - 1;
    };
    std::vector<Eigen::Vector3i> next;
    for (const auto& tri : m.triangles) {
      const int a = mid(tri[0], tri[1]), b = mid(tri[1], tri[2]), c = mid(tri[2], tri[0]);
      next.push_back({tri[0], a, c});
      next.push_back({tri[1], b, a});
      next.push_back({tri[2], c, b});
      next.push_back({a, b, c});
    }
    m.triangles = std::move(next);
  }
  return m;
}

void computeNormals(Mesh& m) {
  m.normals.assign(m.vertices.size(), Eigen::Vector3f::Zero());
  for (const auto& tri : m.triangles) {
    const Eigen::Vector3f n =
        (m.vertices[tri[1]] - m.vertices[tri[0]]).cross(m.vertices[tri[2]] - m.vertices[tri[0]]);  // area-weighted
    for (int k = 0; k < 3; ++k) m.normals[tri[k]] += n;
  }
  for (auto& n : m.normals) n.normalize();
}

// ---- relief ------------------------------------------------------------------------------------

struct Bump {
  Eigen::Vector2d centre;
  double radius, height;
};

double craterProfile(double rho, double radius, double depth) {
  const double r = rho / radius;
  const double bowl = r < 1.0 ? -depth * (1.0 - r * r) : 0.0;
  const double rim = 0.25 * depth * std::exp(-std::pow((r - 1.0) / 0.3, 2));
  return bowl + rim;
}

double moundProfile(double rho, double radius, double height) {
  return rho < radius ? height * 0.5 * (1.0 + std::cos(M_PI * rho / radius)) : 0.0;
}

// A drift: a smooth ridge from a to b of half-width w and height h (cosine ends).
struct Ridge {
  Eigen::Vector2d a, b;
  double half_width, height, taper;  // taper: 0 flat along the ridge, 1 falling linearly to 0 at b
};

double ridgeHeight(const Ridge& r, const Eigen::Vector2d& p) {
  const Eigen::Vector2d ab = r.b - r.a;
  const double len2 = ab.squaredNorm();
  const double s = len2 > 0 ? std::clamp((p - r.a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  const double d = (p - (r.a + s * ab)).norm();
  if (d >= r.half_width) return 0.0;
  const double across = 0.5 * (1.0 + std::cos(M_PI * d / r.half_width));
  return r.height * across * (1.0 - r.taper * s);
}

Eigen::Vector3f jitterColour(Rng& rng, const Eigen::Vector3f& base, double brightness_spread, double hue_spread) {
  const double b = rng.uniform(1.0 - brightness_spread, 1.0 + brightness_spread);
  Eigen::Vector3f c = base * static_cast<float>(b);
  for (int k = 0; k < 3; ++k) c[k] *= static_cast<float>(rng.uniform(1.0 - hue_spread, 1.0 + hue_spread));
  return c.cwiseMin(1.0f);
}

}  // namespace

// ---- Heightfield -------------------------------------------------------------------------------

bool Heightfield::contains(double x, double y) const { return x >= x0_m && y >= y0_m && x <= xMax() && y <= yMax(); }

double Heightfield::height(double x, double y) const {
  const double fx = std::clamp((x - x0_m) / resolution_m, 0.0, nx - 1.0);
  const double fy = std::clamp((y - y0_m) / resolution_m, 0.0, ny - 1.0);
  const int ix = std::min(static_cast<int>(fx), nx - 2), iy = std::min(static_cast<int>(fy), ny - 2);
  const double tx = fx - ix, ty = fy - iy;
  const double a = at(ix, iy) + tx * (at(ix + 1, iy) - at(ix, iy));
  const double b = at(ix, iy + 1) + tx * (at(ix + 1, iy + 1) - at(ix, iy + 1));
  return a + ty * (b - a);
}

Eigen::Vector3d Heightfield::normal(double x, double y) const {
  // Bilinear blend of the vertex normals (central differences): smooth across cell edges, where
  // the slopes of the flat triangles would show the grid.
  const double fx = std::clamp((x - x0_m) / resolution_m, 0.0, nx - 1.0);
  const double fy = std::clamp((y - y0_m) / resolution_m, 0.0, ny - 1.0);
  const int ix = std::min(static_cast<int>(fx), nx - 2), iy = std::min(static_cast<int>(fy), ny - 2);
  const double tx = fx - ix, ty = fy - iy;
  auto vertex_normal = [this](int i, int j) -> Eigen::Vector3d {
    const int i0 = std::max(i - 1, 0), i1 = std::min(i + 1, nx - 1), j0 = std::max(j - 1, 0),
              j1 = std::min(j + 1, ny - 1);
    const double dzdx = (at(i1, j) - at(i0, j)) / ((i1 - i0) * resolution_m);
    const double dzdy = (at(i, j1) - at(i, j0)) / ((j1 - j0) * resolution_m);
    return Eigen::Vector3d(-dzdx, -dzdy, 1.0);
  };
  const Eigen::Vector3d n = (1 - tx) * (1 - ty) * vertex_normal(ix, iy) + tx * (1 - ty) * vertex_normal(ix + 1, iy) +
                            (1 - tx) * ty * vertex_normal(ix, iy + 1) + tx * ty * vertex_normal(ix + 1, iy + 1);
  return n.normalized();
}

// ---- SceneConfig -------------------------------------------------------------------------------

SceneConfig SceneConfig::depot(bool dense, std::uint64_t seed) {
  SceneConfig c;
  c.seed = seed;
  // Tuned so that the capture grid sees 4 to 10 rocks of 10 cm or more per viewpoint (dense)
  // or 1 to 4 (sparse), as in the paper's testbed: see visible_rocks in the capture index.
  c.rocks_per_m2 = dense ? 0.35 : 0.2;
  c.cluster_rocks_per_m2 = dense ? 10.0 : 2.5;
  c.pebbles_per_m2 = dense ? 6.0 : 3.0;
  return c;
}

SceneConfig SceneConfig::site(std::uint64_t seed) {
  SceneConfig c;
  c.seed = seed;
  c.size_x_m = 40.0;
  c.size_y_m = 50.0;
  c.resolution_m = 0.05;
  c.dune_amplitude_m = 0.35;
  c.dune_wavelength_m = 15.0;
  c.ripple_amplitude_m = 0.01;
  c.ripple_wavelength_m = 0.6;
  c.roughness_m = 0.01;
  c.rocks_per_m2 = 0.12;
  c.rock_min_diameter_m = 0.15;
  c.rock_max_diameter_m = 1.2;
  c.pebbles_per_m2 = 0.6;
  c.craters = 8;
  c.mounds = 4;
  c.tube = false;
  return c;
}

Result<SceneConfig> SceneConfig::preset(const std::string& name, std::uint64_t seed) {
  if (name == "site") return Result<SceneConfig>::success(site(seed));
  if (name == "depot-dense" || name == "depot-sparse")
    return Result<SceneConfig>::success(depot(name == "depot-dense", seed));
  return Result<SceneConfig>::failure("unknown scene preset '" + name + "' (depot-dense, depot-sparse, site)");
}

SceneConfig SceneConfig::fromConfig(ConfigReader& r) {
  SceneConfig c;
  int seed = static_cast<int>(c.seed);
  r.read("seed", seed, nonNegative<int>());
  c.seed = static_cast<std::uint64_t>(seed);
  r.read("size_x_m", c.size_x_m, inRange(0.1, 10000.0));
  r.read("size_y_m", c.size_y_m, inRange(0.1, 10000.0));
  r.read("resolution_m", c.resolution_m, inRange(0.001, 10.0));
  r.read("ground", c.ground, oneOf({"sand", "rock"}));
  r.read("dune_amplitude_m", c.dune_amplitude_m, nonNegative<double>());
  r.read("dune_wavelength_m", c.dune_wavelength_m, positive<double>());
  r.read("ripple_amplitude_m", c.ripple_amplitude_m, nonNegative<double>());
  r.read("ripple_wavelength_m", c.ripple_wavelength_m, positive<double>());
  r.read("ripple_direction_deg", c.ripple_direction_deg, inRange(-360.0, 360.0));
  r.read("roughness_m", c.roughness_m, nonNegative<double>());
  r.read("rocks_per_m2", c.rocks_per_m2, inRange(0.0, 50.0));
  r.read("rock_min_diameter_m", c.rock_min_diameter_m, positive<double>());
  r.read("rock_max_diameter_m", c.rock_max_diameter_m, positive<double>());
  r.read("rock_burial_min", c.rock_burial_min, inRange(0.0, 0.95));
  r.read("rock_burial_max", c.rock_burial_max, inRange(0.0, 0.95));
  r.read("pebbles_per_m2", c.pebbles_per_m2, inRange(0.0, 200.0));
  r.read("rock_free_radius_m", c.rock_free_radius_m, nonNegative<double>());
  r.read("cluster_rocks_per_m2", c.cluster_rocks_per_m2, inRange(0.0, 100.0));
  r.read("cluster_radius_m", c.cluster_radius_m, positive<double>());
  r.read("craters", c.craters, inRange(0, 1000));
  r.read("crater_min_radius_m", c.crater_min_radius_m, positive<double>());
  r.read("crater_max_radius_m", c.crater_max_radius_m, positive<double>());
  r.read("mounds", c.mounds, inRange(0, 1000));
  r.read("mound_min_radius_m", c.mound_min_radius_m, positive<double>());
  r.read("mound_max_radius_m", c.mound_max_radius_m, positive<double>());
  r.read("mound_max_height_m", c.mound_max_height_m, nonNegative<double>());
  r.read("tube", c.tube);
  r.read("tube_id", c.tube_id, nonEmpty());
  r.read("tube_xy_m", c.tube_xy_m, finiteVector(2));
  r.read("tube_yaw_deg", c.tube_yaw_deg, inRange(-360.0, 360.0));
  r.read("tube_length_m", c.tube_length_m, inRange(0.01, 2.0));
  r.read("tube_diameter_m", c.tube_diameter_m, inRange(0.001, 0.5));
  r.read("tube_drift_m", c.tube_drift_m, inRange(0.0, 0.5));
  r.read("drift_height_m", c.drift_height_m, inRange(0.0, 0.5));
  r.read("wind_from_deg", c.wind_from_deg, inRange(-360.0, 360.0));
  r.read("dust", c.dust, inRange(0.0, 1.0));
  if (c.rock_min_diameter_m > c.rock_max_diameter_m)
    r.fail("rock_min_diameter_m", "must not exceed rock_max_diameter_m");
  if (c.rock_burial_min > c.rock_burial_max) r.fail("rock_burial_min", "must not exceed rock_burial_max");
  if (c.crater_min_radius_m > c.crater_max_radius_m)
    r.fail("crater_min_radius_m", "must not exceed crater_max_radius_m");
  if (c.mound_min_radius_m > c.mound_max_radius_m) r.fail("mound_min_radius_m", "must not exceed mound_max_radius_m");
  const double cells = (c.size_x_m / c.resolution_m + 1) * (c.size_y_m / c.resolution_m + 1);
  if (cells > 5e7)
    r.fail("resolution_m", "gives " + std::to_string(static_cast<long long>(cells)) +
                               " heightfield cells (at most 50 million): use a coarser resolution");
  if (c.tube && !c.tube_xy_m.empty() &&
      (std::abs(c.tube_xy_m[0]) > c.size_x_m / 2 || std::abs(c.tube_xy_m[1]) > c.size_y_m / 2))
    r.fail("tube_xy_m", "lies outside the scene (the scene spans +-size/2 about the origin)");
  return c;
}

SceneConfig SceneConfig::fromFile(const std::string& path) {
  ConfigReader r = ConfigReader::fromFile(path);  // its errors name the file
  try {
    SceneConfig c = fromConfig(r);
    r.finish();
    return c;
  } catch (const ConfigError& e) {
    throw ConfigError(path + ": " + e.what());
  }
}

std::string SceneConfig::toYaml() const {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::BeginMap;
  auto kv = [&out](const char* key, const auto& value) { out << YAML::Key << key << YAML::Value << value; };
  kv("seed", static_cast<long long>(seed));
  kv("size_x_m", size_x_m);
  kv("size_y_m", size_y_m);
  kv("resolution_m", resolution_m);
  kv("ground", ground);
  kv("dune_amplitude_m", dune_amplitude_m);
  kv("dune_wavelength_m", dune_wavelength_m);
  kv("ripple_amplitude_m", ripple_amplitude_m);
  kv("ripple_wavelength_m", ripple_wavelength_m);
  kv("ripple_direction_deg", ripple_direction_deg);
  kv("roughness_m", roughness_m);
  kv("rocks_per_m2", rocks_per_m2);
  kv("rock_min_diameter_m", rock_min_diameter_m);
  kv("rock_max_diameter_m", rock_max_diameter_m);
  kv("rock_burial_min", rock_burial_min);
  kv("rock_burial_max", rock_burial_max);
  kv("pebbles_per_m2", pebbles_per_m2);
  kv("rock_free_radius_m", rock_free_radius_m);
  kv("cluster_rocks_per_m2", cluster_rocks_per_m2);
  kv("cluster_radius_m", cluster_radius_m);
  kv("craters", craters);
  kv("crater_min_radius_m", crater_min_radius_m);
  kv("crater_max_radius_m", crater_max_radius_m);
  kv("mounds", mounds);
  kv("mound_min_radius_m", mound_min_radius_m);
  kv("mound_max_radius_m", mound_max_radius_m);
  kv("mound_max_height_m", mound_max_height_m);
  kv("tube", tube);
  kv("tube_id", tube_id);
  out << YAML::Key << "tube_xy_m" << YAML::Value << YAML::Flow << tube_xy_m;
  kv("tube_yaw_deg", tube_yaw_deg);
  kv("tube_length_m", tube_length_m);
  kv("tube_diameter_m", tube_diameter_m);
  kv("tube_drift_m", tube_drift_m);
  kv("drift_height_m", drift_height_m);
  kv("wind_from_deg", wind_from_deg);
  kv("dust", dust);
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

// ---- generation --------------------------------------------------------------------------------

namespace {

SceneObject makeRock(Rng& rng, const Eigen::Vector3d& base_xyz, double diameter, double burial, int subdivisions,
                     int index) {
  SceneObject rock;
  rock.name = "rock_" + std::to_string(index);
  rock.label = labels::kRock;
  rock.material = Material::kRock;
  rock.texture_seed = rng.next();
  rock.size_m = diameter;
  rock.albedo = jitterColour(rng, Eigen::Vector3f(0.30f, 0.26f, 0.23f), 0.3, 0.06);

  // A fractal-displaced sphere cut by a few fracture planes, squashed to an ellipsoid.
  const Fbm shape{0.6, 4, 0.5, 2.0, rng.next()};
  std::vector<std::pair<Eigen::Vector3d, double>> cuts;
  const int n_cuts = rng.uniformInt(2, 6);
  for (int k = 0; k < n_cuts; ++k) {
    Eigen::Vector3d n(rng.normal(), rng.normal(), rng.normal() * 0.5 + 0.3);
    cuts.emplace_back(n.normalized(), rng.uniform(0.6, 0.9));
  }
  const double a = diameter / 2, b = a * rng.uniform(0.6, 1.0), c = a * rng.uniform(0.45, 0.8);
  const double yaw = rng.uniform(0, 2 * M_PI);
  rock.mesh = icosphere(subdivisions);
  for (auto& v : rock.mesh.vertices) {
    const Eigen::Vector3d dir = v.cast<double>();
    double r = 1.0 + 0.22 * shape(dir);
    for (const auto& [n, offset] : cuts) {
      const double along = dir.dot(n);
      if (along > 1e-6) r = std::min(r, offset / along);
    }
    v = (dir * r).cast<float>();
    v = Eigen::Vector3f(static_cast<float>(v.x() * a), static_cast<float>(v.y() * b), static_cast<float>(v.z() * c));
  }
  // Sink: `burial` of the rock's height below the sand, measured from its lowest point.
  float zmin = 1e9f, zmax = -1e9f;
  for (const auto& v : rock.mesh.vertices) zmin = std::min(zmin, v.z()), zmax = std::max(zmax, v.z());
  const double z_offset = base_xyz.z() - zmin - burial * (zmax - zmin);
  rock.T_map_object = makePose(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix(),
                               Eigen::Vector3d(base_xyz.x(), base_xyz.y(), z_offset));
  for (auto& v : rock.mesh.vertices) v = (rock.T_map_object * v.cast<double>()).cast<float>();
  computeNormals(rock.mesh);
  return rock;
}

SceneObject makeTube(const SceneConfig& cfg, const Pose& T_map_tube) {
  SceneObject tube;
  tube.name = "tube_" + cfg.tube_id;
  tube.label = labels::kTube;
  tube.material = Material::kMetal;
  tube.texture_seed = 0;
  tube.size_m = cfg.tube_length_m;
  tube.albedo = Eigen::Vector3f(0.72f, 0.72f, 0.74f);
  tube.T_map_object = T_map_tube;
  const int segments = 48;
  const double r = cfg.tube_diameter_m / 2, h = cfg.tube_length_m / 2;
  Mesh& m = tube.mesh;
  // Side vertices with radial normals, then the two caps with axial normals.
  for (int end = 0; end < 2; ++end)
    for (int k = 0; k < segments; ++k) {
      const double a = 2 * M_PI * k / segments;
      m.vertices.emplace_back(static_cast<float>(end ? h : -h), static_cast<float>(r * std::cos(a)),
                              static_cast<float>(r * std::sin(a)));
      m.normals.emplace_back(0.0f, static_cast<float>(std::cos(a)), static_cast<float>(std::sin(a)));
    }
  for (int k = 0; k < segments; ++k) {
    const int k1 = (k + 1) % segments;
    m.triangles.push_back({k, segments + k1, segments + k});
    m.triangles.push_back({k, k1, segments + k1});
  }
  for (int end = 0; end < 2; ++end) {
    const int centre = static_cast<int>(m.vertices.size());
    const float x = static_cast<float>(end ? h : -h), nx = end ? 1.0f : -1.0f;
    m.vertices.emplace_back(x, 0.0f, 0.0f);
    m.normals.emplace_back(nx, 0.0f, 0.0f);
    const int first = static_cast<int>(m.vertices.size());
    for (int k = 0; k < segments; ++k) {
      const double a = 2 * M_PI * k / segments;
      m.vertices.emplace_back(x, static_cast<float>(r * std::cos(a)), static_cast<float>(r * std::sin(a)));
      m.normals.emplace_back(nx, 0.0f, 0.0f);
    }
    for (int k = 0; k < segments; ++k) {
      const int a = first + k, b = first + (k + 1) % segments;
      if (end)
        m.triangles.push_back({centre, a, b});
      else
        m.triangles.push_back({centre, b, a});
    }
  }
  for (std::size_t i = 0; i < m.vertices.size(); ++i) {
    m.vertices[i] = (T_map_tube * m.vertices[i].cast<double>()).cast<float>();
    m.normals[i] = (T_map_tube.linear() * m.normals[i].cast<double>()).cast<float>();
  }
  return tube;
}

}  // namespace

Scene generateScene(const SceneConfig& cfg) {
  Scene scene;
  scene.config = cfg;
  Rng rng(mix64(cfg.seed ^ 0x5eedULL));
  Heightfield& g = scene.ground;
  g.resolution_m = cfg.resolution_m;
  g.nx = static_cast<int>(std::lround(cfg.size_x_m / cfg.resolution_m)) + 1;
  g.ny = static_cast<int>(std::lround(cfg.size_y_m / cfg.resolution_m)) + 1;
  g.x0_m = -0.5 * (g.nx - 1) * cfg.resolution_m;
  g.y0_m = -0.5 * (g.ny - 1) * cfg.resolution_m;
  g.z.assign(static_cast<std::size_t>(g.nx) * g.ny, 0.0f);

  // Sand relief: dunes, asymmetric ripples whose phase wanders, fine roughness.
  const Fbm dunes{cfg.dune_wavelength_m, 3, 0.45, 2.0, rng.next()};
  const Fbm wander{cfg.ripple_wavelength_m * 6, 2, 0.5, 2.0, rng.next()};
  // Roughness finer than the grid would alias into cell-sized bumps.
  const Fbm rough{std::max(0.04, 4 * cfg.resolution_m), 3, 0.5, 2.0, rng.next()};
  const Eigen::Vector2d ripple_dir(std::sin(cfg.ripple_direction_deg * kDeg),
                                   std::cos(cfg.ripple_direction_deg * kDeg));
  std::vector<Bump> craters, mounds;
  for (int k = 0; k < cfg.craters; ++k)
    craters.push_back({{rng.uniform(g.x0_m, g.xMax()), rng.uniform(g.y0_m, g.yMax())},
                       rng.uniform(cfg.crater_min_radius_m, cfg.crater_max_radius_m),
                       0.0});
  for (auto& c : craters) c.height = c.radius * rng.uniform(0.12, 0.2);  // depth/diameter of fresh craters
  for (int k = 0; k < cfg.mounds; ++k)
    mounds.push_back({{rng.uniform(g.x0_m, g.xMax()), rng.uniform(g.y0_m, g.yMax())},
                      rng.uniform(cfg.mound_min_radius_m, cfg.mound_max_radius_m),
                      rng.uniform(0.3, 1.0) * cfg.mound_max_height_m});
  for (int iy = 0; iy < g.ny; ++iy)
    for (int ix = 0; ix < g.nx; ++ix) {
      const double x = g.x0_m + ix * g.resolution_m, y = g.y0_m + iy * g.resolution_m;
      const double phase =
          2 * M_PI * (ripple_dir.dot(Eigen::Vector2d(x, y)) / cfg.ripple_wavelength_m) + 2.5 * wander(x, y);
      const double ripple = std::sin(phase) + 0.25 * std::sin(2 * phase);  // steeper lee side
      double z =
          cfg.dune_amplitude_m * dunes(x, y) + 0.8 * cfg.ripple_amplitude_m * ripple + cfg.roughness_m * rough(x, y);
      for (const auto& c : craters) z += craterProfile((Eigen::Vector2d(x, y) - c.centre).norm(), c.radius, c.height);
      for (const auto& m : mounds) z += moundProfile((Eigen::Vector2d(x, y) - m.centre).norm(), m.radius, m.height);
      g.z[static_cast<std::size_t>(iy) * g.nx + ix] = static_cast<float>(z);
    }

  // The tube rests on the sand between its two ends.
  Eigen::Vector2d tube_xy = Eigen::Vector2d::Zero();
  if (cfg.tube_xy_m.size() == 2) tube_xy = Eigen::Vector2d(cfg.tube_xy_m[0], cfg.tube_xy_m[1]);
  const Eigen::Vector2d axis(std::cos(cfg.tube_yaw_deg * kDeg), std::sin(cfg.tube_yaw_deg * kDeg));
  if (cfg.tube) {
    const double r = cfg.tube_diameter_m / 2;
    const Eigen::Vector2d e1 = tube_xy - axis * cfg.tube_length_m / 2, e2 = tube_xy + axis * cfg.tube_length_m / 2;
    const Eigen::Vector3d p1(e1.x(), e1.y(), g.height(e1.x(), e1.y()) + 0.8 * r);
    const Eigen::Vector3d p2(e2.x(), e2.y(), g.height(e2.x(), e2.y()) + 0.8 * r);
    const Eigen::Vector3d x_axis = (p2 - p1).normalized();
    const Eigen::Vector3d y_axis = Eigen::Vector3d::UnitZ().cross(x_axis).normalized();
    Eigen::Matrix3d R;
    R << x_axis, y_axis, x_axis.cross(y_axis);
    scene.T_map_tube = makePose(R, 0.5 * (p1 + p2));
  }

  // Rocks (diameter >= rock_min_diameter_m) and pebbles, not overlapping, none on the tube.
  struct Placed {
    Eigen::Vector2d xy;
    double diameter;
  };
  std::vector<Placed> placed;
  const double area = cfg.size_x_m * cfg.size_y_m;
  // cluster_sigma > 0: positions Gaussian about the tube, else uniform over the scene.
  auto place = [&](int count, double dmin, double dmax, double exponent, int subdivisions, double cluster_sigma) {
    for (int i = 0; i < count; ++i) {
      for (int attempt = 0; attempt < 30; ++attempt) {
        // More small rocks than large ones: d = dmin * (dmax / dmin)^(u^exponent).
        const double d = dmin * std::pow(dmax / dmin, std::pow(rng.uniform(), exponent));
        Eigen::Vector2d xy(rng.uniform(g.x0_m + d, g.xMax() - d), rng.uniform(g.y0_m + d, g.yMax() - d));
        if (cluster_sigma > 0) {
          xy = tube_xy + cluster_sigma * Eigen::Vector2d(rng.normal(), rng.normal());
          if (!g.contains(xy.x() - d, xy.y() - d) || !g.contains(xy.x() + d, xy.y() + d)) continue;
        }
        bool free = !cfg.tube || (xy - tube_xy).norm() > cfg.rock_free_radius_m + d / 2;
        for (const auto& p : placed) free = free && (xy - p.xy).norm() > 0.55 * (d + p.diameter);
        if (!free) continue;
        placed.push_back({xy, d});
        const double burial = rng.uniform(cfg.rock_burial_min, cfg.rock_burial_max);
        scene.objects.push_back(makeRock(rng, Eigen::Vector3d(xy.x(), xy.y(), g.height(xy.x(), xy.y())), d, burial,
                                         subdivisions, static_cast<int>(scene.objects.size())));
        break;
      }
    }
  };
  const int rock_subdivisions = cfg.resolution_m > 0.02 ? 3 : 4;
  if (cfg.tube && cfg.cluster_rocks_per_m2 > 0) {
    const double sigma = cfg.cluster_radius_m;
    place(static_cast<int>(std::lround(cfg.cluster_rocks_per_m2 * 2 * M_PI * sigma * sigma)), cfg.rock_min_diameter_m,
          cfg.rock_max_diameter_m, 2.0, rock_subdivisions, sigma);
  }
  place(static_cast<int>(std::lround(cfg.rocks_per_m2 * area)), cfg.rock_min_diameter_m, cfg.rock_max_diameter_m, 2.0,
        rock_subdivisions, 0.0);
  place(static_cast<int>(std::lround(cfg.pebbles_per_m2 * area)), 0.02, std::min(0.08, cfg.rock_min_diameter_m), 1.0, 2,
        0.0);

  // Drifts, deposited after the rocks and the tube: sand piled on the windward side of rocks with a
  // tail in their lee, and a drift along the tube.
  std::vector<Ridge> ridges;
  const Eigen::Vector2d wind_to(-std::sin(cfg.wind_from_deg * kDeg), -std::cos(cfg.wind_from_deg * kDeg));
  if (cfg.drift_height_m > 0)
    for (const auto& p : placed) {
      if (p.diameter < 0.1) continue;
      const double h = cfg.drift_height_m * std::min(1.0, p.diameter / 0.3);
      ridges.push_back(
          {p.xy - wind_to * 0.45 * p.diameter, p.xy - wind_to * 0.75 * p.diameter, 0.45 * p.diameter, h, 0.6});
      ridges.push_back(
          {p.xy + wind_to * 0.3 * p.diameter, p.xy + wind_to * 2.5 * p.diameter, 0.3 * p.diameter, 0.8 * h, 1.0});
    }
  if (cfg.tube && cfg.tube_drift_m > 0) {
    const double half = cfg.tube_length_m / 2 + 0.02;
    ridges.push_back({tube_xy - axis * half, tube_xy + axis * half, cfg.tube_diameter_m * 3.0, cfg.tube_drift_m, 0.0});
  }
  for (const Ridge& ridge : ridges) {
    const double reach = ridge.half_width + 0.01;
    const Eigen::Vector2d lo = ridge.a.cwiseMin(ridge.b).array() - reach,
                          hi = ridge.a.cwiseMax(ridge.b).array() + reach;
    const int ix0 = std::max(0, static_cast<int>((lo.x() - g.x0_m) / g.resolution_m));
    const int ix1 = std::min(g.nx - 1, static_cast<int>((hi.x() - g.x0_m) / g.resolution_m) + 1);
    const int iy0 = std::max(0, static_cast<int>((lo.y() - g.y0_m) / g.resolution_m));
    const int iy1 = std::min(g.ny - 1, static_cast<int>((hi.y() - g.y0_m) / g.resolution_m) + 1);
    for (int iy = iy0; iy <= iy1; ++iy)
      for (int ix = ix0; ix <= ix1; ++ix) {
        const Eigen::Vector2d p(g.x0_m + ix * g.resolution_m, g.y0_m + iy * g.resolution_m);
        float& z = g.z[static_cast<std::size_t>(iy) * g.nx + ix];
        z += static_cast<float>(ridgeHeight(ridge, p));
      }
  }
  if (scene.T_map_tube) scene.objects.push_back(makeTube(cfg, *scene.T_map_tube));

  float zmin = *std::min_element(g.z.begin(), g.z.end()), zmax = *std::max_element(g.z.begin(), g.z.end());
  scene.bounds = Eigen::AlignedBox3d(Eigen::Vector3d(g.x0_m, g.y0_m, zmin), Eigen::Vector3d(g.xMax(), g.yMax(), zmax));
  for (const auto& o : scene.objects)
    for (const auto& v : o.mesh.vertices) scene.bounds.extend(v.cast<double>());
  return scene;
}

Scene terrainScene(Heightfield ground, std::uint64_t seed) {
  Scene scene;
  scene.config.seed = seed;
  scene.config.tube = false;
  scene.config.size_x_m = ground.xMax() - ground.x0_m;
  scene.config.size_y_m = ground.yMax() - ground.y0_m;
  scene.config.resolution_m = ground.resolution_m;
  float zmin = std::numeric_limits<float>::infinity(), zmax = -zmin;
  for (float z : ground.z)
    if (std::isfinite(z)) zmin = std::min(zmin, z), zmax = std::max(zmax, z);
  if (!std::isfinite(zmin)) zmin = zmax = 0.0f;
  for (float& z : ground.z)
    if (!std::isfinite(z)) z = zmin;
  scene.ground = std::move(ground);
  const Heightfield& g = scene.ground;
  scene.bounds = Eigen::AlignedBox3d(Eigen::Vector3d(g.x0_m, g.y0_m, zmin), Eigen::Vector3d(g.xMax(), g.yMax(), zmax));
  return scene;
}

}  // namespace planetary_perception::world

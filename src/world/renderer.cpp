#include "planetary_perception/world/renderer.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "planetary_perception/common/labels.h"
#include "planetary_perception/world/noise.h"

namespace planetary_perception::world {

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr float kEmpty = -std::numeric_limits<float>::infinity();

const Eigen::Vector3f kSandAlbedo(0.55f, 0.39f, 0.27f);
const Eigen::Vector3f kDustAlbedo(0.62f, 0.47f, 0.36f);
const Eigen::Vector3f kRockGroundAlbedo(0.36f, 0.30f, 0.26f);
const Eigen::Vector3f kSkyHorizon(0.62f, 0.50f, 0.40f);
const Eigen::Vector3f kSkyZenith(0.30f, 0.26f, 0.25f);

// A z-buffer with, per pixel, the nearest surface's key (larger = nearer, linear in screen space:
// 1/z for a perspective camera, the height towards the viewer for an orthographic one), its object
// (0 = ground, 1 + index of Scene::objects) and its triangle.
struct Raster {
  int w = 0, h = 0;
  std::vector<float> key;
  std::vector<std::int32_t> object, triangle;

  Raster(int width, int height, bool ids) : w(width), h(height), key(static_cast<std::size_t>(width) * height, kEmpty) {
    if (ids) {
      object.assign(key.size(), -1);
      triangle.assign(key.size(), -1);
    }
  }

  // Pixel centres are at integer coordinates.
  void triangleFill(const Eigen::Vector2f s[3], const float k[3], std::int32_t obj, std::int32_t tri) {
    const float area = (s[1].x() - s[0].x()) * (s[2].y() - s[0].y()) - (s[1].y() - s[0].y()) * (s[2].x() - s[0].x());
    if (!(std::abs(area) > 1e-12f)) return;
    const int x0 = std::max(0, static_cast<int>(std::ceil(std::min({s[0].x(), s[1].x(), s[2].x()}))));
    const int x1 = std::min(w - 1, static_cast<int>(std::floor(std::max({s[0].x(), s[1].x(), s[2].x()}))));
    const int y0 = std::max(0, static_cast<int>(std::ceil(std::min({s[0].y(), s[1].y(), s[2].y()}))));
    const int y1 = std::min(h - 1, static_cast<int>(std::floor(std::max({s[0].y(), s[1].y(), s[2].y()}))));
    if (x0 > x1 || y0 > y1) return;
    const float inv = 1.0f / area;
    // Barycentric weight of vertex i: edge function of the opposite edge, over the area.
    auto edge = [&](int a, int b, float px, float py) {
      return ((s[b].x() - s[a].x()) * (py - s[a].y()) - (s[b].y() - s[a].y()) * (px - s[a].x())) * inv;
    };
    const float dw0 = -(s[2].y() - s[1].y()) * inv, dw1 = -(s[0].y() - s[2].y()) * inv,
                dw2 = -(s[1].y() - s[0].y()) * inv;
    for (int y = y0; y <= y1; ++y) {
      float w0 = edge(1, 2, static_cast<float>(x0), static_cast<float>(y));
      float w1 = edge(2, 0, static_cast<float>(x0), static_cast<float>(y));
      float w2 = edge(0, 1, static_cast<float>(x0), static_cast<float>(y));
      std::size_t i = static_cast<std::size_t>(y) * w + x0;
      for (int x = x0; x <= x1; ++x, ++i, w0 += dw0, w1 += dw1, w2 += dw2) {
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        const float kk = w0 * k[0] + w1 * k[1] + w2 * k[2];
        if (kk <= key[i]) continue;
        key[i] = kk;
        if (!object.empty()) {
          object[i] = obj;
          triangle[i] = tri;
        }
      }
    }
  }
};

// Calls f(a, b, c, tri) for each triangle of the scene's ground and objects, with obj ids.
template <typename F>
void forEachTriangle(const Scene& scene, const std::vector<Eigen::Vector3f>& ground_vertices,
                     const std::vector<std::vector<Eigen::Vector3f>>& object_vertices, F&& f) {
  const Heightfield& g = scene.ground;
  for (int iy = 0; iy + 1 < g.ny; ++iy)
    for (int ix = 0; ix + 1 < g.nx; ++ix) {
      const std::size_t a = static_cast<std::size_t>(iy) * g.nx + ix, b = a + 1, c = a + g.nx + 1, d = a + g.nx;
      const std::int32_t cell = static_cast<std::int32_t>(iy * (g.nx - 1) + ix);
      f(ground_vertices[a], ground_vertices[b], ground_vertices[c], 0, 2 * cell);
      f(ground_vertices[a], ground_vertices[c], ground_vertices[d], 0, 2 * cell + 1);
    }
  for (std::size_t o = 0; o < scene.objects.size(); ++o) {
    const auto& tris = scene.objects[o].mesh.triangles;
    const auto& v = object_vertices[o];
    for (std::size_t t = 0; t < tris.size(); ++t)
      f(v[tris[t][0]], v[tris[t][1]], v[tris[t][2]], static_cast<std::int32_t>(o + 1), static_cast<std::int32_t>(t));
  }
}

// An orthographic view along -w_axis: screen x along u_axis, y along v_axis, key = w.
Raster orthoRaster(const Scene& scene, const Eigen::Matrix3d& axes_rows, const Eigen::Vector2d& origin_uv, double texel,
                   int cols, int rows) {
  const Eigen::Matrix3f A = axes_rows.cast<float>();
  auto project = [&](const Eigen::Vector3f& p) {
    const Eigen::Vector3f q = A * p;
    return Eigen::Vector3f(static_cast<float>((q.x() - origin_uv.x()) / texel),
                           static_cast<float>((q.y() - origin_uv.y()) / texel), q.z());
  };
  std::vector<Eigen::Vector3f> gv;
  const Heightfield& g = scene.ground;
  gv.reserve(g.z.size());
  for (int iy = 0; iy < g.ny; ++iy)
    for (int ix = 0; ix < g.nx; ++ix)
      gv.push_back(project(Eigen::Vector3f(static_cast<float>(g.x0_m + ix * g.resolution_m),
                                           static_cast<float>(g.y0_m + iy * g.resolution_m), g.at(ix, iy))));
  std::vector<std::vector<Eigen::Vector3f>> ov;
  for (const auto& o : scene.objects) {
    ov.emplace_back();
    for (const auto& v : o.mesh.vertices) ov.back().push_back(project(v));
  }
  Raster r(cols, rows, false);
  forEachTriangle(scene, gv, ov,
                  [&](const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c, std::int32_t obj,
                      std::int32_t tri) {
                    const Eigen::Vector2f s[3] = {a.head<2>(), b.head<2>(), c.head<2>()};
                    const float k[3] = {a.z(), b.z(), c.z()};
                    r.triangleFill(s, k, obj, tri);
                  });
  return r;
}

// Rock texture at q (object frame, metres): fractal albedo with light and dark mineral grains a
// few millimetres across, and a bumped normal (n, map frame, updated). Octaves finer than the
// pixel footprint fade out.
Eigen::Vector3f rockSurface(const Eigen::Vector3d& q_object, const Eigen::Matrix3d& R_map_object, double footprint,
                            std::uint64_t s, const Eigen::Vector3f& base, Eigen::Vector3d& n) {
  // Noise on a rotated lattice, so that no pattern lines up with the axes of the object.
  static const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3d q = R * q_object;
  Eigen::Vector3d grad;
  Fbm{0.04, 5, 0.5, 2.0, s + 1}(q, 2 * footprint, &grad);
  const Eigen::Vector3d g_map = R_map_object * (R.transpose() * grad);
  n = (n - 0.008 * (g_map - g_map.dot(n) * n)).normalized();
  double tone = 0.62 + 0.55 * Fbm{0.08, 7, 0.6, 2.0, s + 2}(q, footprint);
  if (footprint < 0.004) {
    const Eigen::Vector3d w = q / 0.003;
    const double grain =
        valueNoise3(w + 0.8 * Eigen::Vector3d(valueNoise3(w * 0.5, s + 4), valueNoise3(w * 0.5, s + 5), 0.0), s + 3);
    const double fade = std::clamp(0.004 / footprint - 1.0, 0.0, 1.0);
    if (grain > 0.55) tone += fade * 0.45 * (grain - 0.55) / 0.45;
    if (grain < -0.6) tone -= fade * 0.35 * (-0.6 - grain) / 0.4;
  }
  return base * static_cast<float>(std::clamp(tone, 0.15, 1.8));
}

// Approximately standard normal noise from one hash: the sum of four 16-bit uniforms (Irwin-Hall),
// rescaled. Sensor noise needs no exact tails, and one hash per sample is 3 to 4 times cheaper
// than Box-Muller on two.
inline double gaussianAt(std::uint64_t seed, std::uint64_t index) {
  const std::uint64_t h = mix64(index * 0x9E3779B97F4A7C15ULL ^ seed);
  const double sum = static_cast<double>((h & 0xffff) + ((h >> 16) & 0xffff) + ((h >> 32) & 0xffff) + (h >> 48));
  // Mean 4 * 32767.5, variance 4 * (65536^2 - 1) / 12.
  return (sum - 131070.0) / 37837.2;
}

}  // namespace

// ---- lights ------------------------------------------------------------------------------------

Eigen::Vector3d DirectionalLight::direction() const {
  const double az = azimuth_deg * kDeg, el = elevation_deg * kDeg;
  return Eigen::Vector3d(std::sin(az) * std::cos(el), std::cos(az) * std::cos(el), std::sin(el));
}

Lighting Lighting::sun(double azimuth_deg, double elevation_deg) {
  Lighting l;
  l.lights.push_back({azimuth_deg, elevation_deg, 1.0});
  return l;
}

Result<Lighting> Lighting::lab(const std::string& which) {
  const std::map<std::string, double> azimuth{{"north", 0.0}, {"east", 90.0}, {"south", 180.0}, {"west", 270.0}};
  Lighting l;
  l.ambient = 0.08;
  if (which == "all") {
    for (const auto& [name, az] : azimuth) l.lights.push_back({az, 55.0, 0.5});
  } else if (azimuth.count(which)) {
    l.lights.push_back({azimuth.at(which), 55.0, 1.0});
  } else {
    return Result<Lighting>::failure("unknown lab lighting '" + which + "' (all, north, east, south, west)");
  }
  return Result<Lighting>::success(l);
}

int visibleRocks(const Scene& scene, const RenderedImage& view, double min_size_m, double min_fraction) {
  std::vector<int> pixels(scene.objects.size() + 1, 0);
  for (auto it = view.object_id.begin<std::int32_t>(); it != view.object_id.end<std::int32_t>(); ++it)
    if (*it > 0) ++pixels[*it];
  const double min_pixels = min_fraction * view.object_id.total();
  int count = 0;
  for (std::size_t o = 0; o < scene.objects.size(); ++o) {
    const SceneObject& obj = scene.objects[o];
    if (obj.material == Material::kRock && obj.size_m >= min_size_m && pixels[o + 1] >= min_pixels) ++count;
  }
  return count;
}

Pose lookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up) {
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d x = z.cross(up);
  if (x.norm() < 1e-9) x = z.unitOrthogonal();
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R;
  R << x, y, z;
  return makePose(R, eye);
}

// ---- shadow maps -------------------------------------------------------------------------------

struct Renderer::ShadowMap {
  Eigen::Matrix3d axes;  // rows: u, v, w (towards the light)
  Eigen::Vector2d origin;
  double texel;
  Raster raster{0, 0, false};

  // 1 when p is lit, 0 in shadow.
  float visibility(const Eigen::Vector3d& p, double cos_incidence) const {
    const Eigen::Vector3d q = axes * p;
    const int x = static_cast<int>(std::lround((q.x() - origin.x()) / texel));
    const int y = static_cast<int>(std::lround((q.y() - origin.y()) / texel));
    if (x < 0 || y < 0 || x >= raster.w || y >= raster.h) return 1.0f;
    const double bias = texel * (1.5 + 2.0 / std::max(cos_incidence, 0.15));
    return q.z() + bias >= raster.key[static_cast<std::size_t>(y) * raster.w + x] ? 1.0f : 0.0f;
  }
};

Renderer::Renderer(const Scene& scene) : scene_(scene) {}
Renderer::~Renderer() = default;

const Renderer::ShadowMap& Renderer::shadowMap(const DirectionalLight& light) const {
  const std::pair<long, long> key{std::lround(light.azimuth_deg * 1000), std::lround(light.elevation_deg * 1000)};
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = shadow_maps_.find(key);
  if (it != shadow_maps_.end()) return *it->second;
  auto map = std::make_unique<ShadowMap>();
  const Eigen::Vector3d w = light.direction();
  const Eigen::Vector3d u = w.unitOrthogonal(), v = w.cross(u);
  map->axes << u.transpose(), v.transpose(), w.transpose();
  Eigen::AlignedBox2d box;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d corner = scene_.bounds.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c));
    box.extend((map->axes * corner).head<2>());
  }
  // At most 4096 x 4096 texels (1.8 mm on a depot), and no finer than 0.5 mm (close-ups).
  map->texel = std::max({box.sizes().maxCoeff() / 4096.0, 0.0005});
  map->origin = box.min();
  const int cols = static_cast<int>(std::ceil(box.sizes().x() / map->texel)) + 1;
  const int rows = static_cast<int>(std::ceil(box.sizes().y() / map->texel)) + 1;
  map->raster = orthoRaster(scene_, map->axes, map->origin, map->texel, cols, rows);
  return *(shadow_maps_[key] = std::move(map));
}

// ---- rendering ---------------------------------------------------------------------------------

RenderedImage Renderer::render(const PinholeCamera& cam, const Pose& T_map_cam, const Lighting& lighting,
                               const RenderOptions& opt) const {
  const int W = cam.width(), H = cam.height();
  const float fx = static_cast<float>(cam.fx()), fy = static_cast<float>(cam.fy());
  const float cx = static_cast<float>(cam.cx()), cy = static_cast<float>(cam.cy());
  const Pose T_cam_map = T_map_cam.inverse();
  const Eigen::Matrix3f R_cm = T_cam_map.linear().cast<float>();
  const Eigen::Vector3f t_cm = T_cam_map.translation().cast<float>();
  constexpr float kNear = 0.02f;

  // Camera-space vertices.
  const Heightfield& g = scene_.ground;
  std::vector<Eigen::Vector3f> gv;
  gv.reserve(g.z.size());
  for (int iy = 0; iy < g.ny; ++iy)
    for (int ix = 0; ix < g.nx; ++ix)
      gv.push_back(R_cm * Eigen::Vector3f(static_cast<float>(g.x0_m + ix * g.resolution_m),
                                          static_cast<float>(g.y0_m + iy * g.resolution_m), g.at(ix, iy)) +
                   t_cm);
  std::vector<std::vector<Eigen::Vector3f>> ov;
  for (const auto& o : scene_.objects) {
    ov.emplace_back();
    ov.back().reserve(o.mesh.vertices.size());
    for (const auto& v : o.mesh.vertices) ov.back().push_back(R_cm * v + t_cm);
  }

  Raster r(W, H, true);
  auto emit = [&](const Eigen::Vector3f* p, int n, std::int32_t obj, std::int32_t tri) {
    Eigen::Vector2f s[4];
    float k[4];
    for (int i = 0; i < n; ++i) {
      k[i] = 1.0f / p[i].z();
      s[i] = Eigen::Vector2f(fx * p[i].x() * k[i] + cx, fy * p[i].y() * k[i] + cy);
    }
    for (int i = 1; i + 1 < n; ++i) {
      const Eigen::Vector2f ss[3] = {s[0], s[i], s[i + 1]};
      const float kk[3] = {k[0], k[i], k[i + 1]};
      r.triangleFill(ss, kk, obj, tri);
    }
  };
  forEachTriangle(scene_, gv, ov,
                  [&](const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c, std::int32_t obj,
                      std::int32_t tri) {
                    if (a.z() < kNear && b.z() < kNear && c.z() < kNear) return;
                    if ((b - a).cross(c - a).dot(a) >= 0) return;  // facing away from the camera
                    const Eigen::Vector3f in[3] = {a, b, c};
                    if (a.z() >= kNear && b.z() >= kNear && c.z() >= kNear) return emit(in, 3, obj, tri);
                    // Clip against the near plane (Sutherland-Hodgman, one plane): at most 4 vertices.
                    Eigen::Vector3f out[4];
                    int n = 0;
                    for (int i = 0; i < 3; ++i) {
                      const Eigen::Vector3f& p = in[i];
                      const Eigen::Vector3f& q = in[(i + 1) % 3];
                      if (p.z() >= kNear) out[n++] = p;
                      if ((p.z() >= kNear) != (q.z() >= kNear))
                        out[n++] = p + (q - p) * ((kNear - p.z()) / (q.z() - p.z()));
                    }
                    emit(out, n, obj, tri);
                  });

  // Shading.
  std::vector<const ShadowMap*> shadows;
  std::vector<Eigen::Vector3d> light_dirs;
  for (const auto& l : lighting.lights) {
    light_dirs.push_back(l.direction());
    shadows.push_back(opt.shadows && opt.modality == Modality::kVisible ? &shadowMap(l) : nullptr);
  }
  std::vector<Pose> T_object_map;
  for (const auto& o : scene_.objects) T_object_map.push_back(o.T_map_object.inverse());
  const std::uint64_t seed = scene_.config.seed;
  const Fbm sand_large{0.35, 3, 0.5, 2.0, mix64(seed + 11)};
  const Fbm sand_fine{0.012, 3, 0.55, 2.0, mix64(seed + 12)};
  const Fbm sand_bump{0.006, 2, 0.5, 2.0, mix64(seed + 13)};
  const double plane_z = 0.5 * (scene_.bounds.min().z() + scene_.bounds.max().z());
  const double dust = scene_.config.dust;
  const bool rock_ground = scene_.config.ground == "rock";
  const Eigen::Matrix3d R_mc = T_map_cam.linear();
  const Eigen::Vector3d eye = T_map_cam.translation();

  RenderedImage out;
  out.labels = cv::Mat(H, W, CV_8UC1, cv::Scalar(labels::kSky));
  out.depth = cv::Mat(H, W, CV_32FC1, cv::Scalar(std::numeric_limits<float>::infinity()));
  out.object_id = cv::Mat(H, W, CV_32SC1, cv::Scalar(-1));
  std::vector<Eigen::Vector3f> radiance(static_cast<std::size_t>(W) * H);

  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * W + x;
      const Eigen::Vector3d ray_cam((x - cx) / fx, (y - cy) / fy, 1.0);
      const Eigen::Vector3d ray = R_mc * ray_cam;
      int obj = r.object[i];
      double z;
      Eigen::Vector3d p;
      if (obj >= 0) {
        z = 1.0 / r.key[i];
        p = eye + ray * z;
      } else if (opt.plain_beyond_terrain && ray.z() < -1e-9 && (plane_z - eye.z()) / ray.z() > 0) {
        // Beyond the modelled terrain: a flat plain of sand to the horizon.
        z = (plane_z - eye.z()) / ray.z();
        p = eye + ray * z;
        obj = 0;
      } else {
        const double t = std::clamp(ray.normalized().z(), 0.0, 1.0);
        radiance[i] = kSkyHorizon + static_cast<float>(std::sqrt(t)) * (kSkyZenith - kSkyHorizon);
        if (opt.modality == Modality::kAlbedo) radiance[i].setZero();
        continue;
      }
      out.depth.at<float>(y, x) = static_cast<float>(z);
      out.object_id.at<std::int32_t>(y, x) = obj;
      const double footprint = 2.5 * z / fx;  // shortest wavelength a pixel can show [m]

      Eigen::Vector3d n;
      Eigen::Vector3f albedo;
      double specular = 0.0;
      if (obj == 0 && rock_ground) {
        out.labels.at<std::uint8_t>(y, x) = labels::kRock;
        n = g.contains(p.x(), p.y()) ? g.normal(p.x(), p.y()) : Eigen::Vector3d::UnitZ();
        albedo = rockSurface(p, Eigen::Matrix3d::Identity(), footprint, mix64(seed + 14), kRockGroundAlbedo, n);
      } else if (obj == 0) {
        out.labels.at<std::uint8_t>(y, x) = labels::kSand;
        n = g.contains(p.x(), p.y()) ? g.normal(p.x(), p.y()) : Eigen::Vector3d::UnitZ();
        Eigen::Vector2d grad;
        sand_bump(p.x(), p.y(), footprint, &grad);
        n = (n - 0.0006 * Eigen::Vector3d(grad.x(), grad.y(), 0.0)).normalized();
        const double tone = 1.0 + 0.10 * sand_large(p.x(), p.y()) + 0.07 * sand_fine(p.x(), p.y(), footprint);
        albedo = kSandAlbedo * static_cast<float>(tone);
      } else {
        const SceneObject& o = scene_.objects[obj - 1];
        out.labels.at<std::uint8_t>(y, x) = o.label;
        // Interpolated vertex normal at p's barycentric coordinates in its triangle.
        const Eigen::Vector3i tri = o.mesh.triangles[r.triangle[i]];
        const Eigen::Vector3d a = o.mesh.vertices[tri[0]].cast<double>(), b = o.mesh.vertices[tri[1]].cast<double>(),
                              c = o.mesh.vertices[tri[2]].cast<double>();
        const Eigen::Vector3d e0 = b - a, e1 = c - a, e2 = p - a;
        const double d00 = e0.dot(e0), d01 = e0.dot(e1), d11 = e1.dot(e1), d20 = e2.dot(e0), d21 = e2.dot(e1);
        const double den = d00 * d11 - d01 * d01;
        const double bv = den != 0 ? (d11 * d20 - d01 * d21) / den : 0.0;
        const double bw = den != 0 ? (d00 * d21 - d01 * d20) / den : 0.0;
        n = ((1 - bv - bw) * o.mesh.normals[tri[0]].cast<double>() + bv * o.mesh.normals[tri[1]].cast<double>() +
             bw * o.mesh.normals[tri[2]].cast<double>())
                .normalized();
        if (o.material == Material::kRock) {
          albedo =
              rockSurface(T_object_map[obj - 1] * p, o.T_map_object.linear(), footprint, o.texture_seed, o.albedo, n);
        } else {
          albedo = o.albedo;
          specular = 0.6;
        }
      }
      if (dust > 0) albedo = (1 - dust) * albedo + dust * kDustAlbedo;
      if (opt.modality == Modality::kAlbedo) {
        radiance[i] = albedo;
        continue;
      }
      double diffuse = lighting.ambient * (0.6 + 0.4 * std::max(0.0, n.z()));
      double spec = 0.0;
      const Eigen::Vector3d view = -ray.normalized();
      for (std::size_t l = 0; l < lighting.lights.size(); ++l) {
        const double cos_in = n.dot(light_dirs[l]);
        if (cos_in <= 0) continue;
        const double vis = shadows[l] ? shadows[l]->visibility(p, cos_in) : 1.0;
        if (vis <= 0) continue;
        diffuse += lighting.lights[l].irradiance * cos_in * vis;
        if (specular > 0)
          spec += specular * lighting.lights[l].irradiance * vis *
                  std::pow(std::max(0.0, n.dot((light_dirs[l] + view).normalized())), 60.0);
      }
      radiance[i] = albedo * static_cast<float>(diffuse) + Eigen::Vector3f::Constant(static_cast<float>(spec));
    }

  // Exposure, sensor noise, quantisation.
  const bool colour = opt.colour && opt.modality == Modality::kVisible;
  auto grey = [&](const Eigen::Vector3f& c) {
    return opt.modality == Modality::kAlbedo ? 0.15f * c.x() + 0.35f * c.y() + 0.5f * c.z()
                                             : 0.3f * c.x() + 0.55f * c.y() + 0.15f * c.z();
  };
  out.exposure = opt.exposure;
  if (opt.auto_exposure) {
    std::vector<float> lum;
    lum.reserve(radiance.size());
    for (std::size_t i = 0; i < radiance.size(); ++i)
      if (r.object[i] >= 0 || out.labels.data[i] != labels::kSky) lum.push_back(grey(radiance[i]));
    if (lum.empty())
      for (const auto& c : radiance) lum.push_back(grey(c));
    auto nth = lum.begin() + static_cast<std::ptrdiff_t>(0.995 * (lum.size() - 1));
    std::nth_element(lum.begin(), nth, lum.end());
    out.exposure = *nth > 1e-6f ? (235.0 / 255.0) / *nth : 1.0;
  }
  const double gain = out.exposure * 255.0;
  auto sensor = [&](double signal, std::uint64_t index) {
    const double dn = gain * signal;
    const double sigma = std::sqrt(opt.read_noise_dn * opt.read_noise_dn + opt.shot_noise * std::max(dn, 0.0));
    return static_cast<std::uint8_t>(std::clamp(std::lround(dn + sigma * gaussianAt(opt.noise_seed, index)), 0L, 255L));
  };
  out.image = cv::Mat(H, W, colour ? CV_8UC3 : CV_8UC1);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * W + x;
      if (colour) {
        cv::Vec3b& px = out.image.at<cv::Vec3b>(y, x);
        for (int ch = 0; ch < 3; ++ch) px[2 - ch] = sensor(radiance[i][ch], 3 * i + ch);  // BGR
      } else {
        out.image.at<std::uint8_t>(y, x) = sensor(grey(radiance[i]), i);
      }
    }
  return out;
}

Renderer::StereoPair Renderer::renderStereo(const StereoCamera& rig, const Pose& T_map_left, const Lighting& lighting,
                                            const RenderOptions& options) const {
  StereoPair pair;
  pair.left = render(rig.left(), T_map_left, lighting, options);
  RenderOptions right = options;
  right.auto_exposure = false;
  right.exposure = pair.left.exposure;
  right.noise_seed = mix64(options.noise_seed + 0x52494748ULL);
  const Pose T_left_right = makePose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(rig.baseline(), 0, 0));
  pair.right = render(rig.right(), T_map_left * T_left_right, lighting, right);
  return pair;
}

cv::Mat Renderer::topSurface(double x0_m, double y0_m, double cell_m, int cols, int rows) const {
  // Seen from above: screen x = east, screen y = south (row 0 at the north edge), key = height.
  Eigen::Matrix3d axes;
  axes << 1, 0, 0, 0, -1, 0, 0, 0, 1;
  const double y_max = y0_m + (rows - 1) * cell_m;
  const Raster r = orthoRaster(scene_, axes, Eigen::Vector2d(x0_m, -y_max), cell_m, cols, rows);
  cv::Mat dem(rows, cols, CV_32FC1);
  for (int y = 0; y < rows; ++y)
    for (int x = 0; x < cols; ++x) {
      const float k = r.key[static_cast<std::size_t>(y) * cols + x];
      dem.at<float>(y, x) = k == kEmpty ? std::numeric_limits<float>::quiet_NaN() : k;
    }
  return dem;
}

}  // namespace planetary_perception::world

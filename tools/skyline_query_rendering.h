// Rendering skyline queries on a DEM with the world's renderer (camera on the terrain, sky above),
// shared by skyline_render_queries and skyline_localization_eval.
#pragma once

#include <cmath>
#include <cstdio>
#include <filesystem>

#include <opencv2/imgcodecs.hpp>

#include "planetary_perception/common/labels.h"
#include "planetary_perception/common/progress.h"
#include "planetary_perception/skyline_localization/delineation.h"
#include "planetary_perception/skyline_localization/dem.h"
#include "planetary_perception/skyline_localization/queries.h"
#include "planetary_perception/world/noise.h"
#include "planetary_perception/world/renderer.h"

namespace planetary_perception::skyline {

struct QueryRenderOptions {
  int count = 20;
  std::uint64_t seed = 1;
  double centre_x_m = NAN, centre_y_m = NAN;  ///< NaN: the DEM's centre
  double span_m = 2000;                       ///< positions uniform in this square
  double grid_spacing_m = 0;                  ///< > 0: positions snapped to the candidate grid points
  int width = 1024, height = 512;
  double hfov_deg = 60;
  double camera_height_m = 2.0;
  double min_pitch_deg = -2, max_pitch_deg = 6, max_roll_deg = 2;
  double sun_azimuth_deg = 135, sun_elevation_deg = 35;
  bool progress = true;
};

inline world::Heightfield heightfieldOf(const Dem& dem) {
  world::Heightfield g;
  g.x0_m = dem.x0_m, g.y0_m = dem.yMin(), g.resolution_m = dem.cell_m;
  g.nx = dem.cols(), g.ny = dem.rows();
  g.z.resize(static_cast<std::size_t>(g.nx) * g.ny);
  for (int iy = 0; iy < g.ny; ++iy)
    for (int ix = 0; ix < g.nx; ++ix)
      g.z[static_cast<std::size_t>(iy) * g.nx + ix] = dem.height.at<float>(g.ny - 1 - iy, ix);
  return g;
}

/// The optical frame of a camera at a position with a heading (REP 103 yaw), pitch and roll.
inline Pose queryPose(const Eigen::Vector3d& eye, double heading_deg, double pitch_deg, double roll_deg) {
  Pose T = Pose::Identity();
  T.linear() = Eigen::AngleAxisd(heading_deg * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
               levelledFromOptical(pitch_deg * M_PI / 180, roll_deg * M_PI / 180);
  T.translation() = eye;
  return T;
}

/// Renders the queries into folder (images/, masks/ from the renderer's exact sky labels).
inline Result<QuerySet> renderQueries(const Dem& dem, const QueryRenderOptions& o, const std::string& folder) {
  namespace fs = std::filesystem;
  const world::Scene scene = world::terrainScene(heightfieldOf(dem), o.seed);
  const world::Renderer renderer(scene);
  const double f = o.width / 2.0 / std::tan(o.hfov_deg * M_PI / 360);
  const PinholeCamera camera(f, f, (o.width - 1) / 2.0, (o.height - 1) / 2.0, o.width, o.height);
  QuerySet set;
  set.folder = folder;
  set.camera_info = camera.toCameraInfo("skyline_query");
  set.dem_identity = dem.identity;
  std::error_code ec;
  fs::create_directories(fs::path(folder) / "images", ec);
  fs::create_directories(fs::path(folder) / "masks", ec);
  if (ec) return Result<QuerySet>::failure(folder + ": " + ec.message());
  const double cx = std::isnan(o.centre_x_m) ? 0.5 * (dem.x0_m + dem.xMax()) : o.centre_x_m;
  const double cy = std::isnan(o.centre_y_m) ? 0.5 * (dem.yMin() + dem.y_max_m) : o.centre_y_m;
  world::Rng rng(world::mix64(o.seed * 7919 + 3));
  Progress progress(o.count, "queries", o.progress);
  world::RenderOptions ro;
  ro.colour = false;
  ro.plain_beyond_terrain = false;  // beyond the DEM's edge there is nothing, as in the database
  for (int i = 0, tries = 0; i < o.count; ++tries) {
    if (tries > 100 * o.count) return Result<QuerySet>::failure("cannot place the queries on the DEM's data");
    Query q;
    q.x_m = cx + rng.uniform(-0.5, 0.5) * o.span_m;
    q.y_m = cy + rng.uniform(-0.5, 0.5) * o.span_m;
    if (o.grid_spacing_m > 0) {
      q.x_m = cx + std::round((q.x_m - cx) / o.grid_spacing_m) * o.grid_spacing_m;
      q.y_m = cy + std::round((q.y_m - cy) / o.grid_spacing_m) * o.grid_spacing_m;
    }
    q.heading_deg = rng.uniform(-180, 180);
    q.pitch_deg = rng.uniform(o.min_pitch_deg, o.max_pitch_deg);
    q.roll_deg = rng.uniform(-o.max_roll_deg, o.max_roll_deg);
    const double ground = dem.heightAt(q.x_m, q.y_m);
    if (!std::isfinite(ground)) continue;
    const Pose T = queryPose({q.x_m, q.y_m, ground + o.camera_height_m}, q.heading_deg, q.pitch_deg, q.roll_deg);
    ro.noise_seed = o.seed * 1000 + i;
    const world::RenderedImage view =
        renderer.render(camera, T, world::Lighting::sun(o.sun_azimuth_deg, o.sun_elevation_deg), ro);
    char name[32];
    std::snprintf(name, sizeof name, "%04d.png", i);
    q.image = (fs::path(folder) / "images" / name).string();
    q.sky_mask = (fs::path(folder) / "masks" / name).string();
    if (!cv::imwrite(q.image, view.image) || !cv::imwrite(q.sky_mask, cv::Mat(view.labels == labels::kSky)))
      return Result<QuerySet>::failure(folder + ": cannot write query " + name);
    set.queries.push_back(q);
    ++i;
    progress.advance();
  }
  progress.finish();
  if (const Status s = saveQuerySet(set); !s) return Result<QuerySet>::failure(s.error());
  return Result<QuerySet>::success(set);
}

}  // namespace planetary_perception::skyline

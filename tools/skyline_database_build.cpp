// skyline_database_build: renders the 360-degree skylines of a grid of candidate positions on a
// DEM into one skyline database file (skyline_localization/database.h).
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "planetary_perception/common/cli.h"
#include "planetary_perception/skyline_localization/database.h"

namespace pp = planetary_perception;
namespace sk = planetary_perception::skyline;

int main(int argc, char** argv) {
  std::string dem_path, out;
  sk::DemLoadOptions load;
  sk::CandidateGrid grid;
  sk::PanoramaOptions render;
  double centre_x = std::nan(""), centre_y = std::nan(""), span = 2000, span_x = 0, span_y = 0;
  int threads = 0;
  bool curvature = false, quiet = false, force = false;
  pp::CommandLine cli("skyline_database_build",
                      "Renders the skylines of a grid of candidate positions on a DEM into a skyline database.\n"
                      "The grid is centred on --centre-x/--centre-y (default: the DEM's centre).");
  cli.option("dem", dem_path, "DEM file (any raster GDAL reads: GeoTIFF, ESRI ASCII grid, ...)", true);
  cli.option("out", out, "database file to write", true);
  cli.option("projection", load.projection, "metric frame of a geographic DEM: tmerc or utm");
  cli.option("source-crs", load.source_crs, "CRS of a DEM that carries none: auto, metric or e.g. EPSG:4326");
  cli.option("cell-m", load.cell_m, "cell of the reprojected DEM [m] (0: the source's)");
  cli.option("centre-x", centre_x, "grid centre east [m, dem frame]");
  cli.option("centre-y", centre_y, "grid centre north [m, dem frame]");
  cli.option("span-m", span, "grid side [m] (2000 at 100 m spacing: the paper's 441 candidates)");
  cli.option("span-x-m", span_x, "grid extent east [m] (overrides --span-m)");
  cli.option("span-y-m", span_y, "grid extent north [m] (overrides --span-m)");
  cli.option("spacing-m", grid.spacing_m, "candidate spacing [m]");
  cli.option("azimuth-step-deg", render.azimuth_step_deg, "panorama azimuth step [deg]");
  cli.option("view-horizon-m", render.view_horizon_m, "farthest terrain rendered [m]");
  cli.option("camera-height-m", render.camera_height_m, "camera above the ground [m]");
  cli.option("planet-radius-m", render.planet_radius_m, "radius for --curvature [m] (Mars)");
  cli.flag("curvature", curvature, "lower far terrain by the planet's curvature");
  cli.option("threads", threads, "render threads (0: all cores)");
  cli.flag("force", force, "overwrite an existing database");
  cli.flag("quiet", quiet, "no progress bar");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  render.curvature = curvature;
  if (const std::string why = render.problem(); !why.empty()) return cli.fail(why, 2);
  if (std::filesystem::exists(out) && !force) return cli.fail(out + " exists (use --force to overwrite)", 2);

  const auto dem = sk::loadDem(dem_path, load);
  if (!dem) return cli.fail(dem.error(), 1);
  grid.centre_x_m = std::isnan(centre_x) ? 0.5 * (dem->x0_m + dem->xMax()) : centre_x;
  grid.centre_y_m = std::isnan(centre_y) ? 0.5 * (dem->yMin() + dem->y_max_m) : centre_y;
  grid.span_x_m = span_x > 0 ? span_x : span;
  grid.span_y_m = span_y > 0 ? span_y : span;
  if (const std::string why = grid.problem(); !why.empty()) return cli.fail(why, 2);

  const auto start = std::chrono::steady_clock::now();
  sk::BuildOptions build;
  build.threads = threads;
  build.progress = !quiet;
  const auto db = sk::buildDatabase(*dem, grid, render, build);
  if (!db) return cli.fail(db.error(), 1);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (const pp::Status s = sk::saveDatabase(*db, out); !s) return cli.fail(s.error(), 1);
  int valid = 0;
  for (auto v : db->valid) valid += v;
  std::printf(
      "%s: %d x %d candidates (%d on the DEM) at %.0f m, %d azimuths, rendered in %.2f s (%.1f ms each), "
      "%.1f MB\nDEM %s: %d x %d cells of %.2f m, %s\n",
      out.c_str(), grid.cols(), grid.rows(), valid, grid.spacing_m, render.bins(), seconds, 1e3 * seconds / grid.size(),
      db->memoryBytes() / 1e6, dem_path.c_str(), dem->cols(), dem->rows(), dem->cell_m, dem->frame.c_str());
  return 0;
}

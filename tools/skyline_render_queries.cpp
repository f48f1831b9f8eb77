// skyline_render_queries: query images for skyline localization rendered on a DEM (or on a
// synthetic DEM it makes and saves), with their exact sky masks, camera_info and true poses.
#include <cstdio>

#include "planetary_perception/common/cli.h"
#include "skyline_query_rendering.h"

namespace pp = planetary_perception;
namespace sk = planetary_perception::skyline;

int main(int argc, char** argv) {
  std::string dem_path, synthetic, save_dem, out;
  sk::DemLoadOptions load;
  sk::SyntheticDemConfig syn;
  sk::QueryRenderOptions o;
  int seed = 1;
  bool quiet = false;
  pp::CommandLine cli("skyline_render_queries",
                      "Renders skyline queries on a DEM: mono images from a camera --camera-height-m above the\n"
                      "ground at random positions in a square about the centre, random headings, small pitch\n"
                      "and roll; sky masks from the renderer's labels; queries.yaml with the true poses.");
  cli.option("dem", dem_path, "DEM file (any raster GDAL reads)");
  cli.option("synthetic", synthetic, "instead of --dem: a synthetic DEM (mountains, craters or plains)");
  cli.option("size-m", syn.size_m, "synthetic DEM side [m]");
  cli.option("dem-cell-m", syn.cell_m, "synthetic DEM cell [m]");
  cli.option("relief-m", syn.relief_m, "synthetic DEM relief [m]");
  cli.option("save-dem", save_dem, "write the DEM used (GeoTIFF, metric frame) to this file");
  cli.option("out", out, "query set folder to write", true);
  cli.option("count", o.count, "number of queries");
  cli.option("seed", seed, "seed of positions, headings, noise (and of the synthetic DEM)");
  cli.option("centre-x", o.centre_x_m, "centre of the query square, east [m] (default: the DEM's centre)");
  cli.option("centre-y", o.centre_y_m, "centre of the query square, north [m]");
  cli.option("span-m", o.span_m, "side of the query square [m]");
  cli.option("grid-spacing-m", o.grid_spacing_m, "snap positions to a candidate grid of this spacing (0: no)");
  cli.option("width", o.width, "image width [px]");
  cli.option("height", o.height, "image height [px]");
  cli.option("hfov-deg", o.hfov_deg, "horizontal field of view [deg]");
  cli.option("camera-height-m", o.camera_height_m, "camera above the ground [m]");
  cli.option("min-pitch-deg", o.min_pitch_deg, "lowest camera pitch (+ up) [deg]");
  cli.option("max-pitch-deg", o.max_pitch_deg, "highest camera pitch [deg]");
  cli.option("max-roll-deg", o.max_roll_deg, "largest camera roll either way [deg]");
  cli.option("sun-azimuth-deg", o.sun_azimuth_deg, "towards the sun, clockwise from north [deg]");
  cli.option("sun-elevation-deg", o.sun_elevation_deg, "sun above the horizon [deg]");
  cli.option("projection", load.projection, "metric frame of a geographic DEM: tmerc or utm");
  cli.option("source-crs", load.source_crs, "CRS of a DEM that carries none: auto, metric or e.g. EPSG:4326");
  cli.flag("quiet", quiet, "no progress bar");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  if (dem_path.empty() == synthetic.empty()) return cli.fail("give exactly one of --dem and --synthetic", 2);
  if (o.count < 1 || o.width < 16 || o.height < 16 || !(o.hfov_deg > 1 && o.hfov_deg < 170))
    return cli.fail("--count, --width, --height or --hfov-deg out of range", 2);
  o.seed = static_cast<std::uint64_t>(seed);
  o.progress = !quiet;
  syn.kind = synthetic;
  syn.seed = o.seed;
  const auto dem = synthetic.empty() ? sk::loadDem(dem_path, load) : sk::syntheticDem(syn);
  if (!dem) return cli.fail(dem.error(), dem_path.empty() ? 2 : 1);
  if (!save_dem.empty())
    if (const pp::Status s = sk::saveDem(*dem, save_dem); !s) return cli.fail(s.error(), 1);
  const auto set = sk::renderQueries(*dem, o, out);
  if (!set) return cli.fail(set.error(), 1);
  std::printf("%s: %zu queries on %s (%d x %d cells of %.1f m, identity %s)\n", out.c_str(), set->queries.size(),
              synthetic.empty() ? dem_path.c_str() : ("a synthetic " + synthetic + " DEM").c_str(), dem->cols(),
              dem->rows(), dem->cell_m, dem->identity.c_str());
  return 0;
}

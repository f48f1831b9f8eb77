// skyline_localization_bench: the skyline paper's workloads on a real DEM (SRTM, Indian Peaks) or
// a synthetic one: building databases of 441 and 5,000 candidates, and matching one query against
// them, each against a baseline run in the same process (every DEM cell along every ray for the renderer,
// a direct sliding window at every heading for the matcher); database memory.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <thread>

#include "bench_util.h"
#include "planetary_perception/common/cli.h"
#include "planetary_perception/skyline_localization/matching.h"

namespace pp = planetary_perception;
namespace sk = planetary_perception::skyline;
using pp::bench::median;
using pp::bench::seconds;

namespace {

/// A 60-degree, 1200-point skyline seen from (x, y) towards heading, from its own panorama.
sk::Skyline window(const sk::Panorama& pano, double heading_rad) {
  sk::Skyline sky;
  for (int k = 0; k < 1200; ++k) {
    sk::SkylinePoint p;
    p.yaw_offset_rad = (30 - 0.05 * k) * M_PI / 180;
    const int bin =
        static_cast<int>(std::lround((heading_rad + p.yaw_offset_rad) / pano.azimuth_step_rad) + 10 * pano.bins()) %
        pano.bins();
    p.elevation_rad = pano.elevation_rad[bin];
    sky.points.push_back(p);
  }
  return sky;
}

}  // namespace

int main(int argc, char** argv) {
  std::string data;
  int threads = 2;
  pp::CommandLine cli("skyline_localization_bench",
                      "Times skyline database builds (441 and 5,000 candidates at 100 m) and matching on the\n"
                      "SRTM DEM in --data (srtm_indian_peaks_small), or on a synthetic DEM when it is absent.");
  cli.option("data", data, "shared data folder (with srtm_indian_peaks_small/)");
  cli.option("threads", threads, "threads for building and matching (the machine has 2 cores)");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  const std::string srtm = data + "/srtm_indian_peaks_small/SRTMGL3_40.09_-105.55_40.21_-105.35.asc";
  pp::Result<sk::Dem> dem = pp::Result<sk::Dem>::failure("");
  if (!data.empty() && std::filesystem::exists(srtm)) {
    dem = sk::loadDem(srtm);
    if (!dem) return cli.fail(dem.error(), 1);
    std::printf("DEM: SRTM Indian Peaks (real), %d x %d cells of %.1f m\n", dem->cols(), dem->rows(), dem->cell_m);
  } else {
    sk::SyntheticDemConfig cfg;
    cfg.size_m = 16000, cfg.cell_m = 70, cfg.relief_m = 1200;
    dem = sk::syntheticDem(cfg);
    std::printf("DEM: synthetic mountains (no SRTM in '%s'), %d x %d cells of %.1f m\n", data.c_str(), dem->cols(),
                dem->rows(), dem->cell_m);
  }
  const sk::PanoramaOptions render;  // 0.05 deg, 5 km view horizon, as the paper
  std::printf("render: %d azimuths (%.2f deg), view horizon %.0f m; %d threads\n", render.bins(),
              render.azimuth_step_deg, render.view_horizon_m, threads);

  // Renderer against its exhaustive baseline, one thread, the same positions.
  const sk::PanoramaRenderer renderer(*dem, render);
  std::vector<double> fast, slow;
  double worst = 0;
  for (int k = 0; k < 5; ++k) {
    const double x = -800 + 400 * k, y = 300 - 150 * k;
    sk::Panorama a, b;
    fast.push_back(seconds([&] { a = renderer.renderFrom(x, y, dem->heightAt(x, y) + 2); }));
    slow.push_back(seconds([&] { b = renderer.renderExhaustive(x, y, dem->heightAt(x, y) + 2); }));
    for (int i = 0; i < a.bins(); ++i)
      worst = std::max(worst, std::abs<double>(a.elevation_rad[i] - b.elevation_rad[i]));
  }
  std::printf(
      "one panorama, 1 thread: %.1f ms (every cell of every ray %.1f ms: %.1fx faster; largest difference "
      "%.4f deg; horizonator's reported 430 ms would be %.0fx slower)\n",
      1e3 * median(fast), 1e3 * median(slow), median(slow) / median(fast), worst * 180 / M_PI, 0.43 / median(fast));

  for (const double span : {2000.0, 7000.0}) {
    sk::CandidateGrid grid;
    grid.centre_x_m = 0.5 * (dem->x0_m + dem->xMax()), grid.centre_y_m = 0.5 * (dem->yMin() + dem->y_max_m);
    grid.span_x_m = grid.span_y_m = span, grid.spacing_m = 100;
    sk::BuildOptions build;
    build.threads = threads, build.progress = false;
    pp::Result<sk::SkylineDatabase> db = pp::Result<sk::SkylineDatabase>::failure("");
    const double t_build = seconds([&] { db = sk::buildDatabase(*dem, grid, render, build); });
    if (!db) return cli.fail(db.error(), 1);
    sk::MatchOptions mo;
    mo.threads = threads;
    std::unique_ptr<sk::SkylineMatcher> matcher;
    const double t_prepare = seconds([&] { matcher = std::make_unique<sk::SkylineMatcher>(*db, mo); });
    // A query from a grid point near the centre, towards 200 degrees.
    const Eigen::Vector2d truth = grid.position(grid.size() / 2 + 3);
    const sk::Skyline sky = window(*renderer.render(truth.x(), truth.y()), 200 * M_PI / 180);
    std::vector<double> t_match;
    sk::SkylineFix fix;
    for (int r = 0; r < 5; ++r) t_match.push_back(seconds([&] { fix = matcher->match(sky); }));
    // Baseline: the direct sliding window at every fine heading, on 5 candidates, scaled.
    const double t_direct = seconds([&] {
                              for (int i = 0; i < 5; ++i)
                                for (int s = 0; s < render.bins(); ++s)
                                  matcher->rmseAt(sky, i, s * 2 * M_PI / render.bins());
                            }) /
                            5 * grid.size();
    std::printf(
        "%d candidates: build %.2f s (%.1f ms per candidate, %.0fx faster than horizonator's 0.43 s per "
        "render); matcher set-up %.0f ms; match %.1f ms (direct sliding window, 1 thread: %.0f ms, %.0fx); "
        "memory %.1f MB; fix %s at %.0f m from the query, heading error %.2f deg\n",
        grid.size(), t_build, 1e3 * t_build / grid.size(), 0.43 * grid.size() / t_build, 1e3 * t_prepare,
        1e3 * median(t_match), 1e3 * t_direct, t_direct / median(t_match),
        (db->memoryBytes() + db->grid.size() * 2.0 * render.bins() / mo.coarse_factor * sizeof(float)) / 1e6,
        fix.accepted ? "accepted" : "rejected", (fix.position - truth).norm(),
        std::abs(std::remainder(fix.heading_rad - 200 * M_PI / 180, 2 * M_PI)) * 180 / M_PI);
  }
  return 0;
}

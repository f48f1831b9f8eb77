// world_capture_grid: renders the capture grid of the tube-localization paper (synthetic depot,
// exact ground truth) into a dataset folder. See world/capture_grid.h for the layout.
#include <cstdio>

#include "planetary_perception/common/cli.h"
#include "planetary_perception/world/capture_grid.h"

namespace pp = planetary_perception;

int main(int argc, char** argv) {
  pp::world::CaptureGridConfig cfg;
  std::string out;
  int seed = 1;
  bool no_labels = false, no_depth = false, quiet = false;
  pp::CommandLine cli(
      "world_capture_grid",
      "Renders the capture grid of the tube-localization paper over synthetic depots: rock densities x\n"
      "distances x view angles x camera heights x lighting settings x rigs, stereo pairs looking at\n"
      "the tube, with labels, depth and ground-truth poses. The full grid is 1,040 stereo pairs.");
  cli.option("out", out, "output folder", true);
  cli.option("densities", cfg.densities, "rock densities: dense, sparse");
  cli.option("conditions", cfg.conditions, "scene conditions: clean, tube_half_buried, tube_buried, dusty");
  cli.option("distances", cfg.distances_m, "distances from the tube [m]");
  cli.option("angles", cfg.angles_deg, "view angles on the half circle [deg] (0 east, 90 south, 180 west)");
  cli.option("heights", cfg.heights_m, "camera heights above the sand [m]");
  cli.option("lights", cfg.lights, "lighting settings: all, north, east, south, west");
  cli.option("rigs", cfg.rigs, "stereo rigs: grasshopper (colour), flea (mono)");
  cli.option("scale", cfg.scale, "resolution scale of the 2448x2048 cameras");
  cli.option("seed", seed, "scene and noise seed");
  cli.option("jobs", cfg.jobs, "parallel renderers");
  cli.flag("no-labels", no_labels, "do not write label images");
  cli.flag("no-depth", no_depth, "do not write depth images");
  cli.flag("quiet", quiet, "no progress bar");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  if (seed < 0) {
    std::fprintf(stderr, "world_capture_grid: --seed must be zero or positive\n");
    return 2;
  }
  cfg.seed = static_cast<std::uint64_t>(seed);
  cfg.labels = !no_labels;
  cfg.depth = !no_depth;
  cfg.progress = !quiet;
  if (const std::string p = cfg.problem(); !p.empty()) return cli.fail(p, 2);
  std::fprintf(stderr, "world_capture_grid: %zu stereo pairs at scale %.2f into %s\n", cfg.size(), cfg.scale,
               out.c_str());
  const auto ds = pp::world::writeCaptureGrid(cfg, out);
  if (!ds) return cli.fail(ds.error(), 1);
  std::printf("wrote %zu captures to %s (index.yaml, index.csv)\n", ds->captures.size(), out.c_str());
  return 0;
}

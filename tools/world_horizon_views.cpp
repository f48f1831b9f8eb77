// world_horizon_views: labelled horizon views of synthetic sites, for sky / terrain segmentation.
#include <cstdio>

#include "planetary_perception/common/cli.h"
#include "planetary_perception/world/horizon_views.h"

namespace pp = planetary_perception;

int main(int argc, char** argv) {
  pp::world::HorizonViewsConfig cfg;
  std::string out;
  int seed = 1;
  bool quiet = false;
  pp::CommandLine cli("world_horizon_views",
                      "Renders horizon views of synthetic sites (mast and hazard cameras at random places,\n"
                      "headings and pitches, random suns) with sky / sand / rock labels, into a labelled-image\n"
                      "folder (index.csv: image,labels) for training and scoring sky / terrain segmentation.");
  cli.option("out", out, "output folder", true);
  cli.option("views", cfg.views, "number of views");
  cli.option("scenes", cfg.scenes, "site scenes (seeds seed, seed + 1, ...)");
  cli.option("rigs", cfg.rigs, "rigs, used in turn: construction, grasshopper, flea");
  cli.option("scale", cfg.scale, "resolution scale of the 2448x2048 rigs");
  cli.option("min-height", cfg.min_height_m, "lowest camera height above the ground [m]");
  cli.option("max-height", cfg.max_height_m, "highest camera height above the ground [m]");
  cli.option("min-pitch", cfg.min_pitch_deg, "lowest optical-axis pitch [deg]");
  cli.option("max-pitch", cfg.max_pitch_deg, "highest optical-axis pitch [deg]");
  cli.option("seed", seed, "scene and view seed");
  cli.flag("quiet", quiet, "no progress bar");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  if (seed < 0) return cli.fail("--seed must be zero or positive", 2);
  cfg.seed = static_cast<std::uint64_t>(seed);
  cfg.progress = !quiet;
  if (const std::string p = cfg.problem(); !p.empty()) return cli.fail(p, 2);
  const auto n = pp::world::writeHorizonViews(cfg, out);
  if (!n) return cli.fail(n.error(), 1);
  std::printf("wrote %d horizon views to %s\n", *n, out.c_str());
  return 0;
}

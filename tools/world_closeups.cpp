// world_closeups: renders close-up rock-surface pairs (mast context camera vs arm target camera,
// other light or modality) with their exact image-to-image similarity, for toolpoint registration.
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include "planetary_perception/common/cli.h"
#include "planetary_perception/world/closeup.h"
#include "planetary_perception/world/noise.h"

namespace pp = planetary_perception;

int main(int argc, char** argv) {
  std::string out, modality = "visible";
  int count = 10, seed = 1;
  double min_distance = 0.2, max_distance = 0.7;
  pp::CommandLine cli(
      "world_closeups",
      "Renders close-up rock-surface pairs: a context image from a mast camera 1.5 m away (colour, one\n"
      "sun) and a target image from an arm camera 0.2-0.7 m away (rotated, shifted, another sun or\n"
      "modality), with the similarity that maps context pixels to target pixels.\n"
      "Writes NNNN_context.png, NNNN_target.png, NNNN_affine.txt (2x3) and ground_truth.csv.");
  cli.option("out", out, "output folder", true);
  cli.option("count", count, "number of pairs");
  cli.option("seed", seed, "first seed");
  cli.option("modality", modality, "target modality: visible (other light) or albedo (material, no shading)");
  cli.option("min-distance", min_distance, "nearest arm camera distance [m]");
  cli.option("max-distance", max_distance, "farthest arm camera distance [m]");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  if (count < 1 || seed < 0 || !(min_distance > 0.05 && max_distance >= min_distance) ||
      (modality != "visible" && modality != "albedo")) {
    std::fprintf(stderr,
                 "world_closeups: need --count >= 1, --seed >= 0, 0.05 < --min-distance <= --max-distance and "
                 "--modality visible|albedo\n");
    return 2;
  }
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) {
    std::fprintf(stderr, "world_closeups: %s: %s\n", out.c_str(), ec.message().c_str());
    return 1;
  }
  std::ofstream csv(out + "/ground_truth.csv");
  csv << "pair,seed,target_distance_m,target_rotation_deg,scale,rotation_rad,tx_px,ty_px,max_parallax_px\n";
  for (int i = 0; i < count; ++i) {
    pp::world::Rng rng(pp::world::mix64(static_cast<std::uint64_t>(seed + i)));
    pp::world::CloseupConfig cfg;
    cfg.seed = static_cast<std::uint64_t>(seed + i);
    cfg.target_distance_m = rng.uniform(min_distance, max_distance);
    cfg.target_rotation_deg = rng.uniform(-180.0, 180.0);
    cfg.target_offset_x_m = rng.uniform(-0.06, 0.06);
    cfg.target_offset_y_m = rng.uniform(-0.05, 0.05);
    cfg.target_sun_azimuth_deg = rng.uniform(0.0, 360.0);
    cfg.target_sun_elevation_deg = rng.uniform(20.0, 70.0);
    cfg.target_modality = modality == "albedo" ? pp::world::Modality::kAlbedo : pp::world::Modality::kVisible;
    const auto pair = pp::world::renderCloseup(cfg);
    if (!pair) return cli.fail(pair.error(), 1);
    char name[32];
    std::snprintf(name, sizeof name, "%04d", i);
    const std::string base = out + "/" + name;
    if (!cv::imwrite(base + "_context.png", pair->context) || !cv::imwrite(base + "_target.png", pair->target)) {
      std::fprintf(stderr, "world_closeups: cannot write %s_*.png\n", base.c_str());
      return 1;
    }
    std::ofstream affine(base + "_affine.txt");
    affine.precision(12);
    affine << pair->A_target_context.row(0) << "\n" << pair->A_target_context.row(1) << "\n";
    csv.precision(12);
    csv << name << ',' << cfg.seed << ',' << cfg.target_distance_m << ',' << cfg.target_rotation_deg << ','
        << pair->scale << ',' << pair->rotation_rad << ',' << pair->tx_px << ',' << pair->ty_px << ','
        << pair->max_parallax_px << '\n';
    std::fprintf(stderr, "\rworld_closeups: %d/%d", i + 1, count);
  }
  std::fprintf(stderr, "\n");
  if (!csv.flush()) {
    std::fprintf(stderr, "world_closeups: cannot write %s/ground_truth.csv\n", out.c_str());
    return 1;
  }
  std::printf("wrote %d close-up pairs to %s\n", count, out.c_str());
  return 0;
}

// world_bench: how fast the synthetic world renders.
//  1. One 1224x1024 grasshopper stereo pair of the dense depot on one core, against SIFT on the
//     same left image in the same process (the work every consumer of the image does anyway).
//  2. The capture grid of the tube-localization paper at half resolution (1,040 stereo pairs) with
//     --jobs threads, written to a temporary folder.
#include <cstdio>
#include <filesystem>

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "bench_util.h"
#include "planetary_perception/common/cli.h"
#include "planetary_perception/world/capture_grid.h"
#include "planetary_perception/world/renderer.h"
#include "planetary_perception/world/rigs.h"

namespace pp = planetary_perception;
namespace w = planetary_perception::world;

using planetary_perception::bench::median;
using planetary_perception::bench::seconds;

int main(int argc, char** argv) {
  std::string grid = "full", out;
  int jobs = 2, repeats = 5;
  pp::CommandLine cli("world_bench", "Times the synthetic world's renderer and capture-grid generation.");
  cli.option("grid", grid, "capture grid to generate: full (1,040 pairs), quick (80 pairs) or none");
  cli.option("jobs", jobs, "threads for the grid");
  cli.option("repeats", repeats, "timed repeats of the single pair");
  cli.option("out", out, "keep the grid in this folder (default: a temporary folder, removed)");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  if (grid != "full" && grid != "quick" && grid != "none") {
    std::fprintf(stderr, "world_bench: --grid must be full, quick or none\n");
    return 2;
  }

  const w::Scene scene = w::generateScene(w::SceneConfig::depot(true, 1));
  w::Renderer renderer(scene);
  const pp::StereoCamera rig = w::makeStereo(*w::rigSpec("grasshopper"), 0.5);
  const Eigen::Vector3d tube = scene.T_map_tube->translation();
  const pp::Pose T = w::lookAt(tube + Eigen::Vector3d(0.5, -0.87, 0.8), tube);
  const w::Lighting light = *w::Lighting::lab("east");
  const double shadow_s = seconds([&] { renderer.renderStereo(rig, T, light, {}); });  // builds the shadow map
  std::vector<double> pair_s, sift_s;
  w::Renderer::StereoPair pair;
  for (int i = 0; i < repeats; ++i) pair_s.push_back(seconds([&] { pair = renderer.renderStereo(rig, T, light, {}); }));
  cv::Mat grey;
  cv::cvtColor(pair.left.image, grey, cv::COLOR_BGR2GRAY);
  auto sift = cv::SIFT::create();
  std::vector<cv::KeyPoint> kp;
  for (int i = 0; i < repeats; ++i) sift_s.push_back(seconds([&] { sift->detect(grey, kp); }));
  std::printf("world_bench (synthetic dense depot, %zu objects)\n", scene.objects.size());
  std::printf("  stereo pair 1224x1024, one core:   %.3f s   (first pair, with the shadow map: %.3f s)\n",
              median(pair_s), shadow_s);
  std::printf("  SIFT on its left image, baseline:  %.3f s   (%zu keypoints)\n", median(sift_s), kp.size());
  std::printf("  ratio render pair / SIFT one image: %.2f\n", median(pair_s) / median(sift_s));

  if (grid == "none") return 0;
  w::CaptureGridConfig cfg;
  cfg.jobs = jobs;
  if (grid == "quick") cfg.angles_deg = {0, 90};
  const bool keep = !out.empty();
  if (!keep) out = (std::filesystem::temp_directory_path() / "pp_world_bench_grid").string();
  std::filesystem::remove_all(out);
  pp::Result<w::CaptureDataset> ds = pp::Result<w::CaptureDataset>::failure("not run");
  const double grid_s = seconds([&] { ds = w::writeCaptureGrid(cfg, out); });
  if (!ds) {
    std::fprintf(stderr, "world_bench: %s\n", ds.error().c_str());
    return 1;
  }
  std::printf(
      "  capture grid, %zu pairs at 1224x1024 with %d threads: %.0f s, %.2f pairs/s, %.2f s per pair per thread\n",
      ds->captures.size(), jobs, grid_s, ds->captures.size() / grid_s, grid_s * jobs / ds->captures.size());
  if (!keep) std::filesystem::remove_all(out);
  return 0;
}

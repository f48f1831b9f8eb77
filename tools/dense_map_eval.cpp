// dense_map_eval: builds the dense map of a stereo dataset folder (the world's EuRoC sequences,
// EuRoC, KITTI) with the SLAM's keyframe poses (or the ground truth's) and measures it against a
// reference cloud (the world's ground-truth terrain from world_export, or any PCD/PLY, e.g. a
// LiDAR scan), as the dense-mapping paper does: ICP alignment, RMSE, error histogram and an
// error-coloured top view. Writes the fused map (PLY, OctoMap), the DEM, its hillshade, the
// error top view and the report.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "planetary_perception/common/cli.h"
#include "planetary_perception/common/config.h"
#include "planetary_perception/dense_mapping/dense_map.h"
#include "planetary_perception/dense_mapping/map_evaluation.h"
#include "planetary_perception/stereo_slam/datasets.h"
#include "planetary_perception/stereo_slam/slam.h"
#include "planetary_perception/stereo_slam/stereo_slam_node_config.h"

namespace fs = std::filesystem;
namespace pp = planetary_perception;
namespace ss = planetary_perception::stereo_slam;
namespace dm = planetary_perception::dense_mapping;

namespace {

/// The true pose at a stamp (within 5 ms), if any.
std::optional<pp::Pose> trueAt(const ss::Trajectory& truth, std::int64_t stamp_ns) {
  const auto it = std::lower_bound(truth.begin(), truth.end(), stamp_ns - 5'000'000,
                                   [](const ss::StampedPose& p, std::int64_t t) { return p.stamp_ns < t; });
  if (it == truth.end() || std::llabs(it->stamp_ns - stamp_ns) > 5'000'000) return std::nullopt;
  return it->pose;
}

double seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

}  // namespace

int main(int argc, char** argv) {
  std::string data, reference, config_file, poses = "slam", features, vocabulary, out;
  int max_frames = 0, every = 5;
  double bar_m = 0.10, max_error_m = 0.3, cell_m = 0.1;
  bool no_icp = false, quiet = false;
  pp::CommandLine cli("dense_map_eval",
                      "Builds the dense map of a stereo dataset folder at keyframes and measures it against a\n"
                      "reference cloud (ICP, RMSE, histogram, error top view). For the world's sequences:\n"
                      "  world_sequence --out SEQ --seed 3 --frames 300; world_export --out GT --seed 3\n"
                      "  dense_map_eval --data SEQ --reference GT/terrain.pcd --out OUT");
  cli.option("data", data, "dataset folder (EuRoC: the one holding mav0/; KITTI: sequences/NN)", true);
  cli.option("reference", reference, "reference cloud (.pcd or .ply) in the dataset's world frame; none: no accuracy");
  cli.option("poses", poses,
             "slam: the SLAM's keyframes (started at the first true pose, if any); truth: every --every "
             "frames at the ground truth");
  cli.option("every", every, "poses truth: fuse every this many frames");
  cli.option("config", config_file,
             "YAML with slam: and dense_map: sections (default: config/stereo_slam.yaml if it exists)");
  cli.option("features", features, "akaze or orb (overrides the config)");
  cli.option("vocabulary", vocabulary, "bag-of-words vocabulary for loop closure (overrides the config)");
  cli.option("frames", max_frames, "process at most this many frames (0: all)");
  cli.option("bar", bar_m, "RMSE the map must reach [m] (the issue's: 0.10)");
  cli.option("top-view-cell", cell_m, "cell of the error top view [m]");
  cli.option("max-error", max_error_m, "error shown red in the top view [m]");
  cli.flag("no-icp", no_icp, "measure without aligning the map to the reference first");
  cli.option("out", out, "output folder", true);
  cli.flag("quiet", quiet, "no progress lines");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  if (poses != "slam" && poses != "truth") return cli.fail("--poses must be slam or truth, not '" + poses + "'", 2);
  if (every < 1 || max_frames < 0) return cli.fail("--every must be positive and --frames not negative", 2);
  if (!(cell_m > 0) || !(max_error_m > 0) || !(bar_m > 0))
    return cli.fail("--top-view-cell, --max-error and --bar must be positive", 2);

  ss::StereoSlamNodeConfig cfg;
  if (config_file.empty() && fs::exists("config/stereo_slam.yaml")) config_file = "config/stereo_slam.yaml";
  try {
    if (!config_file.empty()) {
      pp::ConfigReader root = pp::ConfigReader::fromFile(config_file);
      cfg = ss::StereoSlamNodeConfig::fromConfig(root);
    }
  } catch (const pp::ConfigError& e) {
    return cli.fail(e.what(), 2);
  }
  if (!features.empty()) cfg.slam.features.type = features;
  if (!vocabulary.empty()) cfg.slam.loop.vocabulary = vocabulary;
  if (const std::string p = cfg.slam.problem(); !p.empty()) return cli.fail("slam options: " + p, 2);

  auto dataset = ss::openDataset(data);
  if (!dataset) return cli.fail(dataset.error(), 1);
  const ss::StereoDataset& d = **dataset;
  const ss::Trajectory& truth = d.groundTruth();
  if (poses == "truth" && truth.empty()) return cli.fail(data + ": --poses truth needs a ground truth", 2);
  std::optional<dm::Cloud> reference_cloud;
  if (!reference.empty()) {
    auto r = dm::readCloud(reference);
    if (!r) return cli.fail(r.error(), 1);
    reference_cloud = std::move(r.value());
  }
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) return cli.fail("cannot create " + out + ": " + ec.message(), 1);

  auto created = dm::DenseMap::create(d.camera(), cfg.dense);
  if (!created) return cli.fail(created.error(), 2);
  dm::DenseMap& map = **created;
  std::unique_ptr<ss::StereoSlam> slam;
  if (poses == "slam") {
    auto s = ss::StereoSlam::create(d.camera(), cfg.slam);
    if (!s) return cli.fail(s.error(), 1);
    slam = std::move(s.value());
    // The map in the reference's frame: ICP then only corrects the drift.
    if (const auto frame0 = d.frame(0); frame0 && !truth.empty())
      if (const auto T0 = trueAt(truth, frame0->stamp_ns)) slam->setInitialPose(*T0);
  }

  const std::size_t n =
      max_frames > 0 ? std::min<std::size_t>(d.size(), static_cast<std::size_t>(max_frames)) : d.size();
  double slam_s = 0, fuse_s = 0;
  int keyframes = 0, lost = 0, loops = 0;
  const auto start = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < n; ++i) {
    auto pair = d.frame(i);
    if (!pair) return cli.fail(pair.error(), 1);
    std::optional<pp::Pose> pose;
    int id = static_cast<int>(i);
    cv::Mat disparity;
    if (slam) {
      const auto t0 = std::chrono::steady_clock::now();
      auto r = slam->process(pair->stamp_ns, pair->left, pair->right);
      slam_s += seconds(t0);
      if (!r) return cli.fail("frame " + std::to_string(i) + ": " + r.error(), 1);
      if (r->state == ss::TrackingState::kLost) ++lost;
      if (r->loop_closed) ++loops;
      if (r->keyframe) {
        id = r->keyframe_id;
        pose = slam->map().keyframe(id).T_map_cam;
        disparity = r->disparity;
      }
    } else if (i % static_cast<std::size_t>(every) == 0) {
      pose = trueAt(truth, pair->stamp_ns);
    }
    if (!pose) continue;
    const auto t0 = std::chrono::steady_clock::now();
    if (disparity.empty()) disparity = ss::computeDisparity(pair->left, pair->right, cfg.slam.disparity);
    const auto added = map.addKeyframe(id, *pose, pair->left, pair->right, disparity, cfg.slam.disparity);
    if (!added) return cli.fail("frame " + std::to_string(i) + ": " + added.error(), 1);
    if (slam) {
      std::map<int, pp::Pose> moved;
      for (const ss::Keyframe& k : slam->map().keyframes()) moved.emplace(k.id, k.T_map_cam);
      map.updatePoses(moved, false);
    }
    fuse_s += seconds(t0);
    ++keyframes;
    if (!quiet && keyframes % 10 == 0)
      std::fprintf(stderr, "frame %zu/%zu: %d keyframes, %zu voxels\n", i + 1, n, keyframes,
                   map.voxels().occupiedCount());
  }
  if (slam) {  // the final poses, after every loop closure, for the voxels and the OctoMap
    std::map<int, pp::Pose> final_poses;
    for (const ss::Keyframe& k : slam->map().keyframes()) final_poses.emplace(k.id, k.T_map_cam);
    map.updatePoses(final_poses, true);
  }
  const double total_s = seconds(start);
  if (map.empty()) return cli.fail("no keyframe was fused", 1);

  std::ostringstream report;
  report << "dense_map_eval on " << d.name() << " (" << n << " frames, poses " << poses << ")\n";
  char line[512];
  std::snprintf(
      line, sizeof line,
      "keyframes fused %d, dense points %zu, fused voxels %zu (%.3f m, seen >= %d times), OctoMap leaves %zu, "
      "memory %.1f MB\n",
      keyframes, map.pointCount(), map.voxels().occupiedCount(), cfg.dense.voxels.resolution_m,
      cfg.dense.voxels.min_hits, map.octomap() ? map.octomap()->occupiedCount() : 0,
      1e-6 * static_cast<double>(map.memoryBytes()));
  report << line;
  if (slam) {
    std::snprintf(line, sizeof line, "SLAM: %d frames lost, %d loops closed, %.1f ms per frame\n", lost, loops,
                  1e3 * slam_s / static_cast<double>(n));
    report << line;
  }
  std::snprintf(line, sizeof line, "fusion: %.1f ms per keyframe (filter, points, voxels, OctoMap); run %.1f s\n",
                1e3 * fuse_s / keyframes, total_s);
  report << line;

  // Files: the map, the DEM and its hillshade.
  for (const char* name : {"dense_map.ply", "dense_map.ot"})
    if (const pp::Status s = map.save((fs::path(out) / name).string()); !s) return cli.fail(s.error(), 1);
  const auto dem = map.dem();
  if (!dem) return cli.fail(dem.error(), 1);
  const auto files = dm::writeDem(*dem, out, cfg.dense.dem.sun_azimuth_deg, cfg.dense.dem.sun_elevation_deg);
  if (!files) return cli.fail(files.error(), 1);
  std::snprintf(line, sizeof line, "DEM: %dx%d cells of %.2f m, %d with data: %s, %s\n", dem->max.height.cols,
                dem->max.height.rows, dem->max.cell_m, dem->cellsWithData(), files->dem_path.c_str(),
                files->hillshade_path.c_str());
  report << line;

  if (reference_cloud) {
    dm::MapEvaluationOptions options;
    options.icp = !no_icp;
    const auto evaluation = dm::evaluateMap(map.occupied(), *reference_cloud, options);
    if (!evaluation) return cli.fail(evaluation.error(), 1);
    report << dm::formatReport(*evaluation, options);
    const std::string view = (fs::path(out) / "errors_top_view.png").string();
    if (!cv::imwrite(view, dm::errorTopView(*evaluation, cell_m, max_error_m)))
      return cli.fail("cannot write " + view, 1);
    const bool met = evaluation->rmse_m <= bar_m;
    std::snprintf(line, sizeof line, "map RMSE %.4f m after %s against %s: bar %.2f m %s\n", evaluation->rmse_m,
                  no_icp ? "no alignment" : "ICP", reference.c_str(), bar_m, met ? "MET" : "NOT met");
    report << line << "error top view: " << view << "\n";
  }
  std::fputs(report.str().c_str(), stdout);
  std::ofstream((fs::path(out) / "report.txt").string()) << report.str();
  return 0;
}

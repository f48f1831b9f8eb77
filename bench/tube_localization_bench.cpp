// tube_localization_bench: one localization of a 1224x1024 Fetch pair against a cached reference
// on one thread (the node's work per pair: SIFT on both images, circular matching, RANSAC, Ceres,
// Eq. 5), against SIFT detection on one of its images in the same process, with glibc's heap
// defaults and with the heap kept (common/memory.h), and its parts; then the all-pairs throughput
// on seven views of a dense depot (1 m from the tube, view angles 60 to 120 degrees).
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <limits>

#include <opencv2/core/utility.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "bench_util.h"
#include "planetary_perception/common/camera_info_io.h"
#include "planetary_perception/common/cli.h"
#include "planetary_perception/common/labels.h"
#include "planetary_perception/common/memory.h"
#include "planetary_perception/common/tube_error.h"
#include "planetary_perception/tube_localization/localizer.h"
#include "planetary_perception/world/renderer.h"
#include "planetary_perception/world/rigs.h"

namespace pp = planetary_perception;
namespace tl = planetary_perception::tube_localization;
namespace w = planetary_perception::world;
using pp::bench::median;
using pp::bench::seconds;

namespace {

struct View {
  pp::Pose T_map_cam;
  w::Renderer::StereoPair pair;
};

}  // namespace

int main(int argc, char** argv) {
  int repeats = 5;
  std::string work;
  pp::CommandLine cli("tube_localization_bench",
                      "Times one localization at 1224x1024 against a cached reference on one thread, against\n"
                      "SIFT detection, and the all-pairs throughput on seven views of a dense synthetic depot.");
  cli.option("repeats", repeats, "timed repeats");
  cli.option("work", work, "folder for the temporary depot map (default: a temporary folder)");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  if (repeats < 1) return cli.fail("--repeats must be at least 1", 2);
  cv::setNumThreads(1);

  const w::Scene scene = w::generateScene(w::SceneConfig::depot(true, 1));
  const w::Renderer renderer(scene);
  const pp::StereoCamera rig = w::makeStereo(*w::rigSpec("grasshopper"), 0.5);
  const Eigen::Vector3d tube = scene.T_map_tube->translation();
  std::vector<View> views;
  for (const double angle : {60, 70, 80, 90, 100, 110, 120}) {
    const double a = angle * M_PI / 180;
    const pp::Pose T = w::lookAt(tube + Eigen::Vector3d(std::cos(a), -std::sin(a), 1.6), tube);
    views.push_back({T, renderer.renderStereo(rig, T, *w::Lighting::lab("all"), {})});
  }
  const auto rock = [](const cv::Mat& labels) { return cv::Mat(labels == pp::labels::kRock); };

  // A depot map of one reference (the 80-degree view), its features cached on disk.
  const std::string folder =
      work.empty()
          ? (std::filesystem::temp_directory_path() / ("pp_bench_depot_" + std::to_string(::getpid()))).string()
          : work;
  std::filesystem::create_directories(folder);
  tl::DepotMap map;
  map.folder = folder;
  tl::DepotReference ref{"ref", "l.png", "r.png", "ml.png", "mr.png", "cl.yaml", "cr.yaml", {}, {}, views[2].T_map_cam};
  cv::imwrite(map.path(ref.left), views[2].pair.left.image);
  cv::imwrite(map.path(ref.right), views[2].pair.right.image);
  cv::imwrite(map.path(ref.mask_left), rock(views[2].pair.left.labels));
  cv::imwrite(map.path(ref.mask_right), rock(views[2].pair.right.labels));
  const auto infos = w::stereoCameraInfo(rig, "grasshopper");
  pp::writeCameraInfoYaml(infos.first, map.path(ref.camera_info_left));
  pp::writeCameraInfoYaml(infos.second, map.path(ref.camera_info_right));
  map.references.push_back(ref);
  map.tubes.push_back({"0", *scene.T_map_tube});
  if (auto s = tl::saveDepotMap(map); !s) return cli.fail(s.error(), 1);
  auto loaded = tl::loadDepotMap(folder);
  if (!loaded) return cli.fail(loaded.error(), 1);
  tl::LocalizerOptions options;
  options.iterative = false;
  double create_first = 0, create_cached = 0;
  std::optional<tl::Localizer> localizer;
  create_first = seconds([&] { localizer.emplace(*tl::Localizer::create(*loaded, options)); });
  create_cached = seconds([&] { localizer.emplace(*tl::Localizer::create(*loaded, options)); });

  const View& q = views[3];  // the 90-degree view
  const tl::StereoObservation obs{q.pair.left.image, q.pair.right.image, rock(q.pair.left.labels),
                                  rock(q.pair.right.labels)};
  cv::Mat grey;
  cv::cvtColor(q.pair.left.image, grey, cv::COLOR_BGR2GRAY);
  auto sift = cv::SIFT::create();
  std::vector<cv::KeyPoint> kp;
  pp::Result<tl::Localization> loc = localizer->localize(rig, obs, q.T_map_cam);
  if (!loc) return cli.fail("the benchmark pair did not localize: " + loc.error(), 1);
  // SIFT detection and localization, first with glibc's heap defaults, then with the heap kept
  // (what the node and the tools run with).
  const auto timeBoth = [&](double& sift_ms, double& loc_ms) {
    std::vector<double> sift_s, loc_s;
    for (int i = 0; i < repeats; ++i) sift_s.push_back(seconds([&] { sift->detect(grey, kp); }));
    for (int i = 0; i < repeats; ++i)
      loc_s.push_back(seconds([&] { loc = localizer->localize(rig, obs, q.T_map_cam); }));
    sift_ms = 1e3 * median(sift_s), loc_ms = 1e3 * median(loc_s);
  };
  double sift_default_ms = 0, loc_default_ms = 0, sift_ms = 0, loc_ms = 0;
  timeBoth(sift_default_ms, loc_default_ms);
  const bool kept = pp::keepFreedMemory();
  timeBoth(sift_ms, loc_ms);
  const pp::Pose truth = q.T_map_cam.inverse() * *scene.T_map_tube;
  const double error_mm = 1e3 * (loc->tubes[0].T_cam_tube.translation() - truth.translation()).norm();
  std::printf("tube_localization_bench (one thread, dense synthetic depot, 1224x1024, median of %d)\n", repeats);
  std::printf("  SIFT detection, one image, baseline:        %7.1f ms  (%zu keypoints)\n", sift_ms, kp.size());
  std::printf(
      "  one localization against a cached reference: %7.1f ms  ratio to SIFT %.2f  (%d inliers, tube error "
      "%.2f mm)\n",
      loc_ms, loc_ms / sift_ms, loc->motion.inliers, error_mm);
  std::printf("  with glibc's heap defaults (heap %s after them): SIFT %.1f ms, localization %.1f ms (%.2f x kept)\n",
              kept ? "kept" : "NOT kept", sift_default_ms, loc_default_ms, loc_default_ms / loc_ms);

  // Its parts: SIFT on both images, the circular matching (against OpenCV's brute-force matcher
  // on the same two image pairs, both ways), RANSAC and Ceres.
  const tl::StereoFeatures reference =
      tl::detectStereoFeatures(views[2].pair.left.image, views[2].pair.right.image, rock(views[2].pair.left.labels),
                               rock(views[2].pair.right.labels));
  tl::StereoFeatures query;
  std::vector<tl::CircularMatch> matches;
  std::vector<double> detect_part, match_part, motion_part, whole_part, bf_part;
  for (int i = 0; i < repeats; ++i) {
    detect_part.push_back(
        seconds([&] { query = tl::detectStereoFeatures(obs.left, obs.right, obs.mask_left, obs.mask_right); }));
    match_part.push_back(seconds([&] { matches = tl::circularMatches(reference, query); }));
    motion_part.push_back(seconds([&] { (void)tl::estimateMotion(rig, reference, rig, query, matches); }));
    whole_part.push_back(seconds([&] { (void)tl::matchAndEstimateMotion(rig, reference, rig, query); }));
    bf_part.push_back(seconds([&] {
      std::vector<std::vector<cv::DMatch>> knn;
      for (const auto* a : {&reference.left, &reference.right}) {
        const auto* b = a == &reference.left ? &query.left : &query.right;
        cv::BFMatcher(cv::NORM_L2).knnMatch(a->descriptors, b->descriptors, knn, 2);
        cv::BFMatcher(cv::NORM_L2).knnMatch(b->descriptors, a->descriptors, knn, 2);
      }
    }));
  }
  std::printf(
      "  its parts: SIFT on both images %.1f ms (%zu, %zu keypoints), circular matching %.1f ms (%zu matches; "
      "OpenCV's knnMatch both ways on the two image pairs alone %.1f ms, %.1f x), RANSAC and Ceres %.1f ms; "
      "all of it after SIFT, guided passes included, %.1f ms\n",
      1e3 * median(detect_part), query.left.keypoints.size(), query.right.keypoints.size(), 1e3 * median(match_part),
      matches.size(), 1e3 * median(bf_part), median(bf_part) / median(match_part), 1e3 * median(motion_part),
      1e3 * median(whole_part));
  std::printf("  reference features: computed and cached %.0f ms, loaded from the cache %.0f ms\n", 1e3 * create_first,
              1e3 * create_cached);

  // A pair whose plain features give a weak motion also tries the light channel: its cost, forced
  // here on the same pair.
  tl::LocalizerOptions weak = options;
  weak.light_channel.below_inliers = std::numeric_limits<int>::max();
  const auto both_channels = tl::Localizer::create(*loaded, weak);
  if (!both_channels) return cli.fail(both_channels.error(), 1);
  std::vector<double> light_s;
  for (int i = 0; i < repeats; ++i)
    light_s.push_back(seconds([&] { (void)both_channels->localize(rig, obs, q.T_map_cam); }));
  std::printf(
      "  one localization that tries the light channel too (a weak first motion): %.1f ms, ratio to SIFT %.2f\n",
      1e3 * median(light_s), 1e3 * median(light_s) / sift_ms);

  // All ordered pairs of the seven views: features once per view, then matching and motion.
  std::vector<tl::StereoFeatures> features(views.size());
  const double detect_s = seconds([&] {
    for (std::size_t k = 0; k < views.size(); ++k)
      features[k] = tl::detectStereoFeatures(views[k].pair.left.image, views[k].pair.right.image,
                                             rock(views[k].pair.left.labels), rock(views[k].pair.right.labels));
  });
  int pairs = 0, successes = 0;
  double worst_mm = 0;
  const double pairs_s = seconds([&] {
    for (std::size_t i = 0; i < views.size(); ++i)
      for (std::size_t j = 0; j < views.size(); ++j) {
        if (i == j) continue;
        ++pairs;
        const auto m = tl::matchAndEstimateMotion(rig, features[i], rig, features[j]);
        if (!m) continue;
        ++successes;
        const auto e = pp::tubeErrorFromEstimate(views[i].T_map_cam, views[j].T_map_cam, m->T_i_j, *scene.T_map_tube);
        worst_mm = std::max(worst_mm, 1e3 * e.translation_m);
      }
  });
  std::printf(
      "  all pairs of 7 views (60-120 deg, 1 m): features %.2f s per view, %.1f pairs/s after that "
      "(%d of %d succeed, worst tube error %.2f mm)\n",
      detect_s / views.size(), pairs / pairs_s, successes, pairs, worst_mm);
  if (work.empty()) std::filesystem::remove_all(folder);
  return 0;
}

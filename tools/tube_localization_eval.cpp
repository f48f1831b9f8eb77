// tube_localization_eval: terrain-relative localization between the captures of a capture dataset
// (the tube-localization paper's Section 7), rock features only, with the tube error of Eq. 13.
// Rock masks are the dataset's labels (exact, as operators would segment the Mars 2020 images).
#include <atomic>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <thread>

#include <opencv2/imgcodecs.hpp>

#include "planetary_perception/common/cli.h"
#include "planetary_perception/common/labels.h"
#include "planetary_perception/common/progress.h"
#include "planetary_perception/common/tube_error.h"
#include "planetary_perception/tube_localization/stereo_motion.h"
#include "planetary_perception/world/capture_grid.h"

namespace pp = planetary_perception;
namespace tl = planetary_perception::tube_localization;

int main(int argc, char** argv) {
  std::string data, reference, csv;
  int jobs = 2;
  pp::CommandLine cli("tube_localization_eval",
                      "Localizes captures of a capture dataset against a reference capture (or every capture\n"
                      "against every other of its scene) from rock features, and scores the tube error of the\n"
                      "paper's Eq. 13: translation [mm], rotation [deg], success (at least 6 matches).");
  cli.option("data", data, "capture dataset folder (world_capture_grid)", true);
  cli.option("reference", reference, "id of the reference capture (default: all ordered pairs of a scene)");
  cli.option("csv", csv, "write one line per pair here");
  cli.option("jobs", jobs, "parallel threads");
  tl::FeatureOptions fo;
  tl::MatchOptions mo;
  tl::MotionOptions so;
  cli.option("contrast", fo.contrast_threshold, "SIFT contrast threshold");
  cli.option("ratio", mo.ratio, "Lowe's ratio on every matching leg");
  cli.option("inlier-px", so.inlier_px, "RANSAC inlier threshold [px]");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  if (jobs < 1) return cli.fail("--jobs must be at least 1", 2);
  const auto ds = pp::world::loadCaptureDataset(data);
  if (!ds) return cli.fail(ds.error(), 2);
  const auto& caps = ds->captures;

  // Features once per capture.
  std::vector<tl::StereoFeatures> features(caps.size());
  for (std::size_t k = 0; k < caps.size(); ++k) {
    const cv::Mat l = cv::imread(ds->path(caps[k].left), cv::IMREAD_UNCHANGED);
    const cv::Mat r = cv::imread(ds->path(caps[k].right), cv::IMREAD_UNCHANGED);
    const cv::Mat ll = cv::imread(ds->path(caps[k].labels_left), cv::IMREAD_GRAYSCALE);
    const cv::Mat lr = cv::imread(ds->path(caps[k].labels_right), cv::IMREAD_GRAYSCALE);
    if (l.empty() || r.empty() || ll.empty() || lr.empty())
      return cli.fail(caps[k].id + ": cannot read its images and labels", 1);
    features[k] = tl::detectStereoFeatures(l, r, ll == pp::labels::kRock, lr == pp::labels::kRock, fo);
  }
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  for (std::size_t i = 0; i < caps.size(); ++i)
    for (std::size_t j = 0; j < caps.size(); ++j)
      if (i != j && caps[i].density == caps[j].density && (reference.empty() || caps[i].id == reference))
        pairs.push_back({i, j});
  if (pairs.empty()) return cli.fail(reference.empty() ? "no pairs" : "no capture '" + reference + "'", 2);

  struct Row {
    int matches = 0, inliers = 0;
    bool ok = false;
    double mm = 0, deg = 0, rms = 0;
    std::string why;
  };
  std::vector<Row> rows(pairs.size());
  std::atomic<std::size_t> next{0};
  pp::Progress progress(pairs.size(), "pairs");
  std::mutex progress_mutex;
  auto work = [&] {
    for (std::size_t p; (p = next++) < pairs.size();) {
      const auto [i, j] = pairs[p];
      const auto& ci = ds->rigs.at(caps[i].rig);
      const auto& cj = ds->rigs.at(caps[j].rig);
      const auto cam_i = pp::StereoCamera::fromCameraInfo(ci.left, ci.right);
      const auto cam_j = pp::StereoCamera::fromCameraInfo(cj.left, cj.right);
      Row& row = rows[p];
      const auto matches = tl::circularMatches(features[i], features[j], mo);
      row.matches = static_cast<int>(matches.size());
      const auto m = tl::estimateMotion(*cam_i, features[i], *cam_j, features[j], matches, so);
      if (m) {
        const auto& scene = ds->scenes.at(caps[i].density);
        const auto e = pp::tubeErrorFromEstimate(caps[i].T_map_cam, caps[j].T_map_cam, m->T_i_j, scene.T_map_tube);
        row = {m->matches, m->inliers, true, 1e3 * e.translation_m, e.rotation_rad * 180 / M_PI, m->rms_px, ""};
      } else {
        row.why = m.error();
      }
      std::lock_guard<std::mutex> lock(progress_mutex);
      progress.advance();
    }
  };
  std::vector<std::thread> threads;
  for (int t = 0; t < jobs; ++t) threads.emplace_back(work);
  for (auto& t : threads) t.join();
  progress.finish();

  std::ofstream out;
  if (!csv.empty()) {
    out.open(csv);
    if (!out) return cli.fail(csv + ": cannot write", 1);
    out << "reference,query,success,matches,inliers,rms_px,tube_translation_mm,tube_rotation_deg,reason\n";
  }
  int successes = 0;
  double worst = 0;
  std::string worst_pair;
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    const Row& r = rows[p];
    const auto& [i, j] = pairs[p];
    if (out)
      out << caps[i].id << ',' << caps[j].id << ',' << r.ok << ',' << r.matches << ',' << r.inliers << ',' << r.rms
          << ',' << r.mm << ',' << r.deg << ",\"" << r.why << "\"\n";
    if (!r.ok) continue;
    ++successes;
    if (r.mm > worst) worst = r.mm, worst_pair = caps[i].id + " -> " + caps[j].id;
  }
  std::printf("tube_localization_eval: %zu pairs, %d succeeded (%.1f %%), worst tube translation error %.2f mm (%s)\n",
              pairs.size(), successes, 100.0 * successes / pairs.size(), worst, worst_pair.c_str());
  return 0;
}

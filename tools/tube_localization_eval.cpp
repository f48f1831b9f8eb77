// tube_localization_eval: the all-pairs benchmark of the tube-localization paper (Section 7) over a
// capture dataset. Every ordered pair of captures of a scene (or of a slice: filters, and --vary
// to hold every other configuration fixed), rock features only, the tube error of Eq. 13; CSV,
// error-table PNGs like the paper's Figs. 6 to 12, the success rate and the worst translation
// error. --shard k/N runs every N-th pair, --merge makes one report of the shards' CSV files.
// Rock masks are the dataset's labels (exact, as operators would segment the Mars 2020 images).
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include <opencv2/imgcodecs.hpp>

#include "planetary_perception/common/cli.h"
#include "planetary_perception/common/labels.h"
#include "planetary_perception/common/memory.h"
#include "planetary_perception/common/progress.h"
#include "planetary_perception/common/tube_error.h"
#include "planetary_perception/tube_localization/benchmark.h"
#include "planetary_perception/tube_localization/localizer.h"
#include "planetary_perception/tube_localization/stereo_motion.h"
#include "planetary_perception/world/capture_grid.h"

namespace pp = planetary_perception;
namespace tl = planetary_perception::tube_localization;
using pp::world::Capture;

namespace {

const std::vector<std::string> kFields{"distance", "angle", "height", "light", "rig", "condition"};

std::string number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", v);
  return text;
}

std::string fieldValue(const Capture& c, const std::string& field) {
  if (field == "distance") return "d" + number(c.distance_m);
  if (field == "angle") return "a" + number(c.angle_deg);
  if (field == "height") return "h" + number(c.height_m);
  if (field == "light") return c.light;
  if (field == "condition") return c.condition;
  return c.rig;
}

/// The values of the given fields, joined: a table axis label or a group key.
std::string label(const Capture& c, const std::vector<std::string>& fields) {
  std::string s;
  for (const auto& f : fields) s += (s.empty() ? "" : " ") + fieldValue(c, f);
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  std::string data, reference, csv, shard_text, tables, from = "any";
  std::vector<std::string> vary = kFields, merge;
  pp::world::CaptureFilter slice;
  int jobs = 2;
  double max_mm = 10;
  pp::CommandLine cli("tube_localization_eval",
                      "The all-pairs benchmark of the tube-localization paper (Section 7) on a capture dataset:\n"
                      "every ordered pair of captures of a scene, or of a slice, localized from rock features,\n"
                      "scored by the tube error of Eq. 13 (translation [mm], rotation [deg]) and success (at\n"
                      "least 6 matches). Writes CSV and error tables; shards and merges.");
  cli.option("data", data, "capture dataset folder (world_capture_grid)", true);
  cli.option("reference", reference, "id of the one reference capture (default: every capture in turn)");
  cli.option("densities", slice.densities, "slice: rock densities (default: all)");
  cli.option("distances", slice.distances_m, "slice: distances from the tube [m]");
  cli.option("angles", slice.angles_deg, "slice: view angles [deg]");
  cli.option("heights", slice.heights_m, "slice: camera heights [m]");
  cli.option("lights", slice.lights, "slice: lighting settings");
  cli.option("rigs", slice.rigs, "slice: camera rigs");
  cli.option("conditions", slice.conditions, "slice: scene conditions (clean, tube_half_buried, tube_buried, dusty)");
  cli.option("vary", vary,
             "configurations that may differ within a pair (distance, angle, height, light, rig, condition)");
  cli.option("from", from, "condition of the references: any, or one (e.g. clean: Mars 2020 saw the depot clean)");
  cli.option("shard", shard_text, "run only pairs k, k + N, k + 2N, ... of the slice (k/N, k from 0)");
  cli.option("merge", merge, "do not localize: report on these CSV files of earlier runs or shards");
  cli.option("csv", csv, "write one line per pair here");
  cli.option("tables", tables, "write one error-table PNG per group of fixed configurations into this folder");
  cli.option("max-mm", max_mm, "top of the error tables' colour scale [mm]");
  cli.option("jobs", jobs, "parallel threads");
  tl::FeatureOptions fo;
  tl::MatchOptions mo;
  tl::MotionOptions so;
  cli.option("max-features", fo.max_features, "SIFT features per image, strongest first (0: all)");
  cli.option("contrast", fo.contrast_threshold, "SIFT contrast threshold");
  cli.option("preprocess", fo.preprocess, "before SIFT: none, clahe, local_contrast or log_highpass");
  cli.option("local-sigma", fo.local_sigma_px, "local_contrast and log_highpass window [px]");
  cli.option("ratio", mo.ratio, "Lowe's ratio on every matching leg");
  cli.option("inlier-px", so.inlier_px, "RANSAC inlier threshold [px]");
  cli.option("guided-radii", so.guided_radii_px, "radii of the guided passes after the circular matches' motion [px]");
  cli.option("seeded-min-inliers", so.seeded_min_inliers,
             "guided inliers a motion seeded by too few circular matches needs (0: no seeding)");
  tl::LightChannelOptions lc;
  bool no_light = false;
  cli.option("light-sigma", lc.local_sigma_px, "the light channel's log_highpass window [px]");
  cli.option("light-below-inliers", lc.below_inliers, "try the light channel below this many inliers");
  cli.option("light-min-inliers", lc.min_inliers, "keep the light channel's motion only with this many inliers");
  cli.flag("no-light-channel", no_light, "plain features only");
  bool paper = false;
  cli.flag("paper", paper, "the paper's method alone: circular matches, no guided passes, no light channel");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  pp::keepFreedMemory();  // SIFT's scale space, reused from image to image
  if (paper) so.guided_radii_px.clear();
  lc.enabled = !no_light && !paper;
  if (jobs < 1) return cli.fail("--jobs must be at least 1", 2);
  if (!(max_mm > 0)) return cli.fail("--max-mm must be positive", 2);
  tl::LocalizerOptions checked;  // the node's checks of the same options
  checked.features = fo, checked.matching = mo, checked.motion = so, checked.light_channel = lc;
  if (const std::string p = checked.problem(); !p.empty()) return cli.fail(p, 2);
  for (const auto& v : vary)
    if (std::find(kFields.begin(), kFields.end(), v) == kFields.end())
      return cli.fail("--vary: '" + v + "' is not one of distance, angle, height, light, rig, condition", 2);
  std::pair<int, int> shard{0, 1};
  if (!shard_text.empty()) {
    const auto s = tl::parseShard(shard_text);
    if (!s) return cli.fail("--shard '" + shard_text + "' is not k/N with 0 <= k < N", 2);
    shard = *s;
  }
  if (!merge.empty() && !shard_text.empty()) return cli.fail("--merge and --shard exclude each other", 2);
  const auto ds = pp::world::loadCaptureDataset(data);
  if (!ds) return cli.fail(ds.error(), 2);

  // The slice and its pairs.
  std::vector<const Capture*> caps;
  for (const auto& c : ds->captures)
    if (slice.matches(c)) caps.push_back(&c);
  std::vector<std::string> fixed;
  for (const auto& f : kFields)
    if (std::find(vary.begin(), vary.end(), f) == vary.end()) fixed.push_back(f);
  std::vector<std::pair<const Capture*, const Capture*>> pairs;
  for (const Capture* i : caps)
    for (const Capture* j : caps)
      if (i != j && i->density == j->density && (reference.empty() || i->id == reference) &&
          (from == "any" || i->condition == from) && label(*i, fixed) == label(*j, fixed))
        pairs.push_back({i, j});
  if (pairs.empty())
    return cli.fail(reference.empty() ? "the slice has no pairs" : "no pairs with reference '" + reference + "'", 2);

  std::vector<tl::PairResult> results;
  if (!merge.empty()) {
    std::map<std::pair<std::string, std::string>, tl::PairResult> byPair;
    for (const auto& file : merge) {
      auto rows = tl::readPairCsv(file);
      if (!rows) return cli.fail(rows.error(), 1);
      for (auto& r : *rows) byPair[{r.reference, r.query}] = r;
    }
    std::size_t missing = 0;
    for (const auto& [i, j] : pairs) {
      const auto it = byPair.find({i->id, j->id});
      if (it == byPair.end())
        ++missing;
      else
        results.push_back(it->second);
    }
    if (missing)
      std::fprintf(stderr, "tube_localization_eval: %zu of the slice's %zu pairs are in none of the CSV files\n",
                   missing, pairs.size());
  } else {
    std::vector<std::pair<const Capture*, const Capture*>> mine;
    for (std::size_t p = 0; p < pairs.size(); ++p)
      if (static_cast<int>(p % shard.second) == shard.first) mine.push_back(pairs[p]);
    // Features once per capture of this shard's pairs.
    std::map<const Capture*, tl::StereoFeatures> features, light;
    for (const auto& [i, j] : mine) features[i], features[j];
    for (auto& [c, f] : features) {
      const cv::Mat l = cv::imread(ds->path(c->left), cv::IMREAD_UNCHANGED);
      const cv::Mat r = cv::imread(ds->path(c->right), cv::IMREAD_UNCHANGED);
      const cv::Mat ll =
          c->labels_left.empty() ? cv::Mat() : cv::imread(ds->path(c->labels_left), cv::IMREAD_GRAYSCALE);
      const cv::Mat lr =
          c->labels_right.empty() ? cv::Mat() : cv::imread(ds->path(c->labels_right), cv::IMREAD_GRAYSCALE);
      if (l.empty() || r.empty() || ll.empty() || lr.empty())
        return cli.fail(c->id + ": cannot read its images and labels (rock masks)", 1);
      f = tl::detectStereoFeatures(l, r, ll == pp::labels::kRock, lr == pp::labels::kRock, fo);
      if (lc.enabled)
        light[c] = tl::detectStereoFeatures(l, r, ll == pp::labels::kRock, lr == pp::labels::kRock, lc.features(fo));
    }
    results.resize(mine.size());
    std::atomic<std::size_t> next{0};
    pp::Progress progress(mine.size(), "pairs");
    std::mutex progress_mutex;
    auto work = [&] {
      for (std::size_t p; (p = next++) < mine.size();) {
        const auto [i, j] = mine[p];
        const auto& ri = ds->rigs.at(i->rig);
        const auto& rj = ds->rigs.at(j->rig);
        const auto cam_i = pp::StereoCamera::fromCameraInfo(ri.left, ri.right);
        const auto cam_j = pp::StereoCamera::fromCameraInfo(rj.left, rj.right);
        tl::PairResult& row = results[p];
        row.reference = i->id, row.query = j->id;
        std::vector<tl::CircularMatch> matches;
        const auto m = tl::matchAndEstimateMotion(
            *cam_i, features.at(i), *cam_j, features.at(j), lc,
            [&] {
              return std::pair<const tl::StereoFeatures*, const tl::StereoFeatures*>{&light.at(i), &light.at(j)};
            },
            mo, so, &matches);
        row.matches = static_cast<int>(matches.size());
        row.light_channel = m && m->light_channel;
        if (m) {
          const auto& scene = ds->scene(*j);  // the tube where the query sees it
          const auto e = pp::tubeErrorFromEstimate(i->T_map_cam, j->T_map_cam, m->T_i_j, scene.T_map_tube);
          row.success = true;
          row.inliers = m->inliers, row.rms_px = m->rms_px;
          row.translation_mm = 1e3 * e.translation_m, row.rotation_deg = e.rotation_rad * 180 / M_PI;
          const auto tube = tl::tubeInCamera(*m, i->T_map_cam, {"", scene.T_map_tube});
          row.sigma_mm = 1e3 * std::sqrt(tube.covariance.bottomRightCorner<3, 3>().trace());
        } else {
          row.reason = m.error();
        }
        std::lock_guard<std::mutex> lock(progress_mutex);
        progress.advance();
      }
    };
    std::vector<std::thread> threads;
    for (int t = 0; t < jobs; ++t) threads.emplace_back(work);
    for (auto& t : threads) t.join();
    progress.finish();
  }

  if (!csv.empty()) {
    std::ofstream out(csv);
    out << tl::pairCsvHeader() << '\n';
    for (const auto& r : results) out << tl::toCsvLine(r) << '\n';
    if (!out.flush()) return cli.fail(csv + ": cannot write", 1);
  }

  std::map<std::string, const Capture*> byId;
  for (const Capture* c : caps) byId[c->id] = c;
  if (!tables.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(tables, ec);
    if (ec) return cli.fail(tables + ": " + ec.message(), 1);
    // One table per scene and fixed configuration; axes: the varied configurations in capture order.
    std::map<std::string, std::vector<const tl::PairResult*>> groups;
    for (const auto& r : results)
      groups[byId.at(r.reference)->density + " " + label(*byId.at(r.reference), fixed)].push_back(&r);
    for (const auto& [group, rows] : groups) {
      std::vector<std::string> axis;
      for (const Capture* c : caps)
        if (c->density + " " + label(*c, fixed) == group &&
            std::find(axis.begin(), axis.end(), label(*c, vary)) == axis.end())
          axis.push_back(label(*c, vary));
      const auto index = [&](const std::string& l) {
        return static_cast<std::size_t>(std::find(axis.begin(), axis.end(), l) - axis.begin());
      };
      std::vector<std::vector<tl::TableCell>> cells(axis.size(), std::vector<tl::TableCell>(axis.size()));
      for (const tl::PairResult* r : rows) {
        tl::TableCell& cell = cells[index(label(*byId.at(r->reference), vary))][index(label(*byId.at(r->query), vary))];
        // Several pairs in one cell (e.g. a fixed reference against many): the worst counts.
        if (cell.evaluated && (!cell.success || (r->success && r->translation_mm <= cell.translation_mm))) continue;
        cell = {true, r->success, r->translation_mm};
      }
      std::string file = group;
      std::replace(file.begin(), file.end(), ' ', '_');
      const std::string path = tables + "/" + file + ".png";
      std::string title = group + " (rows: reference, columns: query; tube translation error [mm], grey: failure)";
      if (!cv::imwrite(path, tl::renderErrorTable(title, axis, axis, cells, max_mm)))
        return cli.fail(path + ": cannot write", 1);
    }
  }

  int successes = 0, from_light = 0, within_2 = 0, within_4 = 0, beyond_10 = 0;
  double worst = 0;
  std::string worst_pair;
  for (const auto& r : results) {
    if (!r.success) continue;
    ++successes;
    from_light += r.light_channel;
    within_2 += r.translation_mm <= 2, within_4 += r.translation_mm <= 4, beyond_10 += r.translation_mm > 10;
    if (r.translation_mm > worst) worst = r.translation_mm, worst_pair = r.reference + " -> " + r.query;
  }
  std::printf(
      "tube_localization_eval: %zu pairs%s, %d succeeded (%.1f %%), worst tube translation error %.2f mm%s%s%s\n",
      results.size(), shard.second > 1 ? (" (shard " + shard_text + ")").c_str() : "", successes,
      results.empty() ? 0.0 : 100.0 * successes / results.size(), worst, worst_pair.empty() ? "" : " (",
      worst_pair.c_str(), worst_pair.empty() ? "" : ")");
  if (successes)
    std::printf("tube_localization_eval: of the successes, %d within 2 mm, %d within 4 mm, %d beyond 10 mm\n", within_2,
                within_4, beyond_10);
  if (from_light) std::printf("tube_localization_eval: %d of the successes from the light channel\n", from_light);
  // The paper's success range: successes by the view angles' difference.
  std::vector<std::tuple<double, double, bool>> angles;
  for (const auto& r : results)
    angles.emplace_back(byId.at(r.reference)->angle_deg, byId.at(r.query)->angle_deg, r.success);
  if (const auto range = tl::successRange(angles); range.by_difference.size() > 1) {
    std::string line;
    for (const auto& [d, ns] : range.by_difference)
      line += " " + std::to_string(d) + "°: " + std::to_string(ns.second) + "/" + std::to_string(ns.first) + ",";
    line.pop_back();
    std::printf("tube_localization_eval: successes by view-angle difference:%s\n", line.c_str());
    if (range.every_up_to_deg >= 0)
      std::printf("tube_localization_eval: every pair up to %d° apart succeeds\n", range.every_up_to_deg);
    else
      std::printf("tube_localization_eval: not every pair of the closest view angles succeeds\n");
  }
  // Does the covariance flag the bad fits? Errors over their predicted 1-sigma.
  std::vector<double> z;
  int beyond = 0;
  for (const auto& r : results)
    if (r.success && r.sigma_mm > 0) z.push_back(r.translation_mm / r.sigma_mm), beyond += z.back() > 3;
  if (!z.empty()) {
    std::sort(z.begin(), z.end());
    std::printf(
        "tube_localization_eval: error over predicted 1-sigma: median %.2f, largest %.2f; %d of %zu beyond 3 sigma\n",
        z[z.size() / 2], z.back(), beyond, z.size());
  }
  return 0;
}

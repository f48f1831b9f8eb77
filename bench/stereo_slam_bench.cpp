// stereo_slam_bench: time per frame of the stereo SLAM on one core at the three sizes
// (752x480 as EuRoC, 484x366 as the paper's rover, 1241x376 as KITTI), on rendered sequences of the
// synthetic site, AKAZE (the paper's) and ORB, against the feature detection alone in the same
// process (the floor any feature-based tracker pays); and, on the real EuRoC clip when given, the
// same timing there.
#include <cstdio>
#include <numeric>

#include <opencv2/core/utility.hpp>

#include "bench_util.h"
#include "planetary_perception/common/cli.h"
#include "planetary_perception/stereo_slam/datasets.h"
#include "planetary_perception/stereo_slam/slam.h"
#include "planetary_perception/world/rigs.h"
#include "planetary_perception/world/scene.h"
#include "planetary_perception/world/sequence.h"

namespace pp = planetary_perception;
namespace ss = planetary_perception::stereo_slam;

namespace {

struct Frames {
  pp::StereoCamera camera;
  std::vector<cv::Mat> left, right;
  std::vector<std::int64_t> stamps;
};

// A rig of the given size with the construction camera's field of view and baseline.
pp::StereoCamera rigOfSize(int width, int height, double hfov_deg, double baseline_m) {
  const double f = 0.5 * width / std::tan(0.5 * hfov_deg * M_PI / 180.0);
  return pp::StereoCamera(pp::PinholeCamera(f, f, 0.5 * (width - 1), 0.5 * (height - 1), width, height), baseline_m,
                          0.5 * (width - 1));
}

Frames render(const pp::world::Scene& scene, const pp::StereoCamera& rig, int frames) {
  pp::world::SequenceConfig cfg;
  cfg.max_frames = frames;
  cfg.pan_every_m = 6;
  const auto plan = pp::world::planSequence(scene, cfg);
  if (!plan) throw std::runtime_error(plan.error());
  Frames out{rig, {}, {}, {}};
  const pp::world::Renderer renderer(scene);
  const pp::Status st = pp::world::renderSequence(
      renderer, rig, cfg, *plan, 2,
      [&](std::size_t, const pp::world::SequenceFrame& f, const pp::world::Renderer::StereoPair& p) {
        out.left.push_back(p.left.image);
        out.right.push_back(p.right.image);
        out.stamps.push_back(f.stamp_ns);
        return pp::okStatus();
      },
      false);
  if (!st) throw std::runtime_error(st.error());
  return out;
}

void time(const char* label, const Frames& frames, const std::string& features) {
  ss::SlamOptions o;
  o.features.type = features;
  auto slam = ss::StereoSlam::create(frames.camera, o);
  if (!slam) throw std::runtime_error(slam.error());
  std::vector<double> t, tf, ts, tt, tm;
  int tracked = 0, keyframes = 0;
  for (std::size_t i = 0; i < frames.left.size(); ++i) {
    const auto r = slam.value()->process(frames.stamps[i], frames.left[i], frames.right[i]);
    if (!r) throw std::runtime_error(r.error());
    t.push_back(r->seconds);
    tf.push_back(r->features_s);
    ts.push_back(r->stereo_s);
    tt.push_back(r->tracking_s);
    if (r->keyframe) tm.push_back(r->mapping_s + r->stereo_s);
    tracked += r->state == ss::TrackingState::kTracking;
    keyframes += r->keyframe;
  }
  // The floor: detection and description in both images, nothing else.
  const ss::FeatureExtractor ex(o.features);
  std::vector<double> d;
  for (std::size_t i = 0; i < frames.left.size(); i += 4)
    d.push_back(pp::bench::seconds([&] {
      ex.extract(frames.left[i]);
      ex.extract(frames.right[i]);
    }));
  const double mean = std::accumulate(t.begin(), t.end(), 0.0) / t.size();
  const double med = pp::bench::median(t), det = pp::bench::median(d);
  std::printf("%-26s %-6s %4dx%-4d %5zu %8.1f %8.1f %8.1f %7.1f %7.1f %6.2f %5d %4.0f%%  %6.1f %6.1f %6.1f %6.1f\n",
              label, features.c_str(), frames.camera.left().width(), frames.camera.left().height(), t.size(), 1e3 * med,
              1e3 * mean, 1e3 * *std::max_element(t.begin(), t.end()), 1.0 / mean, 1e3 * det, med / det, keyframes,
              100.0 * tracked / t.size(), 1e3 * pp::bench::median(tf), 1e3 * pp::bench::median(ts),
              1e3 * pp::bench::median(tt), tm.empty() ? 0.0 : 1e3 * pp::bench::median(tm));
}

}  // namespace

int main(int argc, char** argv) {
  int frames = 60;
  std::string euroc;
  pp::CommandLine cli("stereo_slam_bench",
                      "Times the stereo SLAM per frame on one core (cv::setNumThreads(1)) on rendered sequences of\n"
                      "the synthetic site at 752x480 (EuRoC), 484x366 (the construction-mapping rover) and 1241x376\n"
                      "(KITTI), with AKAZE and ORB; the ratio is against feature detection alone on the same frames.");
  cli.option("frames", frames, "frames per sequence");
  cli.option("euroc", euroc, "also time the real EuRoC clip in this folder (e.g. ../shared/data/euroc_v1_01_micro)");
  bool skip_synthetic = false;
  cli.flag("skip-synthetic", skip_synthetic, "time only the --euroc folder");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  if (frames < 5) return cli.fail("--frames must be >= 5", 2);
  cv::setNumThreads(1);
  try {
    const pp::world::Scene scene =
        pp::world::generateScene(skip_synthetic ? pp::world::SceneConfig{} : pp::world::SceneConfig::site(1));
    std::printf(
        "stereo_slam_bench: one core; times per stereo frame [ms] (tracking, and keyframes with their\n"
        "dense disparity and local bundle adjustment); ratio = median / feature detection alone\n");
    std::printf("%-26s %-6s %-9s %5s %8s %8s %8s %7s %7s %6s %5s %5s  %6s %6s %6s %6s\n", "sequence", "feat", "size",
                "n", "median", "mean", "max", "Hz", "detect", "ratio", "kf", "track", "feat", "stereo", "track", "kf");
    const struct {
      const char* label;
      int w, h;
      double hfov, baseline;
    } sizes[] = {{"synthetic EuRoC-sized", 752, 480, 66, 0.11},
                 {"synthetic rover (paper)", 484, 366, 66, 0.20},
                 {"synthetic KITTI-sized", 1241, 376, 82, 0.54}};
    for (const auto& s : sizes) {
      if (skip_synthetic) break;
      const Frames f = render(scene, rigOfSize(s.w, s.h, s.hfov, s.baseline), frames);
      for (const char* type : {"akaze", "orb"}) time(s.label, f, type);
    }
    if (!euroc.empty()) {
      auto data = ss::openDataset(euroc);
      if (!data) return cli.fail(data.error(), 1);
      Frames f{data.value()->camera(), {}, {}, {}};
      for (std::size_t i = 0; i < data.value()->size(); ++i) {
        auto im = data.value()->frame(i);
        if (!im) return cli.fail(im.error(), 1);
        f.left.push_back(im->left);
        f.right.push_back(im->right);
        f.stamps.push_back(im->stamp_ns);
      }
      for (const char* type : {"akaze", "orb"}) time("real EuRoC V1_01 micro", f, type);
    }
  } catch (const std::exception& e) {
    return cli.fail(e.what(), 1);
  }
  return 0;
}

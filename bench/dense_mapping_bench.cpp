// dense_mapping_bench: the costs of dense mapping per keyframe on one core, on a rendered sequence
// of the synthetic site: (a) dense disparity (SGBM hh4, BM) and its confidence filter at 484x366
// (the construction rover) and 752x480 (EuRoC-sized); (b) disparity to points, at stride 2 (the
// node's default) and 1 (every pixel); (c) insertion throughput of the voxel map and of the
// OctoMap, ray-cast per point (octomap_server's way, the baseline) and discretised, on the same
// clouds, at both strides; (d) memory per square metre of mapped ground (stride 2).
#include <cstdio>
#include <set>
#include <utility>

#include <opencv2/core/utility.hpp>

#include "bench_util.h"
#include "planetary_perception/common/cli.h"
#include "planetary_perception/dense_mapping/cloud.h"
#include "planetary_perception/dense_mapping/occupancy_map.h"
#include "planetary_perception/dense_mapping/voxel_map.h"
#include "planetary_perception/stereo_slam/disparity.h"
#include "planetary_perception/stereo_slam/features.h"
#include "planetary_perception/world/rigs.h"
#include "planetary_perception/world/scene.h"
#include "planetary_perception/world/sequence.h"

namespace pp = planetary_perception;
namespace dm = planetary_perception::dense_mapping;
namespace ss = planetary_perception::stereo_slam;

namespace {

struct Frames {
  pp::StereoCamera camera;
  std::vector<cv::Mat> left, right;
  std::vector<pp::Pose> T_map_left;
};

// The construction rig scaled to `width`, its rows cropped about the centre to `height`.
pp::StereoCamera constructionRig(int width, int height) {
  const auto spec = pp::world::rigSpec("construction");
  const pp::StereoCamera full = pp::world::makeStereo(*spec, static_cast<double>(width) / spec->width);
  const pp::PinholeCamera& c = full.left();
  const double top = 0.5 * (c.height() - height);
  return pp::StereoCamera(pp::PinholeCamera(c.fx(), c.fy(), c.cx(), c.cy() - top, width, height), full.baseline(),
                          full.right().cx());
}

// Keyframes 0.4 m apart (1 Hz at the rover's 0.4 m/s).
Frames render(const pp::world::Scene& scene, const pp::StereoCamera& rig, int frames) {
  pp::world::SequenceConfig cfg;
  cfg.rate_hz = 1.0;
  cfg.max_frames = frames;
  const auto plan = pp::world::planSequence(scene, cfg);
  if (!plan) throw std::runtime_error(plan.error());
  Frames out{rig, {}, {}, {}};
  const pp::world::Renderer renderer(scene);
  const pp::Status st = pp::world::renderSequence(
      renderer, rig, cfg, *plan, 2,
      [&](std::size_t, const pp::world::SequenceFrame& f, const pp::world::Renderer::StereoPair& p) {
        out.left.push_back(p.left.image);
        out.right.push_back(p.right.image);
        out.T_map_left.push_back(f.T_map_left());
        return pp::okStatus();
      },
      false);
  if (!st) throw std::runtime_error(st.error());
  return out;
}

double ms(double s) { return 1e3 * s; }

// Square metres under the voxels: distinct (x, y) cells at the resolution.
double footprintM2(const dm::Cloud& voxels, double res) {
  std::set<std::pair<long, long>> cells;
  for (const auto& p : voxels) cells.emplace(std::lround(p.x / res - 0.5), std::lround(p.y / res - 0.5));
  return static_cast<double>(cells.size()) * res * res;
}

struct Insertion {
  double seconds = 0;
  std::size_t points = 0;
};

// The fastest of `repeats` runs of all the clouds into a fresh map (on a shared machine the
// fastest is the least disturbed); map is left as the last run made it.
template <typename Map, typename Options, typename F>
Insertion timeInsertion(const std::vector<dm::Cloud>& clouds, int repeats, const Options& options, Map& map,
                        F&& insert) {
  Insertion best;
  for (int r = 0; r < repeats; ++r) {
    map = Map(options);
    Insertion run;
    for (std::size_t i = 0; i < clouds.size(); ++i) {
      run.seconds += pp::bench::seconds([&] { insert(map, i); });
      run.points += clouds[i].size();
    }
    if (r == 0 || run.seconds < best.seconds) best = run;
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  int frames = 8;
  int repeats = 3;
  double resolution = 0.05;
  pp::CommandLine cli(
      "dense_mapping_bench",
      "Times dense mapping per keyframe on one core (cv::setNumThreads(1)) on a rendered sequence of\n"
      "the synthetic site: disparity (SGBM hh4, BM, confidence filter) at 484x366 and 752x480, points\n"
      "from disparity at stride 2 (the node's default) and 1 (every pixel), insertion of both into the\n"
      "voxel map and the OctoMap (ray-cast per point as octomap_server, and discretised), and the\n"
      "maps' memory per square metre (stride 2).");
  cli.option("frames", frames, "keyframes (0.4 m apart) to render and fuse");
  cli.option("resolution", resolution, "voxel size [m]");
  cli.option("repeats", repeats, "runs of each insertion (fresh maps); the fastest is reported");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  if (frames < 1) return cli.fail("--frames must be >= 1", 2);
  if (repeats < 1) return cli.fail("--repeats must be >= 1", 2);
  if (!(resolution > 0)) return cli.fail("--resolution must be positive", 2);
  cv::setNumThreads(1);
  try {
    const pp::world::Scene scene = pp::world::generateScene(pp::world::SceneConfig::site(1));
    std::printf("dense_mapping_bench: one core, %d keyframes of the synthetic site, medians per keyframe\n\n", frames);

    ss::DisparityOptions sgbm;  // hh4
    ss::DisparityOptions bm;
    bm.method = "bm";
    const ss::ConfidenceOptions confidence;
    std::printf("(a) disparity [ms]        %-9s %8s %8s %8s\n", "size", "SGBM hh4", "BM", "filter");
    Frames large{constructionRig(752, 480), {}, {}, {}};
    std::vector<cv::Mat> disparities;  // the filtered SGBM maps of the 752x480 frames
    for (const auto& size : {std::pair{484, 366}, std::pair{752, 480}}) {
      Frames f = render(scene, constructionRig(size.first, size.second), frames);
      std::vector<double> t_sgbm, t_bm, t_filter;
      std::vector<cv::Mat> filtered;
      for (std::size_t i = 0; i < f.left.size(); ++i) {
        cv::Mat d;
        t_sgbm.push_back(pp::bench::seconds([&] { d = ss::computeDisparity(f.left[i], f.right[i], sgbm); }));
        t_bm.push_back(pp::bench::seconds([&] { ss::computeDisparity(f.left[i], f.right[i], bm); }));
        cv::Mat c;
        t_filter.push_back(
            pp::bench::seconds([&] { c = ss::filterDisparity(f.left[i], f.right[i], d, confidence, sgbm); }));
        filtered.push_back(c);
      }
      std::printf("                          %4dx%-4d %8.1f %8.1f %8.1f\n", size.first, size.second,
                  ms(pp::bench::median(t_sgbm)), ms(pp::bench::median(t_bm)), ms(pp::bench::median(t_filter)));
      if (size.first == 752) {
        large = std::move(f);
        disparities = std::move(filtered);
      }
    }

    // (b) Points in the map frame, 1-12 m, at the node's stride (2, config/stereo_slam.yaml
    // dense_map/cloud/stride) and at every pixel (the paper's full density).
    struct Clouds {
      int stride;
      std::vector<dm::Cloud> clouds;
      std::vector<Eigen::Vector3d> origins;
    };
    std::vector<Clouds> sets;
    for (const int stride : {2, 1}) {
      dm::CloudOptions cloud_options;
      cloud_options.min_depth_m = 1.0;
      cloud_options.stride = stride;
      Clouds set{stride, {}, {}};
      std::vector<double> t_cloud, t_move, sizes;
      for (std::size_t i = 0; i < disparities.size(); ++i) {
        dm::Cloud cam;
        t_cloud.push_back(pp::bench::seconds(
            [&] { cam = dm::disparityToCloud(disparities[i], large.left[i], large.camera, cloud_options); }));
        t_move.push_back(pp::bench::seconds([&] { set.clouds.push_back(dm::transformed(cam, large.T_map_left[i])); }));
        set.origins.push_back(large.T_map_left[i].translation());
        sizes.push_back(static_cast<double>(set.clouds.back().size()));
      }
      std::printf(
          "%s points from disparity, 752x480, stride %d, %.0f-%.0f m: %.0f points (median), %.2f ms, "
          "to the map frame %.2f ms\n",
          stride == 2 ? "\n(b)" : "   ", stride, cloud_options.min_depth_m, cloud_options.max_depth_m,
          pp::bench::median(sizes), ms(pp::bench::median(t_cloud)), ms(pp::bench::median(t_move)));
      sets.push_back(std::move(set));
    }

    // (c) The same clouds into each map, in keyframe order; points are the clouds' points (the
    // points inserted), so throughput grows with density as more points share end voxels.
    dm::VoxelMapOptions voxel_options;
    voxel_options.resolution_m = resolution;
    dm::OccupancyMapOptions ray_options;
    ray_options.resolution_m = resolution;
    ray_options.discretised = false;
    dm::OccupancyMapOptions disc_options = ray_options;
    disc_options.discretised = true;
    dm::VoxelMap voxels(voxel_options);  // the stride-2 maps, for (d)
    dm::OccupancyMap ray_map(ray_options), disc_map(disc_options);
    for (const Clouds& set : sets) {
      const auto& clouds = set.clouds;
      dm::VoxelMap v(voxel_options);
      dm::OccupancyMap r(ray_options), d(disc_options);
      const Insertion iv = timeInsertion(clouds, repeats, voxel_options, v,
                                         [&](dm::VoxelMap& m, std::size_t i) { m.insert(clouds[i]); });
      const auto into = [&](dm::OccupancyMap& m, std::size_t i) { m.insert(clouds[i], set.origins[i]); };
      // The discretised map before the ray-cast one: the millions of nodes a ray-cast map frees
      // leave the heap so scattered that an OctoMap built after it is ~40% slower to update (the
      // node's process builds one map only).
      const Insertion id = timeInsertion(clouds, repeats, disc_options, d, into);
      const Insertion ir = timeInsertion(clouds, repeats, ray_options, r, into);
      std::printf("\n(c) insertion, stride %d%s, %zu clouds, %zu points, %.0f cm voxels, fastest of %d runs\n",
                  set.stride, set.stride == 2 ? " (the node's default)" : " (every pixel, the paper's density)",
                  clouds.size(), iv.points, 100 * resolution, repeats);
      std::printf("    %-46s %10s %12s %10s\n", "", "points/s", "ms/keyframe", "occupied");
      const auto row = [&](const char* label, const Insertion& t, std::size_t occupied) {
        std::printf("    %-46s %10.3g %12.1f %10zu\n", label, t.points / t.seconds, ms(t.seconds / clouds.size()),
                    occupied);
      };
      row("voxel map (hits >= 2)", iv, v.occupiedCount());
      row("OctoMap ray-cast per point (octomap_server)", ir, r.occupiedCount());
      row("OctoMap discretised", id, d.occupiedCount());
      std::printf("    discretised / ray-cast throughput: %.2fx\n", ir.seconds / id.seconds);
      if (set.stride == 2) {
        voxels = std::move(v);
        ray_map = std::move(r);
        disc_map = std::move(d);
      }
    }

    // (d) Memory over the occupied voxels' ground footprint.
    std::printf("\n(d) memory, stride 2                          %10s %10s %10s\n", "MB", "m^2", "kB/m^2");
    const auto mem = [&](const char* label, std::size_t bytes, const dm::Cloud& occupied) {
      const double area = footprintM2(occupied, resolution);
      std::printf("    %-41s %10.2f %10.1f %10.2f\n", label, bytes / 1e6, area, bytes / 1e3 / area);
    };
    mem("voxel map", voxels.memoryBytes(), voxels.occupied());
    mem("OctoMap ray-cast", ray_map.memoryBytes(), ray_map.occupiedCentres());
    mem("OctoMap discretised", disc_map.memoryBytes(), disc_map.occupiedCentres());
  } catch (const std::exception& e) {
    return cli.fail(e.what(), 1);
  }
  return 0;
}

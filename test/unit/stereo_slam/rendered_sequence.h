// Stereo sequences rendered from the synthetic world for the SLAM tests, with exact poses.
#pragma once

#include <vector>

#include "planetary_perception/stereo_slam/trajectory.h"
#include "planetary_perception/world/rigs.h"
#include "planetary_perception/world/scene.h"
#include "planetary_perception/world/sequence.h"

namespace planetary_perception::stereo_slam::testing {

struct RenderedSequence {
  StereoCamera camera;
  std::vector<cv::Mat> left, right;  ///< grey
  std::vector<cv::Mat> left_depth;   ///< z [m] of the left images
  Trajectory truth;                  ///< left optical frame in the map
};

/// The 16 m x 16 m test site (test/data/small_site.yaml's terrain) strewn with gravel, as the
/// construction-mapping paper's test site is: sand alone gives a feature tracker too little.
inline world::Scene smallSite() {
  world::SceneConfig c = world::SceneConfig::site(5);
  c.size_x_m = c.size_y_m = 16;
  c.resolution_m = 0.05;
  c.dune_amplitude_m = 0.2;
  c.dune_wavelength_m = 8;
  c.rocks_per_m2 = 0.2;
  c.rock_min_diameter_m = 0.15;
  c.rock_max_diameter_m = 0.8;
  c.pebbles_per_m2 = 12;
  c.craters = 2;
  c.mounds = 1;
  c.tube = false;
  return world::generateScene(c);
}

inline RenderedSequence renderSequence(const world::Scene& scene, const world::SequenceConfig& cfg, int jobs = 2) {
  const auto frames = world::planSequence(scene, cfg);
  if (!frames) throw std::runtime_error(frames.error());
  RenderedSequence s{world::makeStereo(*world::rigSpec(cfg.rig), cfg.scale), {}, {}, {}, {}};
  const world::Renderer renderer(scene);
  const Status st = world::renderSequence(
      renderer, s.camera, cfg, *frames, jobs,
      [&](std::size_t, const world::SequenceFrame& f, const world::Renderer::StereoPair& p) {
        s.left.push_back(p.left.image);
        s.right.push_back(p.right.image);
        s.left_depth.push_back(p.left.depth);
        s.truth.push_back({f.stamp_ns, f.T_map_left()});
        return okStatus();
      },
      false);
  if (!st) throw std::runtime_error(st.error());
  return s;
}

}  // namespace planetary_perception::stereo_slam::testing

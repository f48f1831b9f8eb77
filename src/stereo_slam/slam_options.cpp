// Validation and YAML reading of the SLAM options (config/stereo_slam.yaml's "slam" section).
#include "planetary_perception/stereo_slam/slam.h"

namespace planetary_perception::stereo_slam {

std::string TrackingOptions::problem() const {
  if (!(keyframe_ratio > 0 && keyframe_ratio <= 1)) return "keyframe_ratio must be in (0, 1]";
  if (keyframe_min_tracked < 0) return "keyframe_min_tracked must be zero or positive";
  if (min_keyframe_gap < 0 || max_keyframe_gap < 0) return "min_keyframe_gap and max_keyframe_gap must be >= 0";
  if (max_keyframe_gap > 0 && max_keyframe_gap < min_keyframe_gap)
    return "max_keyframe_gap must be 0 or at least min_keyframe_gap";
  if (min_tracked < 6) return "min_tracked must be at least 6 (PnP needs a few inliers)";
  if (min_init_points < min_tracked) return "min_init_points must be at least min_tracked";
  if (!(search_radius_px > 0)) return "search_radius_px must be positive";
  if (max_hamming < 1) return "max_hamming must be positive";
  if (!(match_ratio > 0 && match_ratio <= 1)) return "match_ratio must be in (0, 1]";
  if (!(pnp_inlier_px > 0)) return "pnp_inlier_px must be positive";
  if (pnp_iterations < 1) return "pnp_iterations must be positive";
  if (!(min_depth_m > 0 && max_depth_m > min_depth_m)) return "min_depth_m must be positive and below max_depth_m";
  if (local_keyframes < 1) return "local_keyframes must be positive";
  return "";
}

std::string LoopOptions::problem() const {
  if (!(min_score > 0 && min_score < 1)) return "min_score must be in (0, 1)";
  if (min_keyframe_separation < 1) return "min_keyframe_separation must be positive";
  if (min_inliers < 10) return "min_inliers must be at least 10";
  if (!(inlier_px > 0)) return "inlier_px must be positive";
  return "";
}

std::string SlamOptions::problem() const {
  const std::pair<const char*, std::string> parts[] = {
      {"features", features.problem()}, {"stereo", stereo.problem()}, {"disparity", disparity.problem()},
      {"tracking", tracking.problem()}, {"loop", loop.problem()},
  };
  for (const auto& [name, why] : parts)
    if (!why.empty()) return std::string(name) + "." + why;
  if (bundle_adjustment.window < 1) return "bundle_adjustment.window must be positive";
  if (bundle_adjustment.max_iterations < 1) return "bundle_adjustment.max_iterations must be positive";
  if (!(bundle_adjustment.huber_px > 0) || !(bundle_adjustment.outlier_px > 0))
    return "bundle_adjustment.huber_px and outlier_px must be positive";
  if (pose_graph.max_iterations < 1) return "pose_graph.max_iterations must be positive";
  return "";
}

SlamOptions SlamOptions::fromConfig(ConfigReader& r) {
  SlamOptions o;
  {
    ConfigReader f = r.child("features");
    f.read("type", o.features.type, oneOf({"akaze", "orb"}));
    f.read("akaze_threshold", o.features.akaze_threshold, positive<double>());
    f.read("akaze_octaves", o.features.akaze_octaves, inRange(1, 8));
    f.read("orb_features", o.features.orb_features, inRange(10, 100000));
    f.read("orb_levels", o.features.orb_levels, inRange(1, 12));
    f.read("orb_scale_factor", o.features.orb_scale_factor, inRange(1.01, 2.0));
    f.read("max_features", o.features.max_features, inRange(0, 100000));
    f.read("grid_cells_x", o.features.grid_cells_x, inRange(1, 100));
    f.read("grid_cells_y", o.features.grid_cells_y, inRange(1, 100));
  }
  {
    ConfigReader s = r.child("stereo");
    s.read("nndr", o.stereo.nndr, inRange(0.01, 1.0));
    s.read("use_disparity", o.stereo.use_disparity);
    s.read("disparity_tolerance_px", o.stereo.disparity_tolerance_px, positive<double>());
    s.read("row_tolerance_px", o.stereo.row_tolerance_px, positive<double>());
    s.read("min_disparity_px", o.stereo.min_disparity_px, nonNegative<double>());
    s.read("max_disparity_px", o.stereo.max_disparity_px, positive<double>());
    s.read("max_hamming", o.stereo.max_hamming, inRange(1, 1000));
    if (const std::string why = o.stereo.problem(); !why.empty()) r.fail("stereo", why);
  }
  {
    ConfigReader d = r.child("disparity");
    d.read("method", o.disparity.method, oneOf({"sgbm", "bm"}));
    d.read("sgbm_mode", o.disparity.sgbm_mode, oneOf({"hh4", "sgbm", "3way", "hh"}));
    d.read("num_disparities", o.disparity.num_disparities, inRange(16, 1024));
    d.read("block_size", o.disparity.block_size, inRange(3, 51));
    d.read("uniqueness_ratio", o.disparity.uniqueness_ratio, inRange(0, 100));
    d.read("lr_max_diff_px", o.disparity.lr_max_diff_px, inRange(-1, 100));
    d.read("speckle_window", o.disparity.speckle_window, inRange(0, 10000));
    d.read("speckle_range", o.disparity.speckle_range, inRange(0, 100));
    d.read("scale", o.disparity.scale, inRange(0.1, 1.0));
    if (const std::string why = o.disparity.problem(); !why.empty()) r.fail("disparity", why);
  }
  r.read("keyframe_disparity", o.keyframe_disparity);
  r.read("keep_keyframe_images", o.keep_keyframe_images);
  {
    ConfigReader t = r.child("tracking");
    t.read("keyframe_ratio", o.tracking.keyframe_ratio, inRange(0.01, 1.0));
    t.read("keyframe_min_tracked", o.tracking.keyframe_min_tracked, inRange(0, 100000));
    t.read("min_keyframe_gap", o.tracking.min_keyframe_gap, inRange(0, 1000));
    t.read("max_keyframe_gap", o.tracking.max_keyframe_gap, inRange(0, 100000));
    t.read("min_tracked", o.tracking.min_tracked, inRange(6, 100000));
    t.read("min_init_points", o.tracking.min_init_points, inRange(6, 100000));
    t.read("search_radius_px", o.tracking.search_radius_px, positive<double>());
    t.read("max_hamming", o.tracking.max_hamming, inRange(1, 1000));
    t.read("match_ratio", o.tracking.match_ratio, inRange(0.01, 1.0));
    t.read("pnp_inlier_px", o.tracking.pnp_inlier_px, positive<double>());
    t.read("pnp_iterations", o.tracking.pnp_iterations, inRange(1, 100000));
    t.read("min_depth_m", o.tracking.min_depth_m, positive<double>());
    t.read("max_depth_m", o.tracking.max_depth_m, positive<double>());
    t.read("local_keyframes", o.tracking.local_keyframes, inRange(1, 1000));
    if (const std::string why = o.tracking.problem(); !why.empty()) r.fail("tracking", why);
  }
  {
    ConfigReader b = r.child("bundle_adjustment");
    b.read("window", o.bundle_adjustment.window, inRange(1, 1000));
    b.read("max_iterations", o.bundle_adjustment.max_iterations, inRange(1, 1000));
    b.read("huber_px", o.bundle_adjustment.huber_px, positive<double>());
    b.read("outlier_px", o.bundle_adjustment.outlier_px, positive<double>());
  }
  {
    ConfigReader l = r.child("loop");
    l.read("enabled", o.loop.enabled);
    l.read("vocabulary", o.loop.vocabulary);
    l.read("min_score", o.loop.min_score, inRange(0.001, 0.999));
    l.read("min_keyframe_separation", o.loop.min_keyframe_separation, inRange(1, 100000));
    l.read("min_inliers", o.loop.min_inliers, inRange(10, 100000));
    l.read("inlier_px", o.loop.inlier_px, positive<double>());
  }
  {
    ConfigReader p = r.child("pose_graph");
    p.read("max_iterations", o.pose_graph.max_iterations, inRange(1, 10000));
    p.read("huber", o.pose_graph.huber, nonNegative<double>());
  }
  if (const std::string why = o.problem(); !why.empty()) r.fail("", why);
  return o;
}

const char* toString(TrackingState state) {
  switch (state) {
    case TrackingState::kNotInitialized:
      return "not_initialized";
    case TrackingState::kTracking:
      return "tracking";
    case TrackingState::kLost:
      return "lost";
  }
  return "unknown";
}

}  // namespace planetary_perception::stereo_slam

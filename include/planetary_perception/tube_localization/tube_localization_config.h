// Parameters of the tube localization node (config/tube_localization.yaml).
#pragma once

#include <cmath>
#include <string>

#include "planetary_perception/common/config.h"
#include "planetary_perception/tube_localization/localizer.h"

namespace planetary_perception::tube_localization {

struct TubeLocalizationConfig {
  std::string depot_map;               ///< depot map folder (with depot_map.yaml)
  std::string mask_source = "topics";  ///< topics (left/right mask_rock), segmentation (run the model), none
  std::string segmentation_model;      ///< ONNX model (mask_source: segmentation)
  std::string rock_class = "rock";     ///< class of the model whose pixels carry features
  double rock_threshold = 0.5;         ///< minimum rock probability
  std::string sync = "exact";          ///< exact or approximate stamps of the pair (and masks)
  int queue_size = 5;                  ///< synchroniser queue
  double max_interval_s = 0.02;        ///< approximate sync: the most the stamps may differ
  int max_image_px = 12000000;         ///< larger images are refused (SIFT on 50 MP: minutes, GBs); 0: any
  bool localize_every_pair = true;     ///< false: only on the ~localize service
  double min_period_s = 0.0;           ///< pairs sooner than this after a localization are skipped
  bool publish_map_frames = true;      ///< static tf map -> m2020_camera_<k>, map -> tube_<id>
  bool publish_tf = true;              ///< the estimate as map -> odom (when odom exists) or map -> base_link
  std::string map_frame = "map";
  std::string odom_frame = "odom";
  std::string base_frame = "base_link";
  std::string target_tube;  ///< tube on ~tube_pose (default: the map's first)
  LocalizerOptions localizer;

  static TubeLocalizationConfig fromConfig(ConfigReader& r) {
    TubeLocalizationConfig c;
    r.require("depot_map", c.depot_map, nonEmpty());
    r.read("mask_source", c.mask_source, oneOf({"topics", "segmentation", "none"}));
    r.read("segmentation_model", c.segmentation_model);
    if (c.mask_source == "segmentation" && c.segmentation_model.empty())
      r.fail("segmentation_model", "is required when mask_source is segmentation");
    r.read("rock_class", c.rock_class, nonEmpty());
    r.read("rock_threshold", c.rock_threshold, inRange(0.0, 1.0));
    r.read("sync", c.sync, oneOf({"exact", "approximate"}));
    r.read("queue_size", c.queue_size, inRange(1, 1000));
    r.read("max_interval_s", c.max_interval_s, nonNegative<double>());
    r.read("max_image_px", c.max_image_px, nonNegative<int>());
    r.read("localize_every_pair", c.localize_every_pair);
    r.read("min_period_s", c.min_period_s, nonNegative<double>());
    r.read("publish_map_frames", c.publish_map_frames);
    r.read("publish_tf", c.publish_tf);
    r.read("map_frame", c.map_frame, nonEmpty());
    r.read("odom_frame", c.odom_frame, nonEmpty());
    r.read("base_frame", c.base_frame, nonEmpty());
    r.read("target_tube", c.target_tube);
    LocalizerOptions& o = c.localizer;
    ConfigReader f = r.child("features");
    f.read("max_features", o.features.max_features, nonNegative<int>());
    f.read("contrast_threshold", o.features.contrast_threshold, positive<double>());
    f.read("mask_erode_px", o.features.mask_erode_px, nonNegative<int>());
    f.read("preprocess", o.features.preprocess, oneOf({"none", "clahe", "local_contrast", "log_highpass"}));
    f.read("local_sigma_px", o.features.local_sigma_px, positive<double>());
    ConfigReader lc = r.child("light_channel");
    lc.read("enabled", o.light_channel.enabled);
    lc.read("preprocess", o.light_channel.preprocess, oneOf({"clahe", "local_contrast", "log_highpass"}));
    lc.read("local_sigma_px", o.light_channel.local_sigma_px, positive<double>());
    lc.read("below_inliers", o.light_channel.below_inliers, inRange(0, 100000));
    lc.read("min_inliers", o.light_channel.min_inliers, inRange(3, 100000));
    ConfigReader m = r.child("matching");
    m.read("ratio", o.matching.ratio, inRange(0.01, 1.0));
    m.read("max_row_diff_px", o.matching.max_row_diff_px, nonNegative<double>());
    m.read("min_disparity_px", o.matching.min_disparity_px, nonNegative<double>());
    ConfigReader s = r.child("motion");
    s.read("ransac_iterations", o.motion.ransac_iterations, inRange(1, 10000000));
    s.read("confidence", o.motion.confidence, inRange(0.5, 0.999999999));
    s.read("inlier_px", o.motion.inlier_px, positive<double>());
    s.read("min_matches", o.motion.min_matches, inRange(3, 1000));
    s.read("huber_px", o.motion.huber_px, nonNegative<double>());
    s.read("guided_radii_px", o.motion.guided_radii_px);
    for (const double radius : o.motion.guided_radii_px)
      if (!(radius > 0 && std::isfinite(radius))) s.fail("guided_radii_px", "must hold positive radii");
    s.read("seeded_min_inliers", o.motion.seeded_min_inliers, nonNegative<int>());
    if (o.motion.seeded_min_inliers != 0 && o.motion.seeded_min_inliers < o.motion.min_matches)
      s.fail("seeded_min_inliers", "must be 0 or at least min_matches");
    int seed = static_cast<int>(o.motion.seed);
    s.read("seed", seed, nonNegative<int>());
    o.motion.seed = static_cast<std::uint64_t>(seed);
    r.read("iterative", o.iterative);
    r.read("view_angle_weight_m_per_rad", o.view_angle_weight_m_per_rad, nonNegative<double>());
    return c;
  }
};

}  // namespace planetary_perception::tube_localization

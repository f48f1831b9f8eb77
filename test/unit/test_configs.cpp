// Every shipped config/*.yaml loads and validates with its node's loader; every deliberately bad
// config in test/config/bad/ is rejected with a message naming what its "# expect:" line says;
// every top-level key of a shipped config is documented in the README.
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <tuple>

#include <gtest/gtest.h>

#include "planetary_perception/common/demo_report_config.h"
#include "planetary_perception/common/skyline_query_publisher_config.h"
#include "planetary_perception/common/static_frames.h"
#include "planetary_perception/segmentation/segmentation_config.h"
#include "planetary_perception/skyline_localization/skyline_localization_config.h"
#include "planetary_perception/stereo_slam/stereo_slam_node_config.h"
#include "planetary_perception/toolpoint_servoing/toolpoint_servo_config.h"
#include "planetary_perception/tube_localization/tube_localization_config.h"
#include "planetary_perception/world/depot_publisher_config.h"
#include "planetary_perception/world/simulated_arm_node_config.h"

using namespace planetary_perception;
namespace fs = std::filesystem;

namespace {

// Config file stem -> the loader its node uses. A new config/*.yaml must be added here.
const std::map<std::string, std::function<void(ConfigReader&)>>& loaders() {
  static const std::map<std::string, std::function<void(ConfigReader&)>> m{
      {"rover_frames", [](ConfigReader& r) { StaticFrames::fromConfig(r); }},
      {"demo_report", [](ConfigReader& r) { DemoReportConfig::fromConfig(r); }},
      {"depot_publisher", [](ConfigReader& r) { world::DepotPublisherConfig::fromConfig(r); }},
      {"segmentation", [](ConfigReader& r) { segmentation::SegmentationConfig::fromConfig(r); }},
      {"segmentation_sky", [](ConfigReader& r) { segmentation::SegmentationConfig::fromConfig(r); }},
      {"skyline_localization", [](ConfigReader& r) { skyline::SkylineLocalizationConfig::fromConfig(r); }},
      {"skyline_query_publisher", [](ConfigReader& r) { SkylineQueryPublisherConfig::fromConfig(r); }},
      {"stereo_slam", [](ConfigReader& r) { stereo_slam::StereoSlamNodeConfig::fromConfig(r); }},
      {"tube_localization", [](ConfigReader& r) { tube_localization::TubeLocalizationConfig::fromConfig(r); }},
      {"simulated_arm", [](ConfigReader& r) { world::SimulatedArmNodeConfig::fromConfig(r); }},
      {"toolpoint_servo", [](ConfigReader& r) { toolpoint::ToolpointServoConfig::fromConfig(r); }},
      {"toolpoint_servo_changed_light", [](ConfigReader& r) { toolpoint::ToolpointServoConfig::fromConfig(r); }},
  };
  return m;
}

// Parameters that launch files set rather than the shipped YAML.
const std::map<std::string, std::string> kLaunchParameters{
    {"depot_publisher", "dataset: /launch/sets/this"},
    {"segmentation", "model: /launch/sets/this.onnx"},
    {"segmentation_sky", "model: /launch/sets/this.onnx"},
    {"skyline_localization", "{dem: /launch/sets/this.tif, database: /launch/sets/this.skydb}"},
    {"skyline_query_publisher", "{queries: /launch/sets/this, dem: /launch/sets/this.tif}"},
    {"tube_localization", "{depot_map: /launch/sets/this, segmentation_model: m.onnx}"}};

void loadFile(const fs::path& file, const std::string& loader) {
  ConfigReader r = ConfigReader::fromFile(file.string());
  if (kLaunchParameters.count(loader) && file.parent_path().filename() == "config") {
    YAML::Node node = YAML::LoadFile(file.string());
    for (const auto& kv : YAML::Load(kLaunchParameters.at(loader))) node[kv.first] = kv.second;
    r = ConfigReader(node);
  }
  loaders().at(loader)(r);
  r.finish();
}

std::vector<fs::path> yamlFiles(const fs::path& dir) {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".yaml") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

std::string readText(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

const fs::path kRoot(PP_SOURCE_DIR);

}  // namespace

TEST(ShippedConfigs, EveryFileLoads) {
  const auto files = yamlFiles(kRoot / "config");
  ASSERT_FALSE(files.empty());
  for (const fs::path& f : files) {
    const std::string stem = f.stem().string();
    ASSERT_TRUE(loaders().count(stem)) << f << " has no loader registered in test_configs.cpp";
    EXPECT_NO_THROW(loadFile(f, stem)) << f;
    try {
      loadFile(f, stem);
    } catch (const ConfigError& e) {
      ADD_FAILURE() << e.what();
    }
  }
}

// config/skyline_localization.yaml lists every parameter with the struct's default: the file and
// the struct must not drift apart as the library's defaults change.
TEST(ShippedConfigs, SkylineLocalizationFileHoldsTheStructDefaults) {
  YAML::Node node = YAML::LoadFile((kRoot / "config" / "skyline_localization.yaml").string());
  for (const auto& kv : YAML::Load(kLaunchParameters.at("skyline_localization"))) node[kv.first] = kv.second;
  ConfigReader r(node);
  const auto file = skyline::SkylineLocalizationConfig::fromConfig(r);
  r.finish();
  const skyline::SkylineLocalizationConfig d;
#define PP_EXPECT_DEFAULT(field) EXPECT_EQ(file.field, d.field) << #field
  PP_EXPECT_DEFAULT(dem_options.projection);
  PP_EXPECT_DEFAULT(dem_options.source_crs);
  PP_EXPECT_DEFAULT(dem_options.cell_m);
  PP_EXPECT_DEFAULT(build_database_if_missing);
  EXPECT_TRUE(file.grid == d.grid) << "grid";
  EXPECT_TRUE(file.render == d.render) << "render";
  PP_EXPECT_DEFAULT(render.planet_radius_m);
  PP_EXPECT_DEFAULT(mask_type);
  PP_EXPECT_DEFAULT(sky_label);
  PP_EXPECT_DEFAULT(orientation_source);
  PP_EXPECT_DEFAULT(gravity_frame);
  PP_EXPECT_DEFAULT(camera_pitch_deg);
  PP_EXPECT_DEFAULT(camera_roll_deg);
  PP_EXPECT_DEFAULT(tf_timeout_s);
  PP_EXPECT_DEFAULT(dem_frame);
  PP_EXPECT_DEFAULT(localize_every_image);
  PP_EXPECT_DEFAULT(min_period_s);
  PP_EXPECT_DEFAULT(queue_size);
  PP_EXPECT_DEFAULT(max_interval_s);
  PP_EXPECT_DEFAULT(delineation.dbscan);
  PP_EXPECT_DEFAULT(delineation.dbscan_eps_px);
  PP_EXPECT_DEFAULT(delineation.dbscan_min_points);
  PP_EXPECT_DEFAULT(delineation.confidence_window_deg);
  PP_EXPECT_DEFAULT(delineation.confidence_full_contrast);
  PP_EXPECT_DEFAULT(matching.coarse_factor);
  PP_EXPECT_DEFAULT(matching.coarse_minima);
  PP_EXPECT_DEFAULT(matching.min_confidence);
  PP_EXPECT_DEFAULT(matching.min_points);
  PP_EXPECT_DEFAULT(matching.subgrid);
  PP_EXPECT_DEFAULT(matching.high_score);
  PP_EXPECT_DEFAULT(matching.ambiguity_radius_m);
  PP_EXPECT_DEFAULT(matching.max_ambiguity);
  PP_EXPECT_DEFAULT(matching.max_spread_m);
  PP_EXPECT_DEFAULT(matching.max_rmse_deg);
  PP_EXPECT_DEFAULT(matching.min_relief_deg);
  PP_EXPECT_DEFAULT(matching.threads);
  PP_EXPECT_DEFAULT(refine.method);
  PP_EXPECT_DEFAULT(refine.levels);
  PP_EXPECT_DEFAULT(refine.candidates);
  PP_EXPECT_DEFAULT(refine.finalists);
  PP_EXPECT_DEFAULT(refine.half);
  PP_EXPECT_DEFAULT(refine.reach);
  PP_EXPECT_DEFAULT(refine.max_ambiguity);
  PP_EXPECT_DEFAULT(refine.min_skyline_range_m);
  PP_EXPECT_DEFAULT(refine.threads);
#undef PP_EXPECT_DEFAULT
}

// config/toolpoint_servo.yaml holds the defaults of the servo's, the registration's and the
// controller's structs (the paper's tables): they must not drift apart.
TEST(ShippedConfigs, ToolpointServoFileHoldsTheStructDefaults) {
  ConfigReader r = ConfigReader::fromFile((kRoot / "config" / "toolpoint_servo.yaml").string());
  const auto file = toolpoint::ToolpointServoConfig::fromConfig(r);
  r.finish();
  const toolpoint::ToolpointServoConfig d;
#define PP_EXPECT_DEFAULT(field) EXPECT_EQ(file.field, d.field) << #field
  PP_EXPECT_DEFAULT(command_type);
  PP_EXPECT_DEFAULT(command_period_s);
  PP_EXPECT_DEFAULT(settle_s);
  PP_EXPECT_DEFAULT(context_distance_m);
  PP_EXPECT_DEFAULT(standoff_distance_m);
  PP_EXPECT_DEFAULT(reference_margin);
  PP_EXPECT_DEFAULT(prior_translation_from_tf);
  PP_EXPECT_DEFAULT(arm_base_frame);
  PP_EXPECT_DEFAULT(toolpoint_frame);
  PP_EXPECT_DEFAULT(toolpoint_camera_frame);
  PP_EXPECT_DEFAULT(context_camera_frame);
  PP_EXPECT_DEFAULT(tf_timeout_s);
  PP_EXPECT_DEFAULT(camera_info_timeout_s);
  PP_EXPECT_DEFAULT(image_timeout_s);
  PP_EXPECT_DEFAULT(registration.method);
  PP_EXPECT_DEFAULT(registration.max_dimension_px);
  PP_EXPECT_DEFAULT(registration.passes);
  PP_EXPECT_DEFAULT(registration.rotation_search_deg);
  PP_EXPECT_DEFAULT(registration.rotation_step_deg);
  PP_EXPECT_DEFAULT(registration.reference_crop_factor);
  PP_EXPECT_DEFAULT(registration.seqslam.contrast_invariant);
  PP_EXPECT_DEFAULT(registration.seqslam.representation);
  PP_EXPECT_DEFAULT(registration.seqslam.patch_norm_size);
  PP_EXPECT_DEFAULT(registration.seqslam.patch_norm_min_std);
  PP_EXPECT_DEFAULT(registration.seqslam.border_fraction);
  PP_EXPECT_DEFAULT(registration.seqslam.patch_size);
  PP_EXPECT_DEFAULT(registration.seqslam.trajectory_points);
  PP_EXPECT_DEFAULT(registration.seqslam.trajectory_length);
  PP_EXPECT_DEFAULT(registration.seqslam.trajectory_step);
  PP_EXPECT_DEFAULT(registration.seqslam.difference);
  PP_EXPECT_DEFAULT(registration.seqslam.search_radius_px);
  PP_EXPECT_DEFAULT(registration.seqslam.threads);
  PP_EXPECT_DEFAULT(registration.features.max_features);
  PP_EXPECT_DEFAULT(registration.features.ratio);
  PP_EXPECT_DEFAULT(registration.msac.iterations);
  PP_EXPECT_DEFAULT(registration.msac.threshold_px);
  PP_EXPECT_DEFAULT(registration.msac.seed);
  PP_EXPECT_DEFAULT(registration.msac.refine);
  PP_EXPECT_DEFAULT(registration.criteria.max_scale_deviation);
  PP_EXPECT_DEFAULT(registration.criteria.max_rotation_deg);
  PP_EXPECT_DEFAULT(registration.criteria.max_translation_px);
  PP_EXPECT_DEFAULT(registration.criteria.min_inliers);
  PP_EXPECT_DEFAULT(view_chain.enabled);
  PP_EXPECT_DEFAULT(view_chain.max_scale_disagreement);
  PP_EXPECT_DEFAULT(view_chain.max_rotation_disagreement_deg);
  PP_EXPECT_DEFAULT(view_chain.max_translation_disagreement_px);
  PP_EXPECT_DEFAULT(view_chain.registration.reference_crop_factor);
  PP_EXPECT_DEFAULT(view_chain.registration.scale_steps);
  PP_EXPECT_DEFAULT(view_chain.registration.seqslam.patch_norm_size);
  for (const auto& [name, f, g] : {std::tuple{"scale", file.servo.scale, d.servo.scale},
                                   std::tuple{"rotation", file.servo.rotation, d.servo.rotation},
                                   std::tuple{"translation", file.servo.translation, d.servo.translation}}) {
    EXPECT_EQ(f.kp, g.kp) << name;
    EXPECT_EQ(f.ki, g.ki) << name;
    EXPECT_EQ(f.kd, g.kd) << name;
  }
  PP_EXPECT_DEFAULT(servo.stop.scale);
  PP_EXPECT_DEFAULT(servo.stop.rotation_deg);
  PP_EXPECT_DEFAULT(servo.stop.translation_px);
  PP_EXPECT_DEFAULT(servo.initial_estimate);
  PP_EXPECT_DEFAULT(servo.open_loop);
  PP_EXPECT_DEFAULT(servo.max_step_m);
  PP_EXPECT_DEFAULT(servo.max_step_rad);
  PP_EXPECT_DEFAULT(servo.max_initial_step_m);
  PP_EXPECT_DEFAULT(servo.max_initial_step_rad);
  PP_EXPECT_DEFAULT(servo.min_distance_m);
  PP_EXPECT_DEFAULT(servo.max_distance_m);
  PP_EXPECT_DEFAULT(servo.max_scale_jump);
  PP_EXPECT_DEFAULT(servo.max_iterations);
  PP_EXPECT_DEFAULT(servo.max_failed_registrations);
  PP_EXPECT_DEFAULT(servo.distance_from_motion.enabled);
  PP_EXPECT_DEFAULT(servo.distance_from_motion.probe_m);
  PP_EXPECT_DEFAULT(servo.distance_from_motion.min_scale_change);
  PP_EXPECT_DEFAULT(servo.distance_from_motion.max_scale_disagreement);
#undef PP_EXPECT_DEFAULT
}

// config/stereo_slam.yaml holds the node's defaults and the SLAM library's (SlamOptions and its parts).
TEST(ShippedConfigs, StereoSlamFileHoldsTheStructDefaults) {
  ConfigReader r = ConfigReader::fromFile((kRoot / "config" / "stereo_slam.yaml").string());
  const auto file = stereo_slam::StereoSlamNodeConfig::fromConfig(r);
  r.finish();
  const stereo_slam::StereoSlamNodeConfig d;
#define PP_EXPECT_DEFAULT(field) EXPECT_EQ(file.field, d.field) << #field
  PP_EXPECT_DEFAULT(map_frame);
  PP_EXPECT_DEFAULT(odom_frame);
  PP_EXPECT_DEFAULT(base_frame);
  PP_EXPECT_DEFAULT(camera_frame);
  PP_EXPECT_DEFAULT(input);
  PP_EXPECT_DEFAULT(sync);
  PP_EXPECT_DEFAULT(queue_size);
  PP_EXPECT_DEFAULT(max_interval_s);
  PP_EXPECT_DEFAULT(max_image_px);
  PP_EXPECT_DEFAULT(deterministic);
  PP_EXPECT_DEFAULT(publish_tf);
  PP_EXPECT_DEFAULT(publish_map_tf);
  PP_EXPECT_DEFAULT(tf_timeout_s);
  PP_EXPECT_DEFAULT(time_jump);
  PP_EXPECT_DEFAULT(unsynced_warning_s);
  PP_EXPECT_DEFAULT(map_points_min_period_s);
  PP_EXPECT_DEFAULT(path_min_period_s);
  PP_EXPECT_DEFAULT(path_max_length);
  PP_EXPECT_DEFAULT(slam.features.type);
  PP_EXPECT_DEFAULT(slam.features.akaze_threshold);
  PP_EXPECT_DEFAULT(slam.features.akaze_octaves);
  PP_EXPECT_DEFAULT(slam.features.orb_features);
  PP_EXPECT_DEFAULT(slam.features.orb_levels);
  PP_EXPECT_DEFAULT(slam.features.orb_scale_factor);
  PP_EXPECT_DEFAULT(slam.features.max_features);
  PP_EXPECT_DEFAULT(slam.features.grid_cells_x);
  PP_EXPECT_DEFAULT(slam.features.grid_cells_y);
  PP_EXPECT_DEFAULT(slam.stereo.nndr);
  PP_EXPECT_DEFAULT(slam.stereo.use_disparity);
  PP_EXPECT_DEFAULT(slam.stereo.disparity_tolerance_px);
  PP_EXPECT_DEFAULT(slam.stereo.row_tolerance_px);
  PP_EXPECT_DEFAULT(slam.stereo.min_disparity_px);
  PP_EXPECT_DEFAULT(slam.stereo.max_disparity_px);
  PP_EXPECT_DEFAULT(slam.stereo.max_hamming);
  PP_EXPECT_DEFAULT(slam.disparity.method);
  PP_EXPECT_DEFAULT(slam.disparity.sgbm_mode);
  PP_EXPECT_DEFAULT(slam.disparity.num_disparities);
  PP_EXPECT_DEFAULT(slam.disparity.block_size);
  PP_EXPECT_DEFAULT(slam.disparity.uniqueness_ratio);
  PP_EXPECT_DEFAULT(slam.disparity.lr_max_diff_px);
  PP_EXPECT_DEFAULT(slam.disparity.speckle_window);
  PP_EXPECT_DEFAULT(slam.disparity.speckle_range);
  PP_EXPECT_DEFAULT(slam.disparity.scale);
  PP_EXPECT_DEFAULT(slam.keyframe_disparity);
  PP_EXPECT_DEFAULT(slam.keep_keyframe_images);
  PP_EXPECT_DEFAULT(slam.tracking.keyframe_ratio);
  PP_EXPECT_DEFAULT(slam.tracking.keyframe_min_tracked);
  PP_EXPECT_DEFAULT(slam.tracking.min_keyframe_gap);
  PP_EXPECT_DEFAULT(slam.tracking.max_keyframe_gap);
  PP_EXPECT_DEFAULT(slam.tracking.min_tracked);
  PP_EXPECT_DEFAULT(slam.tracking.min_init_points);
  PP_EXPECT_DEFAULT(slam.tracking.search_radius_px);
  PP_EXPECT_DEFAULT(slam.tracking.max_hamming);
  PP_EXPECT_DEFAULT(slam.tracking.match_ratio);
  PP_EXPECT_DEFAULT(slam.tracking.pnp_inlier_px);
  PP_EXPECT_DEFAULT(slam.tracking.pnp_iterations);
  PP_EXPECT_DEFAULT(slam.tracking.min_depth_m);
  PP_EXPECT_DEFAULT(slam.tracking.max_depth_m);
  PP_EXPECT_DEFAULT(slam.tracking.local_keyframes);
  PP_EXPECT_DEFAULT(slam.bundle_adjustment.window);
  PP_EXPECT_DEFAULT(slam.bundle_adjustment.max_iterations);
  PP_EXPECT_DEFAULT(slam.bundle_adjustment.huber_px);
  PP_EXPECT_DEFAULT(slam.bundle_adjustment.outlier_px);
  PP_EXPECT_DEFAULT(slam.loop.enabled);
  PP_EXPECT_DEFAULT(slam.loop.vocabulary);
  PP_EXPECT_DEFAULT(slam.loop.min_score);
  PP_EXPECT_DEFAULT(slam.loop.min_keyframe_separation);
  PP_EXPECT_DEFAULT(slam.loop.min_inliers);
  PP_EXPECT_DEFAULT(slam.loop.inlier_px);
  PP_EXPECT_DEFAULT(slam.pose_graph.max_iterations);
  PP_EXPECT_DEFAULT(slam.pose_graph.huber);
  PP_EXPECT_DEFAULT(dense_map);
  PP_EXPECT_DEFAULT(dense_map_min_period_s);
  PP_EXPECT_DEFAULT(dense_map_markers);
  PP_EXPECT_DEFAULT(dense.confidence.min_ssim);
  PP_EXPECT_DEFAULT(dense.confidence.window);
  PP_EXPECT_DEFAULT(dense.confidence.left_right_check);
  PP_EXPECT_DEFAULT(dense.confidence.lr_max_diff_px);
  PP_EXPECT_DEFAULT(dense.confidence.lr_full_width);
  PP_EXPECT_DEFAULT(dense.cloud.stride);
  PP_EXPECT_DEFAULT(dense.cloud.min_depth_m);
  PP_EXPECT_DEFAULT(dense.cloud.max_depth_m);
  PP_EXPECT_DEFAULT(dense.voxels.resolution_m);
  PP_EXPECT_DEFAULT(dense.voxels.min_hits);
  PP_EXPECT_DEFAULT(dense.voxels.centroid);
  PP_EXPECT_DEFAULT(dense.octomap);
  PP_EXPECT_DEFAULT(dense.occupancy.resolution_m);
  PP_EXPECT_DEFAULT(dense.occupancy.max_range_m);
  PP_EXPECT_DEFAULT(dense.occupancy.discretised);
  PP_EXPECT_DEFAULT(dense.occupancy.prob_hit);
  PP_EXPECT_DEFAULT(dense.occupancy.prob_miss);
  PP_EXPECT_DEFAULT(dense.occupancy.clamp_min);
  PP_EXPECT_DEFAULT(dense.occupancy.clamp_max);
  PP_EXPECT_DEFAULT(dense.dem.resolution_m);
  PP_EXPECT_DEFAULT(dense.dem.fill_max_cells);
  PP_EXPECT_DEFAULT(dense.dem.sun_azimuth_deg);
  PP_EXPECT_DEFAULT(dense.dem.sun_elevation_deg);
  PP_EXPECT_DEFAULT(dense.refuse_translation_m);
  PP_EXPECT_DEFAULT(dense.refuse_rotation_deg);
#undef PP_EXPECT_DEFAULT
}

TEST(ShippedConfigs, EveryTopLevelKeyIsInTheReadme) {
  const std::string readme = readText(kRoot / "README.md");
  for (const fs::path& f : yamlFiles(kRoot / "config"))
    for (const auto& kv : YAML::LoadFile(f.string())) {
      const std::string key = kv.first.as<std::string>();
      EXPECT_NE(readme.find("`" + key + "`"), std::string::npos)
          << "parameter '" << key << "' of " << f.filename() << " is not documented in README.md";
    }
}

TEST(BadConfigs, EveryFileIsRejectedNamingTheProblem) {
  const auto files = yamlFiles(kRoot / "test" / "config" / "bad");
  ASSERT_GE(files.size(), 5u);
  for (const fs::path& f : files) {
    // <loader>__<case>.yaml, first line "# expect: <text the error must contain>"
    const std::string stem = f.stem().string();
    const std::string loader = stem.substr(0, stem.find("__"));
    ASSERT_TRUE(loaders().count(loader)) << f << ": no loader '" << loader << "'";
    std::string first_line;
    std::getline(std::ifstream(f) >> std::ws, first_line);
    const std::string tag = "# expect: ";
    ASSERT_EQ(first_line.rfind(tag, 0), 0u) << f << " must start with '" << tag << "...'";
    const std::string expected = first_line.substr(tag.size());
    try {
      loadFile(f, loader);
      ADD_FAILURE() << f << " was accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos)
          << f << ": error '" << e.what() << "' does not contain '" << expected << "'";
    }
  }
}

namespace {

/// The error a tube localization config with `section: value` gives, empty when it is accepted.
std::string tubeConfigError(const std::string& section, const std::string& value) {
  ConfigReader r(YAML::Load("{depot_map: d, " + section + ": " + value + "}"));
  try {
    tube_localization::TubeLocalizationConfig::fromConfig(r);
    r.finish();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return {};
}

}  // namespace

TEST(TubeLocalizationConfig, GuidedPassesAreChecked) {
  const auto errorOf = [](const std::string& motion) { return tubeConfigError("motion", motion); };
  EXPECT_NE(errorOf("{guided_radii_px: [9, -1]}").find("guided_radii_px"), std::string::npos);
  EXPECT_NE(errorOf("{guided_radii_px: 3}").find("guided_radii_px"), std::string::npos);
  EXPECT_NE(errorOf("{seeded_min_inliers: 3}").find("seeded_min_inliers"), std::string::npos);
  EXPECT_EQ(errorOf("{guided_radii_px: [], seeded_min_inliers: 0}"), "");
  EXPECT_EQ(errorOf("{guided_radii_px: [5], seeded_min_inliers: 6}"), "");
}

TEST(TubeLocalizationConfig, TheLightChannelIsChecked) {
  const auto errorOf = [](const std::string& channel) { return tubeConfigError("light_channel", channel); };
  EXPECT_NE(errorOf("{preprocess: none}").find("light_channel"), std::string::npos);
  EXPECT_NE(errorOf("{local_sigma_px: 0}").find("local_sigma_px"), std::string::npos);
  EXPECT_NE(errorOf("{below_inliers: -1}").find("below_inliers"), std::string::npos);
  EXPECT_NE(errorOf("{min_inliers: 2}").find("min_inliers"), std::string::npos);
  EXPECT_NE(errorOf("{enabled: maybe}").find("enabled"), std::string::npos);
  EXPECT_EQ(errorOf("{enabled: false}"), "");
  EXPECT_EQ(errorOf("{preprocess: clahe, below_inliers: 1000}"), "");
}

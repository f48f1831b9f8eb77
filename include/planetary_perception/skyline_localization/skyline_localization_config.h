// Parameters of the skyline localization node (config/skyline_localization.yaml).
#pragma once

#include <string>

#include "planetary_perception/common/config.h"
#include "planetary_perception/skyline_localization/database.h"
#include "planetary_perception/skyline_localization/matching.h"

namespace planetary_perception::skyline {

struct SkylineLocalizationConfig {
  std::string dem;  ///< DEM file (any raster GDAL reads)
  DemLoadOptions dem_options;
  std::string database;                   ///< skyline database file
  bool build_database_if_missing = true;  ///< else a missing database stops the node
  CandidateGrid grid;                     ///< candidates, when the database is built here
  PanoramaOptions render;
  std::string mask_type = "mask";  ///< "mask" (binary, nonzero = sky: segmentation's mask_sky) or "labels"
  int sky_label = 3;               ///< labels value of sky (mask_type labels; common/labels.h kSky)
  /// "tf" (gravity_frame -> image frame), "imu" (the imu topic's orientation, mounted by tf from
  /// its frame to the image's) or "parameters"
  std::string orientation_source = "tf";
  double imu_max_age_s = 0.5;  ///< imu: the newest orientation may be this much older (or newer) than the image
  std::string gravity_frame = "base_footprint";      ///< a frame whose z is up
  double camera_pitch_deg = 0, camera_roll_deg = 0;  ///< orientation_source parameters
  double tf_timeout_s = 0.2;
  std::string dem_frame = "dem";
  bool localize_every_image = true;  ///< false: only on the ~localize service
  double min_period_s = 0.0;         ///< images sooner than this after a localization are skipped
  int queue_size = 5;
  double max_interval_s = 0.05;  ///< image / mask / camera_info stamps may differ by this (approximate sync)
  DelineationOptions delineation;
  MatchOptions matching;
  RefineOptions refine;  ///< levels 0: the grid's fix alone

  static SkylineLocalizationConfig fromConfig(ConfigReader& r) {
    SkylineLocalizationConfig c;
    r.require("dem", c.dem, nonEmpty());
    r.read("dem_projection", c.dem_options.projection, oneOf({"tmerc", "utm"}));
    r.read("dem_source_crs", c.dem_options.source_crs, nonEmpty());
    r.read("dem_cell_m", c.dem_options.cell_m, nonNegative<double>());
    r.require("database", c.database, nonEmpty());
    r.read("build_database_if_missing", c.build_database_if_missing);
    ConfigReader g = r.child("grid");
    g.read("centre_x_m", c.grid.centre_x_m);
    g.read("centre_y_m", c.grid.centre_y_m);
    g.read("span_x_m", c.grid.span_x_m, nonNegative<double>());
    g.read("span_y_m", c.grid.span_y_m, nonNegative<double>());
    g.read("spacing_m", c.grid.spacing_m, positive<double>());
    ConfigReader p = r.child("render");
    p.read("azimuth_step_deg", c.render.azimuth_step_deg, inRange(0.001, 1.0));
    p.read("view_horizon_m", c.render.view_horizon_m, positive<double>());
    p.read("curvature", c.render.curvature);
    p.read("planet_radius_m", c.render.planet_radius_m, positive<double>());
    p.read("camera_height_m", c.render.camera_height_m, nonNegative<double>());
    if (const std::string why = c.render.problem(); !why.empty()) p.fail("azimuth_step_deg", why);
    r.read("mask_type", c.mask_type, oneOf({"mask", "labels"}));
    r.read("sky_label", c.sky_label, inRange(0, 255));
    r.read("orientation_source", c.orientation_source, oneOf({"tf", "imu", "parameters"}));
    r.read("imu_max_age_s", c.imu_max_age_s, positive<double>());
    r.read("gravity_frame", c.gravity_frame, nonEmpty());
    r.read("camera_pitch_deg", c.camera_pitch_deg, inRange(-90.0, 90.0));
    r.read("camera_roll_deg", c.camera_roll_deg, inRange(-180.0, 180.0));
    r.read("tf_timeout_s", c.tf_timeout_s, nonNegative<double>());
    r.read("dem_frame", c.dem_frame, nonEmpty());
    r.read("localize_every_image", c.localize_every_image);
    r.read("min_period_s", c.min_period_s, nonNegative<double>());
    r.read("queue_size", c.queue_size, inRange(1, 1000));
    r.read("max_interval_s", c.max_interval_s, nonNegative<double>());
    ConfigReader d = r.child("delineation");
    d.read("dbscan", c.delineation.dbscan);
    d.read("dbscan_eps_px", c.delineation.dbscan_eps_px, positive<double>());
    d.read("dbscan_min_points", c.delineation.dbscan_min_points, inRange(1, 1000));
    d.read("snap_px", c.delineation.snap_px, inRange(0, 1000));
    d.read("confidence_window_deg", c.delineation.confidence_window_deg, positive<double>());
    d.read("confidence_full_contrast", c.delineation.confidence_full_contrast, positive<double>());
    ConfigReader m = r.child("matching");
    m.read("coarse_factor", c.matching.coarse_factor, inRange(1, 64));
    m.read("coarse_minima", c.matching.coarse_minima, inRange(1, 50));
    m.read("min_confidence", c.matching.min_confidence, inRange(0.0, 1.0));
    m.read("min_points", c.matching.min_points, inRange(1, 100000));
    m.read("subgrid", c.matching.subgrid);
    m.read("high_score", c.matching.high_score, inRange(0.0, 1.0));
    m.read("ambiguity_radius_m", c.matching.ambiguity_radius_m, nonNegative<double>());
    m.read("max_ambiguity", c.matching.max_ambiguity, inRange(0.0, 1.0));
    m.read("max_spread_m", c.matching.max_spread_m, nonNegative<double>());
    m.read("max_rmse_deg", c.matching.max_rmse_deg, positive<double>());
    m.read("min_relief_deg", c.matching.min_relief_deg, nonNegative<double>());
    m.read("threads", c.matching.threads, inRange(0, 256));
    if (const std::string why = c.matching.problem(); !why.empty()) m.fail("coarse_factor", why);
    ConfigReader f = r.child("refine");
    f.read("method", c.refine.method, oneOf({"model", "grid"}));
    f.read("levels", c.refine.levels, inRange(0, 6));
    f.read("candidates", c.refine.candidates, inRange(1, 100));
    f.read("finalists", c.refine.finalists, inRange(1, 100));
    f.read("half", c.refine.half, inRange(1, 20));
    f.read("reach", c.refine.reach, inRange(0.1, 10.0));
    f.read("max_ambiguity", c.refine.max_ambiguity, inRange(0.0, 1.0));
    f.read("min_skyline_range_m", c.refine.min_skyline_range_m, nonNegative<double>());
    f.read("threads", c.refine.threads, inRange(0, 256));
    return c;
  }
};

}  // namespace planetary_perception::skyline

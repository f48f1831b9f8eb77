// What the skyline_query_publisher node publishes from a skyline query set
// (config/skyline_query_publisher.yaml): one query's image, sky mask and camera_info as a camera,
// its pitch and roll in tf, and its true pose on the DEM.
#pragma once

#include <string>

#include "planetary_perception/common/config.h"

namespace planetary_perception {

struct SkylineQueryPublisherConfig {
  std::string queries;                   ///< query set folder (queries.yaml; skyline_render_queries writes one)
  std::string dem;                       ///< the DEM the queries were rendered on: the ground truth's height
  std::string dem_projection = "tmerc";  ///< as the localization's (skyline_localization.yaml)
  std::string dem_source_crs = "auto";
  double camera_height_m = 2.0;  ///< the queries' camera above the ground (skyline_render_queries)
  int index = 0;                 ///< the query published (when not cycling)
  bool cycle = false;            ///< publish every query in turn, one per period, from `index`
  double rate_hz = 1.0;
  std::string camera = "skyline_camera";         ///< <camera>/image, .../camera_info, .../sky_mask; frames
                                                 ///< <camera>_optical_frame and <camera>_ground_truth
  bool publish_sky_mask = true;                  ///< the query's exact sky mask on <camera>/sky_mask
  std::string gravity_frame = "base_footprint";  ///< parent of the optical frame (z up, no yaw)
  std::string dem_frame = "dem";                 ///< parent of the ground truth

  static SkylineQueryPublisherConfig fromConfig(ConfigReader& r) {
    SkylineQueryPublisherConfig c;
    r.require("queries", c.queries, nonEmpty());
    r.require("dem", c.dem, nonEmpty());
    r.read("dem_projection", c.dem_projection, oneOf({"tmerc", "utm"}));
    r.read("dem_source_crs", c.dem_source_crs, nonEmpty());
    r.read("camera_height_m", c.camera_height_m, nonNegative<double>());
    r.read("index", c.index, inRange(0, 1000000));
    r.read("cycle", c.cycle);
    r.read("rate_hz", c.rate_hz, inRange(0.01, 100.0));
    r.read("camera", c.camera, frameId());
    r.read("publish_sky_mask", c.publish_sky_mask);
    r.read("gravity_frame", c.gravity_frame, frameId());
    r.read("dem_frame", c.dem_frame, frameId());
    return c;
  }
};

}  // namespace planetary_perception

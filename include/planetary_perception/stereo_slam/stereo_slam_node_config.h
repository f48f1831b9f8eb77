// Parameters of the stereo SLAM node (config/stereo_slam.yaml): frames, synchronisation and
// threading of the stereo pairs, what is published how often, and the SLAM's own options (the
// `slam` section, read by SlamOptions::fromConfig).
#pragma once

#include <string>

#include "planetary_perception/common/config.h"
#include "planetary_perception/common/frames.h"
#include "planetary_perception/dense_mapping/dense_map.h"
#include "planetary_perception/stereo_slam/slam.h"

namespace planetary_perception::stereo_slam {

struct StereoSlamNodeConfig {
  std::string map_frame = frames::kMap;        ///< the SLAM map: the base's pose at the first pair
  std::string odom_frame = frames::kOdom;      ///< REP 105: odom -> base_link continuous, map -> odom the correction
  std::string base_frame = frames::kBaseLink;  ///< the rover; tf base_link -> camera at each stamp (the mast may pan)
  std::string camera_frame = frames::kFetchCameraLeftOptical;  ///< when a left image carries no frame_id
  /// "rectified": <side>/image_rect with the rectified pair's camera_info; "raw": <side>/image_raw,
  /// rectified here from camera_info's K, D, R and P (ROS calibration; tf names the raw left camera).
  std::string input = "rectified";
  std::string sync = "exact";    ///< exact or approximate stamps of the pair
  int queue_size = 10;           ///< synchroniser queue
  double max_interval_s = 0.02;  ///< approximate sync: the most the stamps of a pair may differ
  int max_image_px = 6000000;    ///< larger images are refused (dense disparity at 12 MP: 25 s, 3 GB); 0: any
  /// true: every synchronised pair is queued and processed in order by the worker thread, none is
  /// dropped (a replay gives the same output every time); false: only the newest pending pair is
  /// kept (real time), the ones it replaces are counted as dropped.
  bool deterministic = true;
  bool publish_tf = true;  ///< map -> odom and odom -> base_link at each tracked pair's stamp
  /// false: only odom -> base_link, when another localizer (tube_localization against the depot map)
  /// owns map -> odom and the SLAM serves as the rover's odometry (REP 105: one parent per frame).
  bool publish_map_tf = true;
  double tf_timeout_s = 0.2;             ///< wait for tf base_link -> camera at a pair's stamp (wall time)
  std::string time_jump = "reset";       ///< a pair older than the last one processed (a bag loop): reset | drop
  double unsynced_warning_s = 5.0;       ///< warn when left images arrive this long without a synchronised pair
  double map_points_min_period_s = 1.0;  ///< ~map_points and ~keyframes at keyframes, at most this often (0: each)
  double path_min_period_s = 0.5;        ///< ~path at most this often (0: every pair); always after a loop closure
  int path_max_length = 0;               ///< the newest poses on ~path (0: the whole trajectory)
  SlamOptions slam;
  bool dense_map = true;                ///< fuse every keyframe's disparity into the dense map
  double dense_map_min_period_s = 2.0;  ///< the dense map's topics at keyframes, at most this often (0: each)
  bool dense_map_markers = true;        ///< also ~octomap_markers (a cube per occupied leaf)
  dense_mapping::DenseMapOptions dense;

  static StereoSlamNodeConfig fromConfig(ConfigReader& r) {
    StereoSlamNodeConfig c;
    ConfigReader f = r.child("frames");
    f.read("map", c.map_frame, frameId());
    f.read("odom", c.odom_frame, frameId());
    f.read("base_link", c.base_frame, frameId());
    f.read("camera", c.camera_frame, frameId());
    if (c.odom_frame == c.map_frame || c.odom_frame == c.base_frame || c.base_frame == c.map_frame)
      f.fail("odom", "map, odom and base_link must be three different frames");
    r.read("input", c.input, oneOf({"rectified", "raw"}));
    r.read("sync", c.sync, oneOf({"exact", "approximate"}));
    r.read("queue_size", c.queue_size, inRange(1, 1000));
    r.read("max_interval_s", c.max_interval_s, nonNegative<double>());
    r.read("max_image_px", c.max_image_px, nonNegative<int>());
    r.read("deterministic", c.deterministic);
    r.read("publish_tf", c.publish_tf);
    r.read("publish_map_tf", c.publish_map_tf);
    r.read("tf_timeout_s", c.tf_timeout_s, inRange(0.0, 10.0));
    r.read("time_jump", c.time_jump, oneOf({"reset", "drop"}));
    r.read("unsynced_warning_s", c.unsynced_warning_s, positive<double>());
    r.read("map_points_min_period_s", c.map_points_min_period_s, nonNegative<double>());
    r.read("path_min_period_s", c.path_min_period_s, nonNegative<double>());
    r.read("path_max_length", c.path_max_length, inRange(0, 100000000));
    ConfigReader s = r.child("slam");
    c.slam = SlamOptions::fromConfig(s);
    ConfigReader d = r.child("dense_map");
    d.read("enabled", c.dense_map);
    d.read("publish_min_period_s", c.dense_map_min_period_s, nonNegative<double>());
    d.read("markers", c.dense_map_markers);
    c.dense = dense_mapping::DenseMapOptions::fromConfig(d);
    return c;
  }
};

}  // namespace planetary_perception::stereo_slam

// The frame tree of the suite, in one place (REP 103 axes, REP 105 frames).
//
//   dem                                  local ENU of a digital elevation model (skyline fixes)
//   └── skyline_camera_ground_truth      true pose of the demo's skyline query (skyline_query_publisher)
//   base_footprint                       gravity-aligned (z up): the skyline camera's pitch and roll
//   └── skyline_camera_optical_frame     the demo's skyline query camera (skyline_query_publisher)
//   map                                  the Mars 2020 depot map {O} (x east, y north, z up)
//   ├── m2020_camera_<k>                 reference cameras' left optical frames (static, depot map)
//   ├── tube_<i>                         sample tubes (static, depot map); x along the tube axis
//   └── odom                             when stereo odometry runs (map -> odom from localization)
//       └── base_link                    the Fetch rover (x forward, y left, z up)
//           ├── fetch_camera_link        stereo bar (x forward, y left, z up)
//           │   ├── fetch_camera_left_optical_frame    (z forward, x right, y down)
//           │   └── fetch_camera_right_optical_frame
//           ├── mast_camera_optical_frame              context camera for servo targets
//           └── arm_base
//               └── toolpoint
//                   └── toolpoint_camera_optical_frame
//
// Without odometry the localization estimate is published as map -> base_link.
// Variables name their frames: T_map_m2020cam maps points from m2020cam into map,
// i.e. p_map = T_map_m2020cam * p_m2020cam, which is what
// tf2 lookupTransform("map", "m2020_camera_0", t) returns.
#pragma once

#include <cstddef>
#include <string>

namespace planetary_perception::frames {

inline constexpr const char* kDem = "dem";
inline constexpr const char* kMap = "map";
inline constexpr const char* kOdom = "odom";
inline constexpr const char* kBaseLink = "base_link";
inline constexpr const char* kFetchCameraLink = "fetch_camera_link";
inline constexpr const char* kFetchCameraLeftOptical = "fetch_camera_left_optical_frame";
inline constexpr const char* kFetchCameraRightOptical = "fetch_camera_right_optical_frame";
inline constexpr const char* kMastCameraOptical = "mast_camera_optical_frame";
inline constexpr const char* kArmBase = "arm_base";
inline constexpr const char* kToolpoint = "toolpoint";
inline constexpr const char* kToolpointCameraOptical = "toolpoint_camera_optical_frame";

/// "m2020_camera_<k>": the optical frame of reference stereo pair k of the depot map.
inline std::string m2020Camera(std::size_t k) { return "m2020_camera_" + std::to_string(k); }

/// "tube_<id>": a sample tube of the depot map.
inline std::string tube(const std::string& id) { return "tube_" + id; }

}  // namespace planetary_perception::frames

// Stereo sequences over a large terrain for SLAM and mapping: a rover drives a closed loop (so
// loops can close) and, every few metres, stops and pans its mast, as the construction-mapping
// rover does. Frames are rendered in parallel and handed over in time order, to be written to a
// folder in the EuRoC ASL layout (here) or to a rosbag (tools/world_sequence).
//
// Frames: map (x east, y north, z up); base_link on the sand, x forward; mast_link on the mast
// head after pan (yaw) and tilt (pitch, + down); the left optical frame on the mast head; the
// right one baseline_m along its x.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "planetary_perception/common/camera_model.h"
#include "planetary_perception/common/config.h"
#include "planetary_perception/common/result.h"
#include "planetary_perception/world/renderer.h"

namespace planetary_perception::world {

struct SequenceConfig {
  std::string rig = "construction";
  double scale = 1.0;
  double rate_hz = 5.0;
  double speed_m_s = 0.4;
  double loop_radius_x_m = 10.0;  ///< the loop is an ellipse about the terrain's centre
  double loop_radius_y_m = 7.0;
  double mast_height_m = 1.5;
  double tilt_deg = 20.0;    ///< camera pitched down
  double pan_every_m = 6.0;  ///< stop and pan every this many metres (0: never)
  double pan_amplitude_deg = 60.0;
  double pan_rate_deg_s = 30.0;
  int max_frames = 0;  ///< 0: the whole loop
  double sun_azimuth_deg = 120.0;
  double sun_elevation_deg = 35.0;
  std::uint64_t seed = 1;                                     ///< sensor noise
  std::int64_t start_stamp_ns = 1'700'000'000'000'000'000LL;  ///< stamp of the first frame (2023-11-14)

  std::string problem() const;
};

struct SequenceFrame {
  std::int64_t stamp_ns;
  Pose T_map_base;   ///< rover base_link
  Pose T_base_mast;  ///< pan and tilt
  Pose T_mast_left;  ///< fixed: the left optical frame on the mast head
  Pose T_map_left() const { return T_map_base * T_base_mast * T_mast_left; }
  double pan_deg;
};

/// The frames of the loop over the scene's terrain.
Result<std::vector<SequenceFrame>> planSequence(const Scene& scene, const SequenceConfig& config);

/// Renders every frame with `jobs` threads and calls sink in time order (its failure stops the run).
Status renderSequence(const Renderer& renderer, const StereoCamera& rig, const SequenceConfig& config,
                      const std::vector<SequenceFrame>& frames, int jobs,
                      const std::function<Status(std::size_t, const SequenceFrame&, const Renderer::StereoPair&)>& sink,
                      bool progress = true);

/// A writer of the EuRoC ASL layout: mav0/cam0, mav0/cam1 (data/<stamp>.png, data.csv,
/// sensor.yaml with T_BS, intrinsics, zero radial-tangential distortion) and
/// mav0/state_groundtruth_estimate0/data.csv. The body frame B is mast_link, so that T_BS is
/// fixed although the mast pans; groundtruth_tum.txt and base_link_tum.txt give the left camera and
/// the rover base in TUM format.
class EurocWriter {
 public:
  static Result<EurocWriter> create(const std::string& folder, const StereoCamera& rig, const SequenceConfig& config,
                                    const Pose& T_mast_left);
  Status write(const SequenceFrame& frame, const Renderer::StereoPair& pair);
  Status close();

 private:
  EurocWriter() = default;
  std::string folder_;
  std::string cam_csv_[2], gt_csv_, tum_, base_csv_;
};

}  // namespace planetary_perception::world

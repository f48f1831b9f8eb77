// Stereo SLAM after S-PTAM as the construction-mapping paper modifies it: tracking of the local
// map by projection, PnP RANSAC and motion-only refinement; a keyframe when the tracked points fall
// under 90 % of the last keyframe's; at keyframes, dense disparity aids the stereo matching that
// creates new points; local bundle adjustment; loop detection by bag of words, geometric
// verification by PnP, pose-graph optimisation and map correction; relocalization when lost.
//
// process() does everything for a frame in the calling thread, so that a replay gives the same
// output every time (the node queues frames rather than dropping them in its deterministic mode).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "planetary_perception/common/camera_model.h"
#include "planetary_perception/common/config.h"
#include "planetary_perception/common/result.h"
#include "planetary_perception/common/se3.h"
#include "planetary_perception/stereo_slam/bundle_adjustment.h"
#include "planetary_perception/stereo_slam/features.h"
#include "planetary_perception/stereo_slam/map.h"
#include "planetary_perception/stereo_slam/place_recognition.h"
#include "planetary_perception/stereo_slam/pose_graph.h"
#include "planetary_perception/stereo_slam/trajectory.h"

namespace planetary_perception::stereo_slam {

struct TrackingOptions {
  double keyframe_ratio = 0.9;     ///< the paper's: a keyframe when tracked < ratio * the last keyframe's
  int keyframe_min_tracked = 100;  ///< also a keyframe under this many tracked points (ORB-SLAM's stereo rule)
  int min_keyframe_gap = 0;        ///< frames at least between keyframes (0: the ratio alone decides)
  int max_keyframe_gap = 0;        ///< a keyframe at least every this many frames (0: never forced)
  int min_tracked = 25;            ///< fewer inliers: tracking lost
  int min_init_points = 50;        ///< stereo points needed to start the map
  double search_radius_px = 15;    ///< projection search about the predicted pixel
  int max_hamming = 80;            ///< tracking match threshold (bits)
  double match_ratio = 0.9;        ///< best/second within the search window
  double pnp_inlier_px = 3.0;      ///< PnP RANSAC threshold
  int pnp_iterations = 100;
  double min_depth_m = 0.1, max_depth_m = 40.0;  ///< triangulated stereo points kept
  int local_keyframes = 10;                      ///< keyframes whose points form the local map
  std::string problem() const;
};

struct LoopOptions {
  bool enabled = true;
  std::string vocabulary;            ///< vocabulary file; empty: none (no loop closure or relocalization by BoW)
  double min_score = 0.05;           ///< BoW candidate score
  int min_keyframe_separation = 30;  ///< a loop candidate is at least this many keyframes older
  int min_inliers = 40;              ///< geometric verification: PnP inliers
  double inlier_px = 3.0;
  std::string problem() const;
};

struct SlamOptions {
  FeatureOptions features;
  StereoMatchOptions stereo;
  DisparityOptions disparity;
  bool keyframe_disparity = true;     ///< dense disparity at keyframes aids the stereo matching
  bool keep_keyframe_images = false;  ///< keep left image and disparity per keyframe (dense mapping)
  TrackingOptions tracking;
  BundleAdjustmentOptions bundle_adjustment;
  LoopOptions loop;
  PoseGraphOptions pose_graph;
  std::string problem() const;

  /// From a config map (config/stereo_slam.yaml's "slam" section); throws ConfigError naming the key.
  static SlamOptions fromConfig(ConfigReader& r);
};

enum class TrackingState { kNotInitialized, kTracking, kLost };
const char* toString(TrackingState state);

struct FrameResult {
  TrackingState state = TrackingState::kNotInitialized;
  Pose T_map_cam = Pose::Identity();           ///< valid when state is kTracking
  Matrix6d covariance = Matrix6d::Identity();  ///< of (rotation vector, translation) in the camera frame
  int features = 0;                            ///< left features
  int stereo_matches = 0;
  int tracked = 0;        ///< map points matched (inliers after refinement)
  bool keyframe = false;  ///< a keyframe was made of this frame
  int keyframe_id = -1;   ///< its id in the map
  cv::Mat disparity;      ///< at a keyframe: the dense disparity computed for it (CV_32FC1), if any
  bool relocalized = false;
  bool loop_closed = false;  ///< a loop was closed at this frame (the map and past poses moved)
  double seconds = 0;        ///< processing time, of which:
  double features_s = 0;     ///< detection and description in both images
  double stereo_s = 0;       ///< stereo matching (with the dense disparity at keyframes)
  double tracking_s = 0;     ///< projection search, PnP, refinement, relocalization
  double mapping_s = 0;      ///< keyframe: new points, local bundle adjustment, loop closure
  std::string message;       ///< why tracking was lost / what happened
};

class StereoSlam {
 public:
  /// Fails when the options are invalid or the vocabulary file cannot be read.
  static Result<std::unique_ptr<StereoSlam>> create(const StereoCamera& camera, const SlamOptions& options);

  /// Processes a rectified pair (CV_8UC1 or CV_8UC3, same size as the camera). Bad images (size,
  /// type, empty) get a failure and change nothing.
  Result<FrameResult> process(std::int64_t stamp_ns, const cv::Mat& left, const cv::Mat& right);

  /// The pose of the first keyframe (default identity): T_map_cam of the first frame, e.g. the
  /// camera's pose on the rover so that the map frame is gravity-aligned.
  void setInitialPose(const Pose& T_map_cam0);
  void reset();

  TrackingState state() const;
  const SlamMap& map() const;
  /// Every processed frame's pose while tracking, corrected by loop closures (each frame is stored
  /// relative to its reference keyframe).
  Trajectory trajectory() const;
  Trajectory keyframeTrajectory() const;
  int loopsClosed() const;
  const StereoCamera& camera() const;

  /// Writes the keyframe trajectory (TUM), the frame trajectory and the sparse map points (PLY) into a folder.
  Status save(const std::string& folder) const;

  ~StereoSlam();

 private:
  struct Impl;
  explicit StereoSlam(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace planetary_perception::stereo_slam

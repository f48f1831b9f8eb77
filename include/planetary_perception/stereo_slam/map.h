// The sparse map of stereo SLAM: keyframes (a stereo pair's features with the pose of its left
// optical frame in the map) and map points (a triangulated feature with the keyframe features
// that observe it). Ids are dense indices that never change; a removed point is marked bad.
//
// Frames: "map" is the SLAM world frame; T_map_cam maps points from the left optical frame
// (REP 103: z forward, x right, y down) into it.
#pragma once

#include <cstdint>
#include <map>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "planetary_perception/common/se3.h"
#include "planetary_perception/stereo_slam/features.h"

namespace planetary_perception::stereo_slam {

/// A bag-of-words vector: word id -> tf-idf weight (L1-normalised).
using BowVector = std::map<int, double>;

struct Observation {
  int keyframe;  ///< keyframe id
  int feature;   ///< index of the keypoint in that keyframe's left features
};

struct MapPoint {
  int id = -1;
  Eigen::Vector3d position;     ///< in the map frame [m]
  cv::Mat descriptor;           ///< one row: the descriptor of its first observation
  int reference_keyframe = -1;  ///< the keyframe that created it (loop correction moves it with that one)
  std::vector<Observation> observations;
  int visible = 0;  ///< frames it was projected into
  int found = 0;    ///< frames it was matched in
  bool bad = false;
};

struct Keyframe {
  int id = -1;
  std::int64_t stamp_ns = 0;
  Pose T_map_cam = Pose::Identity();  ///< left optical frame in the map
  StereoFeatures features;
  std::vector<int> points;  ///< per left keypoint: the map point it observes, or -1
  BowVector bow;
  cv::Mat image;      ///< the left image (CV_8UC1), for dense mapping; may be empty
  cv::Mat disparity;  ///< dense disparity (CV_32F) used at this keyframe; may be empty
  int tracked = 0;    ///< map points it observed when it was made (tracked and new)
};

class SlamMap {
 public:
  int addKeyframe(Keyframe keyframe);  ///< sets and returns its id
  int addPoint(MapPoint point);        ///< sets and returns its id
  /// Records that keypoint `feature` of keyframe `kf` observes point `point`.
  void addObservation(int point, int kf, int feature);

  Keyframe& keyframe(int id) { return keyframes_.at(static_cast<std::size_t>(id)); }
  const Keyframe& keyframe(int id) const { return keyframes_.at(static_cast<std::size_t>(id)); }
  MapPoint& point(int id) { return points_.at(static_cast<std::size_t>(id)); }
  const MapPoint& point(int id) const { return points_.at(static_cast<std::size_t>(id)); }
  int keyframeCount() const { return static_cast<int>(keyframes_.size()); }
  int pointCount() const { return static_cast<int>(points_.size()); }
  const std::vector<Keyframe>& keyframes() const { return keyframes_; }
  const std::vector<MapPoint>& points() const { return points_; }

  /// Keyframes sharing at least min_shared map points with kf, most shared first.
  std::vector<std::pair<int, int>> covisible(int kf, int min_shared = 15) const;

  void clear();

 private:
  std::vector<Keyframe> keyframes_;
  std::vector<MapPoint> points_;
};

}  // namespace planetary_perception::stereo_slam

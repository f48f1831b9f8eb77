#include "planetary_perception/stereo_slam/map.h"

#include <algorithm>
#include <unordered_map>

namespace planetary_perception::stereo_slam {

int SlamMap::addKeyframe(Keyframe keyframe) {
  keyframe.id = static_cast<int>(keyframes_.size());
  if (keyframe.points.size() != keyframe.features.left.keypoints.size())
    keyframe.points.assign(keyframe.features.left.keypoints.size(), -1);
  keyframes_.push_back(std::move(keyframe));
  return keyframes_.back().id;
}

int SlamMap::addPoint(MapPoint point) {
  point.id = static_cast<int>(points_.size());
  points_.push_back(std::move(point));
  return points_.back().id;
}

void SlamMap::addObservation(int point, int kf, int feature) {
  Keyframe& k = keyframe(kf);
  k.points.at(static_cast<std::size_t>(feature)) = point;
  this->point(point).observations.push_back({kf, feature});
}

std::vector<std::pair<int, int>> SlamMap::covisible(int kf, int min_shared) const {
  std::unordered_map<int, int> shared;
  for (int p : keyframe(kf).points) {
    if (p < 0 || point(p).bad) continue;
    for (const Observation& o : point(p).observations)
      if (o.keyframe != kf) ++shared[o.keyframe];
  }
  std::vector<std::pair<int, int>> out;
  for (const auto& [k, n] : shared)
    if (n >= min_shared) out.emplace_back(k, n);
  // Most shared first, then by id, so that the order does not depend on hashing.
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
    return a.second != b.second ? a.second > b.second : a.first < b.first;
  });
  return out;
}

void SlamMap::clear() {
  keyframes_.clear();
  points_.clear();
}

}  // namespace planetary_perception::stereo_slam

// A tree of fixed transforms (the rover's sensor mounts, a depot map's cameras and tubes), read
// from configuration and checked: frame ids well formed, one parent per frame, no cycles, proper
// rotations. Published as tf2 static transforms by the rover_frames node.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "planetary_perception/common/config.h"
#include "planetary_perception/common/result.h"
#include "planetary_perception/common/se3.h"

namespace planetary_perception {

struct StaticFrame {
  std::string parent;
  std::string child;
  Pose T_parent_child = Pose::Identity();  ///< maps points from child into parent
};

class StaticFrames {
 public:
  /// Reads `frames:`, a list of {parent, child, xyz_m: [x, y, z], and either rpy_rad: [r, p, y]
  /// (fixed axes, R = Rz Ry Rx) or quaternion_xyzw: [x, y, z, w] (unit within 1e-3)}.
  /// Throws ConfigError naming the entry (frames[3].child) on any problem, including a second
  /// parent for a frame or a cycle.
  static StaticFrames fromConfig(ConfigReader& reader);

  /// Builds from a list, with the same checks (throws ConfigError).
  static StaticFrames fromList(std::vector<StaticFrame> frames);

  const std::vector<StaticFrame>& frames() const { return frames_; }

  /// T_target_source through the tree (both frames must be connected).
  Result<Pose> lookup(const std::string& target, const std::string& source) const;

  /// Frames without a parent in this tree (where the tree hangs from the rest of tf).
  std::vector<std::string> roots() const;

 private:
  /// T_root_frame and its root.
  struct Chain {
    std::string root;
    Pose T_root_frame;
  };
  Chain toRoot(const std::string& frame) const;
  bool known(const std::string& frame) const;

  std::vector<StaticFrame> frames_;
  std::map<std::string, std::size_t> by_child_;
};

}  // namespace planetary_perception

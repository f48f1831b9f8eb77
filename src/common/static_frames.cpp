#include "planetary_perception/common/static_frames.h"

#include <set>

#include "planetary_perception/common/pose_yaml.h"

namespace planetary_perception {

StaticFrames StaticFrames::fromConfig(ConfigReader& reader) {
  std::vector<StaticFrame> frames;
  std::vector<ConfigReader> entries = reader.list("frames", true);
  if (entries.empty()) reader.fail("frames", "must list at least one transform");
  for (ConfigReader& e : entries) {
    StaticFrame f;
    e.require("parent", f.parent, frameId());
    e.require("child", f.child, frameId());
    f.T_parent_child = readPose(e);
    frames.push_back(f);
  }
  try {
    return fromList(std::move(frames));
  } catch (const ConfigError& e) {
    reader.fail("frames", e.what());
  }
}

StaticFrames StaticFrames::fromList(std::vector<StaticFrame> frames) {
  StaticFrames tree;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const StaticFrame& f = frames[i];
    const std::string where = "entry " + std::to_string(i) + " (" + f.parent + " -> " + f.child + ")";
    if (f.parent.empty() || f.child.empty()) throw ConfigError(where + ": empty frame id");
    if (f.parent == f.child) throw ConfigError(where + ": a frame cannot be its own parent");
    if (!isValidPose(f.T_parent_child, 1e-6)) throw ConfigError(where + ": not a rigid transform");
    auto [it, inserted] = tree.by_child_.emplace(f.child, i);
    if (!inserted)
      throw ConfigError(where + ": '" + f.child + "' already has parent '" + frames[it->second].parent +
                        "' (tf allows one parent per frame)");
  }
  tree.frames_ = std::move(frames);
  // A cycle means some walk towards the root comes back to where it started.
  for (const auto& [child, index] : tree.by_child_) {
    std::set<std::string> seen{child};
    for (std::string f = tree.frames_[index].parent; tree.by_child_.count(f);
         f = tree.frames_[tree.by_child_.at(f)].parent)
      if (!seen.insert(f).second) throw ConfigError("frames form a cycle through '" + f + "'");
  }
  return tree;
}

bool StaticFrames::known(const std::string& frame) const {
  if (by_child_.count(frame)) return true;
  for (const StaticFrame& f : frames_)
    if (f.parent == frame) return true;
  return false;
}

StaticFrames::Chain StaticFrames::toRoot(const std::string& frame) const {
  Chain chain{frame, Pose::Identity()};
  for (auto it = by_child_.find(frame); it != by_child_.end(); it = by_child_.find(chain.root)) {
    const StaticFrame& f = frames_[it->second];
    chain.T_root_frame = f.T_parent_child * chain.T_root_frame;
    chain.root = f.parent;
  }
  return chain;
}

Result<Pose> StaticFrames::lookup(const std::string& target, const std::string& source) const {
  for (const std::string& f : {target, source})
    if (!known(f)) return Result<Pose>::failure("frame '" + f + "' is not in the static frames");
  const Chain t = toRoot(target), s = toRoot(source);
  if (t.root != s.root)
    return Result<Pose>::failure("frames '" + target + "' and '" + source + "' are not connected (roots '" + t.root +
                                 "' and '" + s.root + "')");
  return Result<Pose>::success(t.T_root_frame.inverse() * s.T_root_frame);
}

std::vector<std::string> StaticFrames::roots() const {
  std::set<std::string> roots;
  for (const StaticFrame& f : frames_)
    if (!by_child_.count(f.parent)) roots.insert(f.parent);
  return {roots.begin(), roots.end()};
}

}  // namespace planetary_perception

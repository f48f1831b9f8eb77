// The dense synthetic depot the tube-localization tests render their views of (seed 3, the
// grasshopper rig at 612x512, all lights), built once per test program.
#pragma once

#include "planetary_perception/world/renderer.h"
#include "planetary_perception/world/rigs.h"

namespace planetary_perception::testing {

struct RenderedDepot {
  world::Scene scene = world::generateScene(world::SceneConfig::depot(true, 3));
  world::Renderer renderer{scene};
  StereoCamera rig = world::makeStereo(*world::rigSpec("grasshopper"), 0.25);

  /// The rectified pair seen from T_map_cam (left optical frame).
  world::Renderer::StereoPair render(const Pose& T_map_cam) const {
    return renderer.renderStereo(rig, T_map_cam, *world::Lighting::lab("all"), {});
  }
};

inline const RenderedDepot& depot() {
  static const RenderedDepot d;
  return d;
}

}  // namespace planetary_perception::testing

// Per-pixel class labels shared by the world renderer, the segmentation networks and the nodes
// that consume their masks (mono8 label images hold these values).
#pragma once

#include <cstdint>

namespace planetary_perception::labels {

inline constexpr std::uint8_t kSand = 0;  ///< sand, soil and dust: may move before Fetch arrives
inline constexpr std::uint8_t kRock = 1;  ///< rocks and bedrock: the landmarks
inline constexpr std::uint8_t kTube = 2;  ///< sample tube
inline constexpr std::uint8_t kSky = 3;   ///< above the horizon
inline constexpr std::uint8_t kUnknown = 255;

inline const char* name(std::uint8_t label) {
  switch (label) {
    case kSand:
      return "sand";
    case kRock:
      return "rock";
    case kTube:
      return "tube";
    case kSky:
      return "sky";
    default:
      return "unknown";
  }
}

}  // namespace planetary_perception::labels

// Horizon views of synthetic sites for sky / terrain segmentation: mast cameras at random places,
// headings and pitches under random suns, each image with its labels (labels::kSky above the
// horizon). Written as a labelled-image folder:
//   index.csv           image,labels (paths relative to the folder; labels in common/labels.h values)
//   views/<n>.png, views/<n>_labels.png
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "planetary_perception/common/result.h"

namespace planetary_perception::world {

struct HorizonViewsConfig {
  int views = 200;
  int scenes = 4;  ///< site presets with seeds seed, seed + 1, ...; views are shared out among them
  std::vector<std::string> rigs{"construction", "grasshopper"};
  double scale = 0.25;  ///< resolution scale of the 2448x2048 rigs (the construction rig stays 484x366)
  double min_height_m = 0.7, max_height_m = 2.2;   ///< camera above the ground (hazcam to mast)
  double min_pitch_deg = -10, max_pitch_deg = 12;  ///< optical axis above the horizontal
  std::uint64_t seed = 1;
  bool progress = true;

  /// Empty when usable, else what is wrong (naming the option).
  std::string problem() const;
};

/// Renders and writes the views; fails naming what could not be written. Returns their count.
Result<int> writeHorizonViews(const HorizonViewsConfig& config, const std::string& folder);

}  // namespace planetary_perception::world

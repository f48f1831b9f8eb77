// Parameters of the segmentation node (config/segmentation.yaml).
#pragma once

#include <string>
#include <vector>

#include "planetary_perception/common/config.h"

namespace planetary_perception::segmentation {

struct SegmentationConfig {
  struct MaskSpec {
    std::string class_name;
    double threshold = 0.5;  ///< minimum class probability
    int min_blob_px = 0;     ///< connected blobs smaller than this are dropped
  };
  std::string model;            ///< ONNX file (with its YAML beside it)
  std::vector<MaskSpec> masks;  ///< one mono8 0/255 mask topic per entry: mask_<class>
  /// Keep the model's top_connected classes (its YAML: sky) only where they reach the image's top
  /// row; false: the network's labels alone (a camera rolled so far that the sky meets a side edge only).
  bool top_connected = true;
  /// Apply the model's edge_refinement (its YAML: the sky model's guided filter); false: the
  /// network's boundaries, as coarse as its working width.
  bool edge_refinement = true;
  bool publish_overlay = true;  ///< colour overlay for rviz
  double overlay_alpha = 0.45;  ///< weight of the class colours in the overlay

  static SegmentationConfig fromConfig(ConfigReader& r) {
    SegmentationConfig c;
    r.require("model", c.model, nonEmpty());
    for (ConfigReader& m : r.list("masks")) {
      MaskSpec spec;
      m.require("class", spec.class_name, nonEmpty());
      m.read("threshold", spec.threshold, inRange(0.0, 1.0));
      m.read("min_blob_px", spec.min_blob_px, nonNegative<int>());
      c.masks.push_back(spec);
    }
    r.read("top_connected", c.top_connected);
    r.read("edge_refinement", c.edge_refinement);
    r.read("publish_overlay", c.publish_overlay);
    r.read("overlay_alpha", c.overlay_alpha, inRange(0.0, 1.0));
    return c;
  }
};

}  // namespace planetary_perception::segmentation

// What the depot_publisher node publishes from a capture dataset (config/depot_publisher.yaml):
// the reference cameras (Mars 2020's views of the depot) and the tube as static tf, and one
// capture as the Fetch rover's stereo pair.
#pragma once

#include <string>
#include <vector>

#include "planetary_perception/common/config.h"
#include "planetary_perception/common/result.h"
#include "planetary_perception/world/capture_grid.h"

namespace planetary_perception::world {

struct DepotPublisherConfig {
  std::string dataset;             ///< capture dataset folder (index.yaml)
  std::string density = "sparse";  ///< which depot of the dataset
  // Captures used as the Mars 2020 reference cameras m2020_camera_<k>, in order of view angle.
  std::string reference_light = "all";
  std::string reference_rig = "grasshopper";
  double reference_height_m = 1.6;
  double reference_distance_m = 2.0;
  std::string fetch_capture;  ///< id of the capture published as the Fetch stereo pair
  double rate_hz = 1.0;       ///< how often the Fetch pair is published
  std::string camera_namespace = "fetch_camera";

  static DepotPublisherConfig fromConfig(ConfigReader& reader);
};

/// The reference captures of a dataset, sorted by view angle; fails when none match.
Result<std::vector<Capture>> referenceCaptures(const CaptureDataset& ds, const DepotPublisherConfig& cfg);
/// The Fetch capture; fails naming the id when it is not in the dataset.
Result<Capture> fetchCapture(const CaptureDataset& ds, const DepotPublisherConfig& cfg);

}  // namespace planetary_perception::world

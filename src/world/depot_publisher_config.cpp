#include "planetary_perception/world/depot_publisher_config.h"

#include <algorithm>
#include <cmath>

#include "planetary_perception/world/rigs.h"

namespace planetary_perception::world {

DepotPublisherConfig DepotPublisherConfig::fromConfig(ConfigReader& r) {
  DepotPublisherConfig c;
  r.require("dataset", c.dataset, nonEmpty());
  r.read("density", c.density, oneOf({"dense", "sparse"}));
  r.read("reference_light", c.reference_light, oneOf({"all", "north", "east", "south", "west"}));
  r.read("reference_rig", c.reference_rig, oneOf({"grasshopper", "flea"}));
  r.read("reference_height_m", c.reference_height_m, positive<double>());
  r.read("reference_distance_m", c.reference_distance_m, positive<double>());
  r.require("fetch_capture", c.fetch_capture, nonEmpty());
  r.read("rate_hz", c.rate_hz, inRange(0.01, 100.0));
  r.read("camera_namespace", c.camera_namespace, nonEmpty());
  return c;
}

Result<std::vector<Capture>> referenceCaptures(const CaptureDataset& ds, const DepotPublisherConfig& cfg) {
  std::vector<Capture> refs;
  for (const Capture& c : ds.captures)
    if (c.density == cfg.density && c.condition == "clean" && c.light == cfg.reference_light &&
        c.rig == cfg.reference_rig && std::abs(c.height_m - cfg.reference_height_m) < 1e-6 &&
        std::abs(c.distance_m - cfg.reference_distance_m) < 1e-6)
      refs.push_back(c);
  if (refs.empty())
    return Result<std::vector<Capture>>::failure(
        ds.folder + ": no capture of the " + cfg.density + " depot with light " + cfg.reference_light + ", rig " +
        cfg.reference_rig + ", height " + std::to_string(cfg.reference_height_m) + " m and distance " +
        std::to_string(cfg.reference_distance_m) + " m to use as references");
  std::stable_sort(refs.begin(), refs.end(),
                   [](const Capture& a, const Capture& b) { return a.angle_deg < b.angle_deg; });
  return Result<std::vector<Capture>>::success(refs);
}

Result<Capture> fetchCapture(const CaptureDataset& ds, const DepotPublisherConfig& cfg) {
  for (const Capture& c : ds.captures)
    if (c.id == cfg.fetch_capture) return Result<Capture>::success(c);
  return Result<Capture>::failure(ds.folder + ": no capture '" + cfg.fetch_capture + "' (see index.csv)");
}

}  // namespace planetary_perception::world

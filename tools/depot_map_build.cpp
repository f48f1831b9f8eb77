// depot_map_build: a depot map (tube_localization/depot_map.h) from captures of a capture dataset
// (world_capture_grid): their rectified pairs and camera_info as the Mars 2020 reference pairs, rock
// masks from the exact labels (as operators would segment them), the scene's tube; then the
// reference features, computed and cached once.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>

#include <opencv2/imgcodecs.hpp>

#include "planetary_perception/common/camera_info_io.h"
#include "planetary_perception/common/cli.h"
#include "planetary_perception/common/labels.h"
#include "planetary_perception/common/memory.h"
#include "planetary_perception/tube_localization/depot_map.h"
#include "planetary_perception/world/capture_grid.h"

namespace pp = planetary_perception;
namespace tl = planetary_perception::tube_localization;
namespace fs = std::filesystem;

int main(int argc, char** argv) {
  std::string data, out, density = "dense", light = "all", rig = "grasshopper", condition = "clean";
  std::vector<std::string> ids;
  pp::world::CaptureFilter filter;  // single density, light, rig and condition: one scene as seen once
  bool no_features = false;
  pp::CommandLine cli("depot_map_build",
                      "Builds a depot map from captures of one scene of a capture dataset: the captures chosen\n"
                      "by --ids, or by density, light, rig and (optionally) distances, angles and heights.");
  cli.option("data", data, "capture dataset folder (world_capture_grid)", true);
  cli.option("out", out, "depot map folder to write (must not hold a depot map already)", true);
  cli.option("ids", ids, "capture ids (comma-separated; overrides the filters)");
  cli.option("density", density, "scene: dense or sparse");
  cli.option("light", light, "lighting of the references");
  cli.option("rig", rig, "camera rig of the references");
  cli.option("condition", condition, "scene condition of the references (Mars 2020 saw the depot clean)");
  cli.option("distances", filter.distances_m, "distances from the tube [m] (default: all)");
  cli.option("angles", filter.angles_deg, "view angles [deg] (default: all)");
  cli.option("heights", filter.heights_m, "camera heights [m] (default: all)");
  cli.flag("no-features", no_features, "do not compute the feature caches now");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  pp::keepFreedMemory();  // SIFT's scale space, reused from image to image
  const auto ds = pp::world::loadCaptureDataset(data);
  if (!ds) return cli.fail(ds.error(), 1);
  if (fs::exists(out + "/depot_map.yaml")) return cli.fail(out + " holds a depot map already", 2);

  filter.densities = {density}, filter.lights = {light}, filter.rigs = {rig}, filter.conditions = {condition};
  std::vector<const pp::world::Capture*> chosen;
  const std::set<std::string> wanted(ids.begin(), ids.end());
  for (const auto& c : ds->captures)
    if (wanted.empty() ? filter.matches(c) : wanted.count(c.id) > 0) chosen.push_back(&c);
  if (chosen.empty()) return cli.fail("no capture of " + data + " matches the selection", 2);
  if (!wanted.empty() && chosen.size() != wanted.size()) return cli.fail("some --ids are not in " + data, 2);
  for (const auto* c : chosen) {
    if (c->density != chosen.front()->density) return cli.fail("the captures come from more than one scene", 2);
    if (c->labels_left.empty()) return cli.fail(c->id + ": the dataset has no labels (rock masks)", 2);
  }

  std::error_code ec;
  fs::create_directories(out + "/references", ec);
  if (ec) return cli.fail(out + ": " + ec.message(), 1);
  tl::DepotMap map;
  map.folder = out;
  for (const auto* c : chosen) {
    tl::DepotReference ref;
    ref.id = c->id;
    const std::string base = "references/" + c->id + "_";
    ref.left = base + "left.png", ref.right = base + "right.png";
    ref.mask_left = base + "mask_left.png", ref.mask_right = base + "mask_right.png";
    ref.camera_info_left = base + "camera_info_left.yaml", ref.camera_info_right = base + "camera_info_right.yaml";
    ref.T_map_cam = c->T_map_cam;
    for (auto [from, to] : {std::pair{&c->left, &ref.left}, std::pair{&c->right, &ref.right}}) {
      fs::copy_file(ds->path(*from), map.path(*to), fs::copy_options::overwrite_existing, ec);
      if (ec) return cli.fail(ds->path(*from) + ": " + ec.message(), 1);
    }
    for (auto [from, to] : {std::pair{&c->labels_left, &ref.mask_left}, std::pair{&c->labels_right, &ref.mask_right}}) {
      const cv::Mat labels = cv::imread(ds->path(*from), cv::IMREAD_GRAYSCALE);
      if (labels.empty()) return cli.fail(ds->path(*from) + ": cannot read", 1);
      if (!cv::imwrite(map.path(*to), cv::Mat(labels == pp::labels::kRock)))
        return cli.fail(map.path(*to) + ": cannot write", 1);
    }
    const auto& r = ds->rigs.at(c->rig);
    ref.info_left = r.left, ref.info_right = r.right;
    for (auto [info, to] : {std::pair{&r.left, &ref.camera_info_left}, std::pair{&r.right, &ref.camera_info_right}})
      if (auto s = pp::writeCameraInfoYaml(*info, map.path(*to)); !s) return cli.fail(s.error(), 1);
    map.references.push_back(ref);
  }
  const auto& scene = ds->scene(*chosen.front());
  map.tubes.push_back({scene.tube_id, scene.T_map_tube});
  if (auto s = tl::saveDepotMap(map); !s) return cli.fail(s.error(), 1);
  // Read back through the checking loader: what is written is what the node will accept.
  const auto loaded = tl::loadDepotMap(out);
  if (!loaded) return cli.fail("the written map does not load: " + loaded.error(), 1);
  if (!no_features)
    for (const auto& ref : loaded->references) {
      const auto f = tl::referenceFeatures(*loaded, ref);
      if (!f) return cli.fail(f.error(), 1);
      if (!f->note.empty()) std::fprintf(stderr, "depot_map_build: %s: %s\n", ref.id.c_str(), f->note.c_str());
    }
  std::printf("wrote %s: %zu reference pairs, tube %s\n", (out + "/depot_map.yaml").c_str(), map.references.size(),
              map.tubes.front().id.c_str());
  return 0;
}

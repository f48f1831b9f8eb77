// world_export: writes a synthetic scene's ground-truth terrain (DEM GeoTIFF and point cloud)
// for map-accuracy checks, and its scene YAML.
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "planetary_perception/common/cli.h"
#include "planetary_perception/world/export.h"

namespace pp = planetary_perception;

int main(int argc, char** argv) {
  std::string out, scene_file, preset = "site";
  double cell = 0.05;
  int seed = 1;
  pp::CommandLine cli("world_export",
                      "Writes the ground truth of a synthetic terrain: dem.tif (top surface of sand, rocks and tube,\n"
                      "float32 metres in the map frame), terrain.pcd (the same as points) and scene.yaml.");
  cli.option("out", out, "output folder", true);
  cli.option("scene", scene_file, "scene YAML (SceneConfig keys); overrides --preset");
  cli.option("preset", preset, "site (40 m x 50 m), depot-dense or depot-sparse (4 m x 6 m)");
  cli.option("seed", seed, "scene seed for a preset");
  cli.option("cell", cell, "DEM cell [m]");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  if (seed < 0 || !(cell > 0.0005 && cell < 100)) {
    std::fprintf(stderr, "world_export: need --seed >= 0 and --cell in (0.0005, 100) m\n");
    return 2;
  }
  pp::world::SceneConfig cfg;
  try {
    auto chosen = scene_file.empty()
                      ? pp::world::SceneConfig::preset(preset, static_cast<std::uint64_t>(seed))
                      : pp::Result<pp::world::SceneConfig>::success(pp::world::SceneConfig::fromFile(scene_file));
    if (!chosen) throw pp::ConfigError(chosen.error());
    cfg = *chosen;
  } catch (const pp::ConfigError& e) {
    std::fprintf(stderr, "world_export: %s\n", e.what());
    return 2;
  }
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) {
    std::fprintf(stderr, "world_export: %s: %s\n", out.c_str(), ec.message().c_str());
    return 1;
  }
  const pp::world::Scene scene = pp::world::generateScene(cfg);
  const pp::world::Renderer renderer(scene);
  const pp::world::Dem dem = pp::world::groundTruthDem(renderer, cell);
  for (const pp::Status& s : {pp::writeDemGeoTiff(dem, out + "/dem.tif", pp::world::kGroundTruthDemSource),
                              pp::world::writeDemPointCloud(dem, out + "/terrain.pcd")})
    if (!s) return cli.fail(s.error(), 1);
  std::ofstream(out + "/scene.yaml") << cfg.toYaml();
  std::printf("wrote %s/dem.tif (%d x %d cells of %.3f m), %s/terrain.pcd, %s/scene.yaml\n", out.c_str(),
              dem.height.cols, dem.height.rows, cell, out.c_str(), out.c_str());
  return 0;
}

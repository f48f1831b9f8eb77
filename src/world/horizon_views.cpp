#include "planetary_perception/world/horizon_views.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "file_io.h"
#include "planetary_perception/common/progress.h"
#include "planetary_perception/world/noise.h"
#include "planetary_perception/world/renderer.h"
#include "planetary_perception/world/rigs.h"
#include "planetary_perception/world/scene.h"

namespace planetary_perception::world {

std::string HorizonViewsConfig::problem() const {
  if (views < 1) return "views must be at least 1";
  if (scenes < 1) return "scenes must be at least 1";
  if (rigs.empty()) return "rigs must name at least one rig";
  for (const auto& r : rigs)
    if (!rigSpec(r)) return rigSpec(r).error();
  if (!(scale > 0.01 && scale <= 2)) return "scale must be in (0.01, 2]";
  if (!(min_height_m > 0 && min_height_m <= max_height_m)) return "heights must satisfy 0 < min <= max";
  if (!(min_pitch_deg >= -80 && min_pitch_deg <= max_pitch_deg && max_pitch_deg <= 80))
    return "pitches must satisfy -80 <= min <= max <= 80 [deg]";
  return "";
}

Result<int> writeHorizonViews(const HorizonViewsConfig& cfg, const std::string& folder) {
  using R = Result<int>;
  if (const std::string p = cfg.problem(); !p.empty()) return R::failure(p);
  std::error_code ec;
  std::filesystem::create_directories(folder + "/views", ec);
  if (ec) return R::failure(folder + "/views: " + ec.message());
  std::ostringstream index;
  index << "image,labels\n";
  Progress progress(static_cast<std::size_t>(cfg.views), "views", cfg.progress);
  int written = 0;
  for (int s = 0; s < cfg.scenes; ++s) {
    const SceneConfig scene_cfg = SceneConfig::site(cfg.seed + static_cast<std::uint64_t>(s));
    const Scene scene = generateScene(scene_cfg);
    const Renderer renderer(scene);
    Rng rng(mix64(cfg.seed * 7919 + static_cast<std::uint64_t>(s)));
    const int n = cfg.views / cfg.scenes + (s < cfg.views % cfg.scenes ? 1 : 0);
    for (int v = 0; v < n; ++v, ++written) {
      // Rigs in turn within each scene, so that the first views of a larger set are a smaller set.
      const std::string rig_name = cfg.rigs[static_cast<std::size_t>(v) % cfg.rigs.size()];
      const RigSpec spec = *rigSpec(rig_name);
      const StereoCamera rig = makeStereo(spec, rig_name == "construction" ? 1.0 : cfg.scale);
      // Inside the middle 60 % of the site, so that most of what is seen is terrain, not its edge.
      const double x = rng.uniform(-0.3, 0.3) * scene_cfg.size_x_m, y = rng.uniform(-0.3, 0.3) * scene_cfg.size_y_m;
      const double heading = rng.uniform(0, 2 * M_PI);
      const double pitch = rng.uniform(cfg.min_pitch_deg, cfg.max_pitch_deg) * M_PI / 180;
      const Eigen::Vector3d eye(x, y, scene.groundHeight(x, y) + rng.uniform(cfg.min_height_m, cfg.max_height_m));
      const Eigen::Vector3d ahead(std::cos(pitch) * std::cos(heading), std::cos(pitch) * std::sin(heading),
                                  std::sin(pitch));
      const Lighting sun = Lighting::sun(rng.uniform(0, 360), rng.uniform(8, 70));
      RenderOptions opt;
      opt.colour = false;
      opt.shadows = true;
      opt.noise_seed = rng.next();
      const RenderedImage view = renderer.render(rig.left(), lookAt(eye, eye + ahead), sun, opt);
      char name[32];
      std::snprintf(name, sizeof name, "views/%04d", written);
      const std::string base = name;
      if (auto st = writeImage(folder + "/" + base + ".png", view.image); !st) return R::failure(st.error());
      if (auto st = writeImage(folder + "/" + base + "_labels.png", view.labels); !st) return R::failure(st.error());
      index << base << ".png," << base << "_labels.png\n";
      progress.advance();
    }
  }
  if (auto st = writeText(folder + "/index.csv", index.str()); !st) return R::failure(st.error());
  return R::success(written);
}

}  // namespace planetary_perception::world

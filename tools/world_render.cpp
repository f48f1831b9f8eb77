// world_render: one stereo view of a synthetic scene from any pose, to rehearse a viewpoint.
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <yaml-cpp/yaml.h>
#include <opencv2/imgcodecs.hpp>

#include "planetary_perception/common/camera_info_io.h"
#include "planetary_perception/common/cli.h"
#include "planetary_perception/common/pose_yaml.h"
#include "planetary_perception/world/renderer.h"
#include "planetary_perception/world/rigs.h"

namespace pp = planetary_perception;
namespace w = planetary_perception::world;

int main(int argc, char** argv) {
  std::string out, scene_file, preset = "depot-dense", rig_name = "grasshopper", light = "all";
  std::vector<double> eye{1.0, -1.0, 1.2}, target{0.0, 0.0, 0.0}, sun;
  double scale = 0.5;
  int seed = 1;
  pp::CommandLine cli("world_render",
                      "Renders one stereo view of a synthetic scene from any camera position looking at a target:\n"
                      "left.png, right.png, labels_left.png, depth_left.tiff, the rig's camera_info and the pose\n"
                      "T_map_cam of the left optical frame (pose.yaml).");
  cli.option("out", out, "output folder", true);
  cli.option("scene", scene_file, "scene YAML (SceneConfig keys); overrides --preset");
  cli.option("preset", preset, "depot-dense, depot-sparse or site");
  cli.option("seed", seed, "scene seed for a preset");
  cli.option("rig", rig_name, "grasshopper, flea or construction");
  cli.option("scale", scale, "resolution scale");
  cli.option("eye", eye, "camera position x,y,z in the map frame [m]");
  cli.option("target", target, "point looked at x,y,z [m]");
  cli.option("light", light, "lab lighting: all, north, east, south, west");
  cli.option("sun", sun, "a sun instead: azimuth,elevation [deg] (azimuth clockwise from north)");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  auto fail = [&cli](const std::string& what, int code) { return cli.fail(what, code); };
  if (eye.size() != 3 || target.size() != 3 || (!sun.empty() && sun.size() != 2))
    return fail("--eye and --target take x,y,z and --sun azimuth,elevation", 2);
  if (seed < 0 || !(scale > 0.01 && scale <= 2)) return fail("need --seed >= 0 and --scale in (0.01, 2]", 2);
  const auto spec = w::rigSpec(rig_name);
  if (!spec) return fail(spec.error(), 2);
  auto lighting =
      sun.empty() ? w::Lighting::lab(light) : pp::Result<w::Lighting>::success(w::Lighting::sun(sun[0], sun[1]));
  if (!lighting) return fail(lighting.error(), 2);
  w::SceneConfig cfg;
  try {
    auto chosen = scene_file.empty() ? w::SceneConfig::preset(preset, static_cast<std::uint64_t>(seed))
                                     : pp::Result<w::SceneConfig>::success(w::SceneConfig::fromFile(scene_file));
    if (!chosen) return fail(chosen.error(), 2);
    cfg = *chosen;
  } catch (const pp::ConfigError& e) {
    return fail(e.what(), 2);
  }
  const Eigen::Vector3d e(eye[0], eye[1], eye[2]), t(target[0], target[1], target[2]);
  if ((e - t).norm() < 1e-6) return fail("--eye and --target must differ", 2);
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) return fail(out + ": " + ec.message(), 1);

  const w::Scene scene = w::generateScene(cfg);
  const w::Renderer renderer(scene);
  const pp::StereoCamera rig = w::makeStereo(*spec, scale);
  const pp::Pose T_map_cam = w::lookAt(e, t);
  w::RenderOptions opt;
  opt.colour = spec->colour;
  const auto pair = renderer.renderStereo(rig, T_map_cam, *lighting, opt);
  const auto [left_info, right_info] = w::stereoCameraInfo(rig, rig_name);
  bool ok = cv::imwrite(out + "/left.png", pair.left.image) && cv::imwrite(out + "/right.png", pair.right.image) &&
            cv::imwrite(out + "/labels_left.png", pair.left.labels) &&
            cv::imwrite(out + "/depth_left.tiff", pair.left.depth);
  ok = ok && pp::writeCameraInfoYaml(left_info, out + "/left.yaml").ok() &&
       pp::writeCameraInfoYaml(right_info, out + "/right.yaml").ok();
  YAML::Emitter pose;
  pose.SetDoublePrecision(17);
  pose << YAML::BeginMap << YAML::Key << "T_map_cam" << YAML::Value << YAML::BeginMap;
  pp::emitPose(pose, T_map_cam);
  pose << YAML::EndMap << YAML::Key << "visible_rocks" << YAML::Value << w::visibleRocks(scene, pair.left)
       << YAML::EndMap;
  std::ofstream(out + "/pose.yaml") << pose.c_str() << "\n" << std::flush;
  std::ofstream(out + "/scene.yaml") << cfg.toYaml() << std::flush;
  if (!ok) return fail("cannot write into " + out, 1);
  std::printf("wrote a %dx%d %s stereo pair to %s (%d rocks of 10 cm or more visible)\n", rig.left().width(),
              rig.left().height(), rig_name.c_str(), out.c_str(), w::visibleRocks(scene, pair.left));
  return 0;
}

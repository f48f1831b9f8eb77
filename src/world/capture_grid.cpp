#include "planetary_perception/world/capture_grid.h"

#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>
#include <thread>
#include <type_traits>

#include <yaml-cpp/yaml.h>
#include <opencv2/imgcodecs.hpp>

#include "file_io.h"
#include "planetary_perception/common/camera_info_io.h"
#include "planetary_perception/common/config.h"
#include "planetary_perception/common/pose_yaml.h"
#include "planetary_perception/common/progress.h"
#include "planetary_perception/world/noise.h"
#include "planetary_perception/world/renderer.h"
#include "planetary_perception/world/rigs.h"

namespace planetary_perception::world {

namespace fs = std::filesystem;

namespace {

std::string captureId(const std::string& density, double d, double a, double h, const std::string& light,
                      const std::string& rig) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "%s_d%03ld_a%03ld_h%03ld_%s_%s", density.c_str(), std::lround(d * 100), std::lround(a),
                std::lround(h * 100), light.c_str(), rig.c_str());
  return buf;
}

}  // namespace

const std::vector<std::string>& conditionNames() {
  static const std::vector<std::string> names{"clean", "tube_half_buried", "tube_buried", "dusty"};
  return names;
}

std::string sceneKey(const std::string& density, const std::string& condition) {
  return condition == "clean" ? density : density + "_" + condition;
}

SceneConfig conditionScene(SceneConfig sc, const std::string& condition) {
  if (condition == "tube_half_buried" || condition == "tube_buried") {
    sc.tube_drift_m = (condition == "tube_buried" ? 1.5 : 0.5) * sc.tube_diameter_m;
    sc.drift_height_m = 0.03;
  } else if (condition == "dusty") {
    sc.dust = 0.5;
  }
  return sc;
}

bool CaptureFilter::matches(const Capture& c) const {
  const auto among = [](const auto& set, const auto& v) {
    return set.empty() || std::any_of(set.begin(), set.end(), [&v](const auto& s) {
             if constexpr (std::is_same_v<std::decay_t<decltype(v)>, double>)
               return std::abs(s - v) < 1e-9;  // values typed on a command line
             else
               return s == v;
           });
  };
  return among(densities, c.density) && among(conditions, c.condition) && among(lights, c.light) &&
         among(rigs, c.rig) && among(distances_m, c.distance_m) && among(angles_deg, c.angle_deg) &&
         among(heights_m, c.height_m);
}

std::string CaptureGridConfig::problem() const {
  std::set<std::string> known_lights{"all", "north", "east", "south", "west"};
  for (const auto& d : densities)
    if (d != "dense" && d != "sparse") return "density '" + d + "' is not dense or sparse";
  for (const auto& l : lights)
    if (!known_lights.count(l)) return "light '" + l + "' is not all, north, east, south or west";
  for (const auto& r : rigs)
    if (r != "grasshopper" && r != "flea") return "rig '" + r + "' is not grasshopper or flea";
  for (const auto& c : conditions)
    if (std::find(conditionNames().begin(), conditionNames().end(), c) == conditionNames().end())
      return "condition '" + c + "' is not clean, tube_half_buried, tube_buried or dusty";
  for (double d : distances_m)
    if (!(d > 0.1 && d < 100)) return "distance " + std::to_string(d) + " m is not in (0.1, 100)";
  for (double h : heights_m)
    if (!(h > 0.05 && h < 100)) return "height " + std::to_string(h) + " m is not in (0.05, 100)";
  for (double a : angles_deg)
    if (!std::isfinite(a)) return "an angle is not finite";
  if (!(scale > 0.01 && scale <= 2.0)) return "scale " + std::to_string(scale) + " is not in (0.01, 2]";
  if (jobs < 1) return "jobs must be at least 1";
  if (size() == 0) return "the grid is empty";
  return "";
}

std::size_t CaptureGridConfig::size() const {
  return densities.size() * conditions.size() * distances_m.size() * angles_deg.size() * heights_m.size() *
         lights.size() * rigs.size();
}

Result<CaptureDataset> writeCaptureGrid(const CaptureGridConfig& cfg, const std::string& folder) {
  using R = Result<CaptureDataset>;
  if (const std::string p = cfg.problem(); !p.empty()) return R::failure("capture grid: " + p);
  std::error_code ec;
  fs::create_directories(fs::path(folder) / "cameras", ec);
  if (ec) return R::failure(folder + ": cannot create folder: " + ec.message());

  CaptureDataset ds;
  ds.folder = folder;
  ds.scale = cfg.scale;
  std::map<std::string, StereoCamera> stereo;
  std::map<std::string, RigSpec> specs;
  for (const auto& name : cfg.rigs) {
    const RigSpec spec = *rigSpec(name);
    specs.emplace(name, spec);
    stereo.emplace(name, makeStereo(spec, cfg.scale));
    auto [left, right] = stereoCameraInfo(stereo.at(name), name);
    ds.rigs[name] = {left, right, spec.baseline_m};
    for (const auto& [side, info] : {std::pair{"left", left}, std::pair{"right", right}})
      if (auto s = writeCameraInfoYaml(info, folder + "/cameras/" + name + "_" + side + ".yaml"); !s)
        return R::failure(s.error());
  }

  // Scenes, one per density (each with its own seed) and condition (the same seed).
  std::map<std::string, Scene> scenes;
  for (const auto& density : cfg.densities)
    for (const auto& condition : cfg.conditions) {
      const std::string key = sceneKey(density, condition);
      const SceneConfig sc = conditionScene(
          SceneConfig::depot(density == "dense", mix64(cfg.seed * 31 + (density == "dense" ? 1 : 2))), condition);
      scenes.emplace(key, generateScene(sc));
      fs::create_directories(fs::path(folder) / key, ec);
      if (ec) return R::failure(folder + "/" + key + ": cannot create folder: " + ec.message());
      if (auto s = writeText(folder + "/" + key + "/scene.yaml", sc.toYaml()); !s) return R::failure(s.error());
      ds.scenes[key] = {key + "/scene.yaml", sc.tube_id, *scenes.at(key).T_map_tube};
    }

  // The plan: every combination, in a fixed order.
  for (const auto& density : cfg.densities)
    for (const auto& condition : cfg.conditions)
      for (double d : cfg.distances_m)
        for (double a : cfg.angles_deg)
          for (double h : cfg.heights_m)
            for (const auto& light : cfg.lights)
              for (const auto& rig : cfg.rigs) {
                Capture c;
                c.density = density, c.distance_m = d, c.angle_deg = a, c.height_m = h, c.light = light, c.rig = rig;
                c.condition = condition;
                const std::string key = sceneKey(density, condition);
                c.id = captureId(key, d, a, h, light, rig);
                const Scene& scene = scenes.at(key);
                const Eigen::Vector3d tube = scene.T_map_tube->translation();
                const double ar = a * M_PI / 180.0;
                Eigen::Vector3d eye = tube + d * Eigen::Vector3d(std::cos(ar), -std::sin(ar), 0.0);
                eye.z() = scene.ground.height(eye.x(), eye.y()) + h;
                const Pose T_map_plate = lookAt(eye, tube);
                c.T_map_cam = T_map_plate * specs.at(rig).T_plate_left;
                const std::string dir = key + "/" + c.id;
                c.left = dir + "/left.png";
                c.right = dir + "/right.png";
                if (cfg.labels) c.labels_left = dir + "/labels_left.png", c.labels_right = dir + "/labels_right.png";
                if (cfg.depth) c.depth_left = dir + "/depth_left.tiff";
                ds.captures.push_back(c);
              }

  std::map<std::string, std::unique_ptr<Renderer>> renderers;
  for (const auto& [key, scene] : scenes) renderers[key] = std::make_unique<Renderer>(scene);
  std::map<std::string, Lighting> lightings;
  for (const auto& l : cfg.lights) lightings[l] = *Lighting::lab(l);

  Progress progress(ds.captures.size(), "stereo pairs", cfg.progress);
  std::atomic<std::size_t> next{0};
  std::mutex error_mutex;
  std::string error;
  auto worker = [&] {
    for (std::size_t i = next++; i < ds.captures.size(); i = next++) {
      {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error.empty()) return;
      }
      Capture& c = ds.captures[i];
      RenderOptions opt;
      opt.colour = specs.at(c.rig).colour;
      opt.noise_seed = mix64(cfg.seed ^ hashString(c.id));
      const Renderer& renderer = *renderers.at(sceneKey(c.density, c.condition));
      const auto pair = renderer.renderStereo(stereo.at(c.rig), c.T_map_cam, lightings.at(c.light), opt);
      c.visible_rocks = visibleRocks(renderer.scene(), pair.left);
      fs::create_directories(fs::path(ds.path(c.left)).parent_path());
      std::vector<Status> written{writeImage(ds.path(c.left), pair.left.image),
                                  writeImage(ds.path(c.right), pair.right.image)};
      if (cfg.labels) {
        written.push_back(writeImage(ds.path(c.labels_left), pair.left.labels));
        written.push_back(writeImage(ds.path(c.labels_right), pair.right.labels));
      }
      if (cfg.depth) written.push_back(writeImage(ds.path(c.depth_left), pair.left.depth));
      for (const auto& s : written)
        if (!s) {
          std::lock_guard<std::mutex> lock(error_mutex);
          if (error.empty()) error = s.error();
        }
      progress.advance();
    }
  };
  std::vector<std::thread> threads;
  for (int j = 0; j < cfg.jobs; ++j) threads.emplace_back(worker);
  for (auto& t : threads) t.join();
  progress.finish();
  if (!error.empty()) return R::failure(error);

  // The index, written last so that a folder with an index is complete.
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::BeginMap << YAML::Key << "format" << YAML::Value << "planetary_perception/capture_grid";
  out << YAML::Key << "version" << YAML::Value << 1;
  out << YAML::Key << "synthetic" << YAML::Value << true;
  out << YAML::Key << "scale" << YAML::Value << cfg.scale;
  out << YAML::Key << "seed" << YAML::Value << static_cast<long long>(cfg.seed);
  out << YAML::Key << "rigs" << YAML::Value << YAML::BeginMap;
  for (const auto& [name, rig] : ds.rigs)
    out << YAML::Key << name << YAML::Value << YAML::BeginMap << YAML::Key << "left" << YAML::Value
        << "cameras/" + name + "_left.yaml" << YAML::Key << "right" << YAML::Value << "cameras/" + name + "_right.yaml"
        << YAML::Key << "baseline_m" << YAML::Value << rig.baseline_m << YAML::EndMap;
  out << YAML::EndMap;
  out << YAML::Key << "scenes" << YAML::Value << YAML::BeginMap;
  for (const auto& [density, entry] : ds.scenes) {
    out << YAML::Key << density << YAML::Value << YAML::BeginMap << YAML::Key << "scene" << YAML::Value
        << entry.scene_file << YAML::Key << "tube_id" << YAML::Value << entry.tube_id << YAML::Key << "T_map_tube"
        << YAML::Value << YAML::BeginMap;
    emitPose(out, entry.T_map_tube);
    out << YAML::EndMap << YAML::EndMap;
  }
  out << YAML::EndMap;
  out << YAML::Key << "captures" << YAML::Value << YAML::BeginSeq;
  std::ostringstream csv;
  csv.precision(17);
  csv << "id,density,distance_m,angle_deg,height_m,light,rig,visible_rocks,x_m,y_m,z_m,qx,qy,qz,qw,left,right\n";
  for (const Capture& c : ds.captures) {
    out << YAML::BeginMap;
    out << YAML::Key << "id" << YAML::Value << c.id << YAML::Key << "density" << YAML::Value << c.density;
    if (c.condition != "clean") out << YAML::Key << "condition" << YAML::Value << c.condition;
    out << YAML::Key << "distance_m" << YAML::Value << c.distance_m << YAML::Key << "angle_deg" << YAML::Value
        << c.angle_deg;
    out << YAML::Key << "height_m" << YAML::Value << c.height_m << YAML::Key << "light" << YAML::Value << c.light;
    out << YAML::Key << "rig" << YAML::Value << c.rig;
    out << YAML::Key << "visible_rocks" << YAML::Value << c.visible_rocks;
    out << YAML::Key << "left" << YAML::Value << c.left << YAML::Key << "right" << YAML::Value << c.right;
    if (!c.labels_left.empty())
      out << YAML::Key << "labels_left" << YAML::Value << c.labels_left << YAML::Key << "labels_right" << YAML::Value
          << c.labels_right;
    if (!c.depth_left.empty()) out << YAML::Key << "depth_left" << YAML::Value << c.depth_left;
    out << YAML::Key << "T_map_cam" << YAML::Value << YAML::BeginMap;
    emitPose(out, c.T_map_cam);
    out << YAML::EndMap << YAML::EndMap;
    const Eigen::Quaterniond q(c.T_map_cam.linear());
    const Eigen::Vector3d t = c.T_map_cam.translation();
    csv << c.id << ',' << c.density << ',' << c.distance_m << ',' << c.angle_deg << ',' << c.height_m << ',' << c.light
        << ',' << c.rig << ',' << c.visible_rocks << ',' << t.x() << ',' << t.y() << ',' << t.z() << ',' << q.x() << ','
        << q.y() << ',' << q.z() << ',' << q.w() << ',' << c.left << ',' << c.right << '\n';
  }
  out << YAML::EndSeq << YAML::EndMap;
  if (auto s = writeText(folder + "/index.csv", csv.str()); !s) return R::failure(s.error());
  if (auto s = writeText(folder + "/index.yaml", std::string(out.c_str()) + "\n"); !s) return R::failure(s.error());
  return R::success(std::move(ds));
}

Result<CaptureDataset> loadCaptureDataset(const std::string& folder) {
  using R = Result<CaptureDataset>;
  return readIndexFile<CaptureDataset>(folder + "/index.yaml", [&](ConfigReader& r) -> R {
    CaptureDataset ds;
    ds.folder = folder;
    std::string format;
    int version = 0;
    bool synthetic = true;
    int seed = 0;
    r.require("format", format, oneOf({"planetary_perception/capture_grid"}));
    r.require("version", version, inRange(1, 1));
    r.read("synthetic", synthetic);
    r.read("seed", seed);
    r.require("scale", ds.scale, positive<double>());
    ConfigReader rigs = r.child("rigs", true);
    for (const std::string& name : rigNames()) {
      if (!rigs.has(name)) continue;
      ConfigReader rig = rigs.child(name);
      std::string left, right;
      CaptureDataset::Rig entry;
      rig.require("left", left, nonEmpty());
      rig.require("right", right, nonEmpty());
      rig.require("baseline_m", entry.baseline_m, positive<double>());
      auto l = readCameraInfoYaml(ds.path(left));
      if (!l) return R::failure(l.error());
      auto rr = readCameraInfoYaml(ds.path(right));
      if (!rr) return R::failure(rr.error());
      entry.left = *l;
      entry.right = *rr;
      ds.rigs[name] = entry;
    }
    ConfigReader scenes = r.child("scenes", true);
    for (const std::string density : {"dense", "sparse"})
      for (const std::string& condition : conditionNames()) {
        const std::string key = sceneKey(density, condition);
        if (!scenes.has(key)) continue;
        ConfigReader s = scenes.child(key);
        CaptureDataset::SceneEntry entry;
        s.require("scene", entry.scene_file, nonEmpty());
        s.require("tube_id", entry.tube_id, nonEmpty());
        ConfigReader pose = s.child("T_map_tube", true);
        entry.T_map_tube = readPose(pose);
        ds.scenes[key] = entry;
      }
    for (ConfigReader& c : r.list("captures", true)) {
      Capture cap;
      c.require("id", cap.id, nonEmpty());
      c.require("density", cap.density, oneOf({"dense", "sparse"}));
      c.read("condition", cap.condition, oneOf(conditionNames()));
      c.require("distance_m", cap.distance_m, positive<double>());
      c.require("angle_deg", cap.angle_deg);
      c.require("height_m", cap.height_m, positive<double>());
      c.require("light", cap.light, oneOf({"all", "north", "east", "south", "west"}));
      c.require("rig", cap.rig, oneOf(rigNames()));
      c.read("visible_rocks", cap.visible_rocks, nonNegative<int>());
      c.require("left", cap.left, nonEmpty());
      c.require("right", cap.right, nonEmpty());
      c.read("labels_left", cap.labels_left);
      c.read("labels_right", cap.labels_right);
      c.read("depth_left", cap.depth_left);
      ConfigReader pose = c.child("T_map_cam", true);
      cap.T_map_cam = readPose(pose);
      if (!ds.rigs.count(cap.rig)) c.fail("rig", "'" + cap.rig + "' is not among the index's rigs");
      if (!ds.scenes.count(sceneKey(cap.density, cap.condition)))
        c.fail("density", "'" + sceneKey(cap.density, cap.condition) + "' is not among the index's scenes");
      ds.captures.push_back(cap);
    }
    return R::success(std::move(ds));
  });
}

}  // namespace planetary_perception::world

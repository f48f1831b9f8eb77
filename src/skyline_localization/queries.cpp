#include "planetary_perception/skyline_localization/queries.h"

#include <filesystem>
#include <fstream>

#include <yaml-cpp/yaml.h>

#include "planetary_perception/common/camera_info_io.h"

namespace planetary_perception::skyline {

namespace fs = std::filesystem;

Result<QuerySet> loadQuerySet(const std::string& folder) {
  using R = Result<QuerySet>;
  const std::string index = (fs::path(folder) / "queries.yaml").string();
  if (!fs::exists(index)) return R::failure(folder + ": no queries.yaml (not a query set)");
  QuerySet set;
  set.folder = folder;
  try {
    const YAML::Node root = YAML::LoadFile(index);
    const std::string info = (fs::path(folder) / root["camera_info"].as<std::string>()).string();
    const Result<CameraInfo> ci = readCameraInfoYaml(info);
    if (!ci) return R::failure(ci.error());
    set.camera_info = *ci;
    if (root["dem_identity"]) set.dem_identity = root["dem_identity"].as<std::string>();
    const YAML::Node list = root["queries"];
    if (!list || !list.IsSequence()) return R::failure(index + ": 'queries' must be a list");
    for (const YAML::Node& n : list) {
      Query q;
      q.image = (fs::path(folder) / n["image"].as<std::string>()).string();
      q.sky_mask = n["sky_mask"] ? (fs::path(folder) / n["sky_mask"].as<std::string>()).string() : "";
      q.x_m = n["x_m"].as<double>();
      q.y_m = n["y_m"].as<double>();
      q.heading_deg = n["heading_deg"].as<double>();
      q.pitch_deg = n["pitch_deg"] ? n["pitch_deg"].as<double>() : 0.0;
      q.roll_deg = n["roll_deg"] ? n["roll_deg"].as<double>() : 0.0;
      for (const std::string* f : {&q.image, &q.sky_mask})
        if (!f->empty() && !fs::exists(*f)) return R::failure(index + ": " + *f + " does not exist");
      set.queries.push_back(q);
    }
  } catch (const YAML::Exception& e) {
    return R::failure(index + ": " + e.what() + " (each query needs image, x_m, y_m and heading_deg)");
  }
  if (set.queries.empty()) return R::failure(index + ": lists no query");
  return R::success(std::move(set));
}

Status saveQuerySet(const QuerySet& set) {
  std::error_code ec;
  fs::create_directories(set.folder, ec);
  if (const Status s = writeCameraInfoYaml(set.camera_info, (fs::path(set.folder) / "camera_info.yaml").string()); !s)
    return s;
  YAML::Emitter y;
  y << YAML::BeginMap << YAML::Key << "camera_info" << YAML::Value << "camera_info.yaml";
  if (!set.dem_identity.empty()) y << YAML::Key << "dem_identity" << YAML::Value << set.dem_identity;
  y << YAML::Key << "queries" << YAML::Value << YAML::BeginSeq;
  for (const Query& q : set.queries) {
    y << YAML::Flow << YAML::BeginMap;
    y << YAML::Key << "image" << YAML::Value << fs::relative(q.image, set.folder).string();
    if (!q.sky_mask.empty())
      y << YAML::Key << "sky_mask" << YAML::Value << fs::relative(q.sky_mask, set.folder).string();
    y << YAML::Key << "x_m" << YAML::Value << q.x_m << YAML::Key << "y_m" << YAML::Value << q.y_m;
    y << YAML::Key << "heading_deg" << YAML::Value << q.heading_deg << YAML::Key << "pitch_deg" << YAML::Value
      << q.pitch_deg << YAML::Key << "roll_deg" << YAML::Value << q.roll_deg << YAML::EndMap;
  }
  y << YAML::EndSeq << YAML::EndMap;
  std::ofstream out((fs::path(set.folder) / "queries.yaml").string());
  out << "# Skyline localization queries (skyline_localization/queries.h): true positions in the DEM frame,\n"
         "# heading = REP 103 yaw of the optical axis (0 = east, counter-clockwise).\n"
      << y.c_str() << "\n";
  if (!out) return Status::failure(set.folder + ": cannot write queries.yaml");
  return okStatus();
}

}  // namespace planetary_perception::skyline

#include "planetary_perception/tube_localization/depot_map.h"

#include <array>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <set>
#include <tuple>

#include <yaml-cpp/yaml.h>
#include <opencv2/core/persistence.hpp>
#include <opencv2/core/version.hpp>
#include <opencv2/imgcodecs.hpp>

#include "planetary_perception/common/camera_info_io.h"
#include "planetary_perception/common/config.h"
#include "planetary_perception/common/pose_yaml.h"

namespace planetary_perception::tube_localization {

namespace {

constexpr const char* kFormat = "planetary_perception/depot_map";
constexpr const char* kCacheFormat = "planetary_perception/reference_features";
// Bump when the features computed from the same images and options change.
constexpr int kCacheVersion = 1;

bool isFile(const std::string& path) {
  std::error_code ec;
  return std::filesystem::is_regular_file(path, ec);
}

/// FNV-1a of a file's bytes (empty when unreadable): a cache is valid only for the very files it
/// was computed from, wherever they were copied.
std::string fingerprint(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  std::uint64_t h = 1469598103934665603ull;
  for (std::istreambuf_iterator<char> it(in), end; it != end; ++it)
    h = (h ^ static_cast<unsigned char>(*it)) * 1099511628211ull;
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(h));
  return text;
}

std::string sourcesFingerprint(const DepotMap& map, const DepotReference& ref) {
  std::string all;
  for (const std::string* f : {&ref.left, &ref.right, &ref.mask_left, &ref.mask_right})
    all += fingerprint(map.path(*f));
  return all;
}

std::string optionsText(const FeatureOptions& o) {
  return "max_features=" + std::to_string(o.max_features) + " contrast=" + std::to_string(o.contrast_threshold) +
         " erode=" + std::to_string(o.mask_erode_px) + " preprocess=" + o.preprocess +
         (o.preprocess == "local_contrast" || o.preprocess == "log_highpass"
              ? " sigma=" + std::to_string(o.local_sigma_px)
              : "");
}

/// One file per preprocessing, so that the light channel's features do not replace the plain ones.
std::string cachePath(const DepotMap& map, const DepotReference& ref, const FeatureOptions& o) {
  return map.path("features/" + ref.id + (o.preprocess == "none" ? "" : "." + o.preprocess) + ".yml.gz");
}

/// The cached features, or why they cannot be used.
Result<StereoFeatures> readCache(const std::string& path, const std::string& options, const std::string& sources) {
  using R = Result<StereoFeatures>;
  if (!isFile(path)) return R::failure("no cache yet");
  try {
    cv::FileStorage fs(path, cv::FileStorage::READ);
    if (!fs.isOpened()) return R::failure(path + ": unreadable");
    if (static_cast<std::string>(fs["format"]) != kCacheFormat || static_cast<int>(fs["version"]) != kCacheVersion ||
        static_cast<std::string>(fs["opencv"]) != CV_VERSION)
      return R::failure(path + ": written by another version");
    if (static_cast<std::string>(fs["options"]) != options) return R::failure(path + ": other feature options");
    if (static_cast<std::string>(fs["sources"]) != sources) return R::failure(path + ": the images or masks changed");
    StereoFeatures f;
    cv::read(fs["left_keypoints"], f.left.keypoints);
    cv::read(fs["right_keypoints"], f.right.keypoints);
    fs["left_descriptors"] >> f.left.descriptors;
    fs["right_descriptors"] >> f.right.descriptors;
    for (const ImageFeatures* im : {&f.left, &f.right})
      if (static_cast<int>(im->keypoints.size()) != (im->descriptors.empty() ? 0 : im->descriptors.rows))
        return R::failure(path + ": keypoints and descriptors differ in number");
    return R::success(std::move(f));
  } catch (const cv::Exception& e) {
    return R::failure(path + ": " + e.what());
  }
}

Status writeCache(const std::string& path, const StereoFeatures& f, const std::string& options,
                  const std::string& sources) {
  std::error_code ec;
  std::filesystem::create_directories(std::filesystem::path(path).parent_path(), ec);
  // Written beside and renamed, so that an interrupted write never leaves a cache that parses.
  const std::string tmp = path.substr(0, path.size() - 7) + ".tmp.yml.gz";
  try {
    cv::FileStorage fs(tmp, cv::FileStorage::WRITE);
    if (!fs.isOpened()) return Status::failure(tmp + ": cannot write");
    fs << "format" << kCacheFormat << "version" << kCacheVersion << "opencv" << CV_VERSION;
    fs << "options" << options << "sources" << sources;
    cv::write(fs, "left_keypoints", f.left.keypoints);
    cv::write(fs, "right_keypoints", f.right.keypoints);
    fs << "left_descriptors" << f.left.descriptors << "right_descriptors" << f.right.descriptors;
    fs.release();
  } catch (const cv::Exception& e) {
    return Status::failure(tmp + ": " + e.what());
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) return Status::failure(path + ": " + ec.message());
  return okStatus();
}

/// The file fields of a reference, by their key in depot_map.yaml.
template <typename Reference>  // DepotReference or const DepotReference
auto fileFields(Reference& r) {
  return std::array<std::pair<const char*, decltype(&r.left)>, 6>{{{"left", &r.left},
                                                                   {"right", &r.right},
                                                                   {"mask_left", &r.mask_left},
                                                                   {"mask_right", &r.mask_right},
                                                                   {"camera_info_left", &r.camera_info_left},
                                                                   {"camera_info_right", &r.camera_info_right}}};
}

}  // namespace

Result<DepotMap> loadDepotMap(const std::string& folder) {
  using R = Result<DepotMap>;
  return readIndexFile<DepotMap>(folder + "/depot_map.yaml", [&](ConfigReader& r) -> R {
    DepotMap map;
    map.folder = folder;
    std::string format;
    int version = 0;
    r.require("format", format, oneOf({kFormat}));
    r.require("version", version, inRange(1, 1));
    r.read("frame_id", map.frame_id, nonEmpty());
    std::set<std::string> ids;
    for (ConfigReader& c : r.list("references", true)) {
      DepotReference ref;
      c.require("id", ref.id, nonEmpty());
      if (!ids.insert(ref.id).second) c.fail("id", "'" + ref.id + "' appears twice");
      for (auto [key, value] : fileFields(ref)) {
        c.require(key, *value, nonEmpty());
        if (!isFile(map.path(*value))) c.fail(key, map.path(*value) + " does not exist");
      }
      ConfigReader pose = c.child("T_map_cam", true);
      ref.T_map_cam = readPose(pose);
      auto l = readCameraInfoYaml(map.path(ref.camera_info_left));
      if (!l) return R::failure(l.error());
      auto rr = readCameraInfoYaml(map.path(ref.camera_info_right));
      if (!rr) return R::failure(rr.error());
      ref.info_left = *l, ref.info_right = *rr;
      if (auto stereo = StereoCamera::fromCameraInfo(ref.info_left, ref.info_right); !stereo)
        c.fail("camera_info_right", stereo.error());
      map.references.push_back(std::move(ref));
    }
    if (map.references.empty()) r.fail("references", "the map has no reference pair");
    std::set<std::string> tube_ids;
    for (ConfigReader& c : r.list("tubes", true)) {
      DepotTube tube;
      c.require("id", tube.id, nonEmpty());
      if (!tube_ids.insert(tube.id).second) c.fail("id", "'" + tube.id + "' appears twice");
      ConfigReader pose = c.child("T_map_tube", true);
      tube.T_map_tube = readPose(pose);
      map.tubes.push_back(std::move(tube));
    }
    return R::success(std::move(map));
  });
}

Status saveDepotMap(const DepotMap& map) {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::BeginMap << YAML::Key << "format" << YAML::Value << kFormat << YAML::Key << "version" << YAML::Value << 1
      << YAML::Key << "frame_id" << YAML::Value << map.frame_id;
  out << YAML::Key << "references" << YAML::Value << YAML::BeginSeq;
  for (const DepotReference& r : map.references) {
    out << YAML::BeginMap << YAML::Key << "id" << YAML::Value << r.id;
    for (auto [key, value] : fileFields(r)) out << YAML::Key << key << YAML::Value << *value;
    out << YAML::Key << "T_map_cam" << YAML::Value << YAML::BeginMap;
    emitPose(out, r.T_map_cam);
    out << YAML::EndMap << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::Key << "tubes" << YAML::Value << YAML::BeginSeq;
  for (const DepotTube& t : map.tubes) {
    out << YAML::BeginMap << YAML::Key << "id" << YAML::Value << t.id << YAML::Key << "T_map_tube" << YAML::Value
        << YAML::BeginMap;
    emitPose(out, t.T_map_tube);
    out << YAML::EndMap << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::EndMap;
  const std::string path = map.path("depot_map.yaml");
  std::ofstream f(path);
  if (!f || !(f << out.c_str() << "\n") || !f.flush()) return Status::failure(path + ": cannot write");
  return okStatus();
}

Result<ReferenceImages> loadReferenceImages(const DepotMap& map, const DepotReference& ref) {
  using R = Result<ReferenceImages>;
  ReferenceImages im;
  const auto read = [&](const std::string& file, int flags, const CameraInfo& info, cv::Mat& out) -> Status {
    const std::string path = map.path(file);
    try {
      out = cv::imread(path, flags);
    } catch (const cv::Exception& e) {
      return Status::failure(path + ": " + e.what());
    }
    if (out.empty()) return Status::failure(path + ": cannot read image (reference " + ref.id + ")");
    if (out.cols != info.width || out.rows != info.height)
      return Status::failure(path + ": " + std::to_string(out.cols) + "x" + std::to_string(out.rows) +
                             " but its camera_info says " + std::to_string(info.width) + "x" +
                             std::to_string(info.height));
    if (out.depth() != CV_8U) return Status::failure(path + ": not an 8-bit image");
    return okStatus();
  };
  using Entry = std::tuple<const std::string*, int, const CameraInfo*, cv::Mat*>;
  for (auto [file, flags, info, out] : {Entry{&ref.left, cv::IMREAD_UNCHANGED, &ref.info_left, &im.left},
                                        Entry{&ref.right, cv::IMREAD_UNCHANGED, &ref.info_right, &im.right},
                                        Entry{&ref.mask_left, cv::IMREAD_GRAYSCALE, &ref.info_left, &im.mask_left},
                                        Entry{&ref.mask_right, cv::IMREAD_GRAYSCALE, &ref.info_right, &im.mask_right}})
    if (auto s = read(*file, flags, *info, *out); !s) return R::failure(s.error());
  for (cv::Mat* m : {&im.left, &im.right})
    if (m->channels() != 1 && m->channels() != 3)
      return R::failure(map.path(ref.left) + ": " + std::to_string(m->channels()) + " channels (mono or BGR expected)");
  return R::success(std::move(im));
}

Result<CachedFeatures> referenceFeatures(const DepotMap& map, const DepotReference& ref, const FeatureOptions& o) {
  using R = Result<CachedFeatures>;
  const std::string path = cachePath(map, ref, o), options = optionsText(o), sources = sourcesFingerprint(map, ref);
  CachedFeatures out;
  auto cached = readCache(path, options, sources);
  if (cached) {
    out.features = std::move(cached.value());
    out.from_cache = true;
    return R::success(std::move(out));
  }
  auto im = loadReferenceImages(map, ref);
  if (!im) return R::failure(im.error());
  out.features = detectStereoFeatures(im->left, im->right, im->mask_left, im->mask_right, o);
  if (cached.error() != "no cache yet") out.note = cached.error() + "; recomputed";
  if (auto s = writeCache(path, out.features, options, sources); !s)
    out.note += (out.note.empty() ? "" : "; ") + ("not cached: " + s.error());
  return R::success(std::move(out));
}

}  // namespace planetary_perception::tube_localization

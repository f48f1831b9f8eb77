#include "planetary_perception/dense_mapping/dense_map.h"

#include <cmath>
#include <filesystem>

#include <opencv2/imgproc.hpp>

namespace planetary_perception::dense_mapping {

namespace fs = std::filesystem;

std::string DenseMapOptions::problem() const {
  const std::pair<const char*, std::string> parts[] = {
      {"confidence", confidence.problem()}, {"cloud", cloud.problem()}, {"voxels", voxels.problem()},
      {"octomap", occupancy.problem()},     {"dem", dem.problem()},
  };
  for (const auto& [name, why] : parts)
    if (!why.empty()) return std::string(name) + "." + why;
  if (!(refuse_translation_m > 0)) return "refuse_translation_m must be positive";
  if (!(refuse_rotation_deg > 0)) return "refuse_rotation_deg must be positive";
  return "";
}

DenseMapOptions DenseMapOptions::fromConfig(ConfigReader& r) {
  DenseMapOptions o;
  {
    ConfigReader c = r.child("confidence");
    c.read("min_ssim", o.confidence.min_ssim, inRange(-1.0, 1.0));
    c.read("window", o.confidence.window, inRange(3, 31));
    c.read("left_right_check", o.confidence.left_right_check);
    c.read("lr_max_diff_px", o.confidence.lr_max_diff_px, positive<double>());
    c.read("lr_full_width", o.confidence.lr_full_width);
  }
  {
    ConfigReader c = r.child("cloud");
    c.read("stride", o.cloud.stride, inRange(1, 64));
    c.read("min_depth_m", o.cloud.min_depth_m, positive<double>());
    c.read("max_depth_m", o.cloud.max_depth_m, positive<double>());
  }
  {
    ConfigReader c = r.child("voxels");
    c.read("resolution_m", o.voxels.resolution_m, inRange(0.001, 10.0));
    c.read("min_hits", o.voxels.min_hits, inRange(1, 1000));
    c.read("centroid", o.voxels.centroid);
  }
  r.read("octomap", o.octomap);
  {
    ConfigReader c = r.child("occupancy");
    c.read("resolution_m", o.occupancy.resolution_m, inRange(0.001, 10.0));
    c.read("max_range_m", o.occupancy.max_range_m);
    c.read("discretised", o.occupancy.discretised);
    c.read("prob_hit", o.occupancy.prob_hit, inRange(0.5, 1.0));
    c.read("prob_miss", o.occupancy.prob_miss, inRange(0.0, 0.5));
    c.read("clamp_min", o.occupancy.clamp_min, inRange(0.0, 1.0));
    c.read("clamp_max", o.occupancy.clamp_max, inRange(0.0, 1.0));
  }
  {
    ConfigReader c = r.child("dem");
    c.read("resolution_m", o.dem.resolution_m, inRange(0.001, 100.0));
    c.read("fill_max_cells", o.dem.fill_max_cells, inRange(0, 100));
    c.read("sun_azimuth_deg", o.dem.sun_azimuth_deg, inRange(-360.0, 360.0));
    c.read("sun_elevation_deg", o.dem.sun_elevation_deg, inRange(0.0, 90.0));
  }
  r.read("refuse_translation_m", o.refuse_translation_m, positive<double>());
  r.read("refuse_rotation_deg", o.refuse_rotation_deg, positive<double>());
  if (const std::string why = o.problem(); !why.empty()) r.fail("", why);
  return o;
}

Result<std::unique_ptr<DenseMap>> DenseMap::create(const StereoCamera& camera, const DenseMapOptions& options) {
  using R = Result<std::unique_ptr<DenseMap>>;
  if (const std::string why = options.problem(); !why.empty()) return R::failure("dense map options: " + why);
  return R::success(std::unique_ptr<DenseMap>(new DenseMap(camera, options)));
}

DenseMap::DenseMap(const StereoCamera& camera, const DenseMapOptions& options)
    : camera_(camera),
      options_(options),
      voxels_(options.voxels),
      octomap_(options.octomap ? std::make_unique<OccupancyMap>(options.occupancy) : nullptr) {}

Result<int> DenseMap::addKeyframe(int id, const Pose& T_map_cam, const cv::Mat& left, const cv::Mat& right,
                                  const cv::Mat& disparity, const stereo_slam::DisparityOptions& matcher) {
  using R = Result<int>;
  const cv::Size size(camera_.left().width(), camera_.left().height());
  const std::string wanted =
      " of " + std::to_string(size.width) + "x" + std::to_string(size.height) + " (the camera's)";
  for (const auto& [name, image] : {std::pair<const char*, const cv::Mat&>{"left", left}, {"right", right}})
    if (image.empty() || image.size() != size || (image.type() != CV_8UC1 && image.type() != CV_8UC3))
      return R::failure(std::string("dense map: the keyframe's ") + name + " image must be CV_8UC1 or CV_8UC3" +
                        wanted);
  if (disparity.size() != size || disparity.type() != CV_32FC1)
    return R::failure("dense map: the keyframe's disparity must be CV_32FC1" + wanted);
  // The confidence check compares intensities; the points keep the left image's colour.
  const auto grey = [](const cv::Mat& image) {
    if (image.channels() == 1) return image;
    cv::Mat g;
    cv::cvtColor(image, g, cv::COLOR_BGR2GRAY);
    return g;
  };
  const cv::Mat confident =
      stereo_slam::filterDisparity(grey(left), grey(right), disparity, options_.confidence, matcher);
  KeyframeCloud kf{T_map_cam, disparityToCloud(confident, left, camera_, options_.cloud)};
  const int points = static_cast<int>(kf.points.size());
  if (const auto old = keyframes_.find(id); old != keyframes_.end()) {
    voxels_.remove(transformed(old->second.points, old->second.T_map_cam));
    old->second = std::move(kf);
    voxels_.insert(transformed(old->second.points, old->second.T_map_cam));
    rebuildOctomap();
  } else {
    insert(keyframes_.emplace(id, std::move(kf)).first->second);
  }
  return R::success(points);
}

void DenseMap::insert(const KeyframeCloud& kf) {
  const Cloud points = transformed(kf.points, kf.T_map_cam);
  voxels_.insert(points);
  if (octomap_) octomap_->insert(points, kf.T_map_cam.translation());
}

void DenseMap::rebuildOctomap() {
  if (!octomap_) return;
  octomap_->clear();
  for (const auto& [id, kf] : keyframes_)
    octomap_->insert(transformed(kf.points, kf.T_map_cam), kf.T_map_cam.translation());
}

int DenseMap::updatePoses(const std::map<int, Pose>& T_map_cam, bool rebuild_octomap) {
  const double max_angle = options_.refuse_rotation_deg * M_PI / 180.0;
  int moved = 0;
  for (const auto& [id, T] : T_map_cam) {
    const auto it = keyframes_.find(id);
    if (it == keyframes_.end()) continue;
    const Pose delta = it->second.T_map_cam.inverse() * T;
    if (delta.translation().norm() <= options_.refuse_translation_m &&
        Eigen::AngleAxisd(delta.rotation()).angle() <= max_angle)
      continue;
    voxels_.remove(transformed(it->second.points, it->second.T_map_cam));
    it->second.T_map_cam = T;
    voxels_.insert(transformed(it->second.points, T));
    ++moved;
  }
  if (moved > 0 && rebuild_octomap) rebuildOctomap();
  return moved;
}

void DenseMap::clear() {
  keyframes_.clear();
  voxels_.clear();
  if (octomap_) octomap_->clear();
}

std::size_t DenseMap::pointCount() const {
  std::size_t n = 0;
  for (const auto& [id, kf] : keyframes_) n += kf.points.size();
  return n;
}

Result<DemLayers> DenseMap::dem(double resolution_m) const {
  if (empty()) return Result<DemLayers>::failure("nothing mapped yet: no keyframe fused");
  DemOptions o = options_.dem;
  if (resolution_m > 0) o.resolution_m = resolution_m;
  const Cloud fused = occupied();
  if (fused.empty())
    return Result<DemLayers>::failure("no voxel seen " + std::to_string(options_.voxels.min_hits) +
                                      " times yet (voxels.min_hits)");
  return buildDem(fused, o);
}

Status DenseMap::save(const std::string& path) const {
  const std::string ext = fs::path(path).extension().string();
  if (ext != ".bt" && ext != ".ot" && ext != ".pcd" && ext != ".ply")
    return Status::failure(path + ": unknown extension '" + ext +
                           "' (.bt or .ot for the OctoMap, .pcd or .ply for the fused voxels)");
  if (empty()) return Status::failure("nothing mapped yet: no keyframe fused");
  if (ext == ".bt" || ext == ".ot") {
    if (!octomap_) return Status::failure(path + ": no OctoMap is kept (dense_map.octomap is false)");
    return octomap_->write(path);
  }
  const Cloud fused = occupied();
  if (fused.empty())
    return Status::failure("no voxel seen " + std::to_string(options_.voxels.min_hits) +
                           " times yet (voxels.min_hits): nothing to write");
  return writeCloud(fused, path);
}

std::size_t DenseMap::memoryBytes() const {
  return voxels_.memoryBytes() + (octomap_ ? octomap_->memoryBytes() : 0) + pointCount() * sizeof(Point);
}

}  // namespace planetary_perception::dense_mapping

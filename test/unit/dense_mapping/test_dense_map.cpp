// The dense map end to end: a textured plane-and-box scene ray-cast into a stereo pair, its SGBM
// disparity fused at a keyframe pose and compared with the true surfaces; re-fusion after a pose
// change; saving and its errors; and the world's terrain mapped from a short rendered sequence at
// the true poses, against the terrain's ground truth.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <pcl/common/io.h>
#include <unistd.h>
#include <opencv2/imgproc.hpp>

#include "../stereo_slam/rendered_sequence.h"
#include "planetary_perception/dense_mapping/dense_map.h"
#include "planetary_perception/dense_mapping/map_evaluation.h"
#include "planetary_perception/stereo_slam/features.h"
#include "planetary_perception/world/export.h"
#include "planetary_perception/world/renderer.h"

namespace pp = planetary_perception;
namespace dm = planetary_perception::dense_mapping;
namespace ss = planetary_perception::stereo_slam;
namespace fs = std::filesystem;

namespace {

/// A wall at Z = 4 m and a box (front face at Z = 2.5 m) before it, in the left camera's frame.
struct PlaneAndBox {
  Eigen::Vector3d box_min{-0.4, -0.3, 2.5}, box_max{0.4, 0.3, 3.0};
  double wall_z = 4.0;

  /// The nearest surface hit along a ray, or NaN.
  double hit(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) const {
    double t_box = NAN, t0 = 0, t1 = 1e9;
    for (int a = 0; a < 3; ++a) {
      const double u = (box_min[a] - origin[a]) / dir[a], v = (box_max[a] - origin[a]) / dir[a];
      t0 = std::max(t0, std::min(u, v));
      t1 = std::min(t1, std::max(u, v));
    }
    if (t0 <= t1) t_box = t0;
    const double t_wall = (wall_z - origin.z()) / dir.z();
    return std::isfinite(t_box) ? std::min(t_box, t_wall) : t_wall;
  }

  /// Distance of a point to the nearest true surface (the wall plane or the box's faces).
  double distance(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d q = p.cwiseMax(box_min).cwiseMin(box_max);
    const bool inside = (p - q).norm() == 0;
    double to_box = (p - q).norm();
    if (inside)
      to_box = std::min({p.x() - box_min.x(), box_max.x() - p.x(), p.y() - box_min.y(), box_max.y() - p.y(),
                         p.z() - box_min.z(), box_max.z() - p.z()});
    return std::min(to_box, std::abs(p.z() - wall_z));
  }
};

/// Value noise on a 2 cm lattice: a texture that belongs to the surfaces, seen alike by both cameras.
double texture(const Eigen::Vector3d& p) {
  const auto h = [](long x, long y, long z) {
    std::uint64_t k = static_cast<std::uint64_t>(x * 73856093L ^ y * 19349663L ^ z * 83492791L);
    k ^= k >> 33, k *= 0xff51afd7ed558ccdULL, k ^= k >> 33;
    return static_cast<double>(k % 1000) / 999.0;
  };
  const Eigen::Vector3d g = p / 0.02;
  const long x = static_cast<long>(std::floor(g.x())), y = static_cast<long>(std::floor(g.y())),
             z = static_cast<long>(std::floor(g.z()));
  const double fx = g.x() - x, fy = g.y() - y, fz = g.z() - z;
  double v = 0;
  for (int i = 0; i < 8; ++i) {
    const int a = i & 1, b = (i >> 1) & 1, c = (i >> 2) & 1;
    v += h(x + a, y + b, z + c) * (a ? fx : 1 - fx) * (b ? fy : 1 - fy) * (c ? fz : 1 - fz);
  }
  return 30 + 200 * v;
}

pp::StereoCamera smallCamera() { return pp::StereoCamera(pp::PinholeCamera(300, 300, 160, 120, 320, 240), 0.2, 160); }

/// The scene seen by a camera at (x_offset, 0, 0) of the left frame.
cv::Mat view(const PlaneAndBox& scene, const pp::StereoCamera& camera, double x_offset) {
  const pp::PinholeCamera& k = camera.left();
  cv::Mat image(k.height(), k.width(), CV_8UC1);
  const Eigen::Vector3d origin(x_offset, 0, 0);
  for (int v = 0; v < image.rows; ++v)
    for (int u = 0; u < image.cols; ++u) {
      const Eigen::Vector3d dir((u - k.cx()) / k.fx(), (v - k.cy()) / k.fy(), 1.0);
      const double t = scene.hit(origin, dir);
      image.at<std::uint8_t>(v, u) = cv::saturate_cast<std::uint8_t>(texture(origin + t * dir));
    }
  return image;
}

struct Keyframe {
  cv::Mat left, right, disparity;
};

/// The pair of a rig moved x_m along the left camera's x.
Keyframe planeAndBoxKeyframe(const PlaneAndBox& scene, const pp::StereoCamera& camera,
                             const ss::DisparityOptions& matcher, double x_m = 0) {
  Keyframe kf{view(scene, camera, x_m), view(scene, camera, x_m + camera.baseline()), {}};
  kf.disparity = ss::computeDisparity(kf.left, kf.right, matcher);
  return kf;
}

const pp::Pose kPose =
    pp::makePose(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX()).toRotationMatrix(), Eigen::Vector3d(1.0, -2.0, 0.5));

std::unique_ptr<dm::DenseMap> makeMap(const dm::DenseMapOptions& options = dm::DenseMapOptions()) {
  auto map = dm::DenseMap::create(smallCamera(), options);
  EXPECT_TRUE(map.ok()) << map.error();
  return map ? std::move(map.value()) : nullptr;
}

/// The plane and box seen from two rig positions 10 cm apart (a voxel must be seen by two
/// keyframes, voxels.min_hits), fused at kPose.
void fuseTwoViews(dm::DenseMap& map, const PlaneAndBox& scene, const ss::DisparityOptions& matcher) {
  for (int k = 0; k < 2; ++k) {
    const double x = 0.1 * k;
    const Keyframe kf = planeAndBoxKeyframe(scene, smallCamera(), matcher, x);
    const auto added = map.addKeyframe(k, kPose * pp::makePose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(x, 0, 0)),
                                       kf.left, kf.right, kf.disparity, matcher);
    ASSERT_TRUE(added.ok()) << added.error();
    EXPECT_GT(*added, 5000);
  }
}

fs::path tempFolder(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("pp_dense_map_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

}  // namespace

TEST(DenseMap, PlaneAndBoxAreReconstructedOnTheTrueSurfaces) {
  const PlaneAndBox scene;
  const ss::DisparityOptions matcher;
  auto map = makeMap();
  ASSERT_TRUE(map);
  fuseTwoViews(*map, scene, matcher);
  const dm::Cloud fused = map->occupied();
  ASSERT_GT(fused.size(), 500u);
  // Every fused voxel's mean point back in the camera frame: within the depth error of a few
  // tenths of a pixel at 4 m (1 to 2 cm) of a true surface, with margin for the box's edges.
  int near = 0, on_box_front = 0;
  for (const dm::Point& p : fused) {
    const Eigen::Vector3d q = kPose.inverse() * Eigen::Vector3d(p.x, p.y, p.z);
    if (scene.distance(q) < 0.03) ++near;
    if (std::abs(q.z() - 2.5) < 0.06 && std::abs(q.x()) < 0.35 && std::abs(q.y()) < 0.25) ++on_box_front;
  }
  EXPECT_GT(near, 0.97 * static_cast<double>(fused.size())) << near << " of " << fused.size();
  // The box's front face, 0.7 m x 0.5 m inside its edges: about 140 voxels of 5 cm.
  EXPECT_GT(on_box_front, 100);
  ASSERT_NE(map->octomap(), nullptr);
  EXPECT_GT(map->octomap()->occupiedCount(), fused.size() / 2);
}

TEST(DenseMap, AKeyframeMovedIsReFusedAsIfFusedThereFirst) {
  const PlaneAndBox scene;
  const ss::DisparityOptions matcher;
  const Keyframe kf = planeAndBoxKeyframe(scene, smallCamera(), matcher);
  const pp::Pose wrong = pp::makePose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.3, 0, 0)) * kPose;
  auto moved = makeMap(), direct = makeMap();
  ASSERT_TRUE(moved && direct);
  ASSERT_TRUE(moved->addKeyframe(7, wrong, kf.left, kf.right, kf.disparity, matcher).ok());
  ASSERT_TRUE(moved->addKeyframe(8, kPose, kf.left, kf.right, kf.disparity, matcher).ok());
  ASSERT_TRUE(direct->addKeyframe(7, kPose, kf.left, kf.right, kf.disparity, matcher).ok());
  ASSERT_TRUE(direct->addKeyframe(8, kPose, kf.left, kf.right, kf.disparity, matcher).ok());
  const std::size_t before = moved->occupied().size();  // where the two copies happen to overlap
  // Keyframe 8 moves by less than the threshold: not re-fused; 7 moves 30 cm; 99 is unknown.
  const pp::Pose nudge = pp::makePose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.001, 0, 0)) * kPose;
  EXPECT_EQ(moved->updatePoses({{7, kPose}, {8, nudge}, {99, kPose}}), 1);
  const dm::Cloud a = moved->occupied(), b = direct->occupied();
  EXPECT_GT(a.size(), before);  // the two copies now agree
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].x, b[i].x);
    EXPECT_EQ(a[i].rgba, b[i].rgba);
  }
  EXPECT_EQ(moved->octomap()->occupiedCount(), direct->octomap()->occupiedCount());
  EXPECT_EQ(moved->updatePoses({{7, kPose}}), 0);
}

TEST(DenseMap, BadKeyframesAreRefusedAndChangeNothing) {
  const PlaneAndBox scene;
  const ss::DisparityOptions matcher;
  const Keyframe kf = planeAndBoxKeyframe(scene, smallCamera(), matcher);
  auto map = makeMap();
  ASSERT_TRUE(map);
  cv::Mat small;
  cv::resize(kf.left, small, cv::Size(160, 120));
  const auto wrong_size = map->addKeyframe(0, kPose, small, kf.right, kf.disparity, matcher);
  ASSERT_FALSE(wrong_size.ok());
  EXPECT_NE(wrong_size.error().find("320x240"), std::string::npos) << wrong_size.error();
  cv::Mat disparity16;
  kf.disparity.convertTo(disparity16, CV_16S);
  EXPECT_FALSE(map->addKeyframe(0, kPose, kf.left, kf.right, disparity16, matcher).ok());
  EXPECT_TRUE(map->empty());
  EXPECT_EQ(map->voxels().voxelCount(), 0u);

  dm::DenseMapOptions bad;
  bad.voxels.resolution_m = -1;
  const auto refused = dm::DenseMap::create(smallCamera(), bad);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().find("voxels."), std::string::npos) << refused.error();
}

TEST(DenseMap, SavesByExtensionAndSaysWhyItCannot) {
  const PlaneAndBox scene;
  const ss::DisparityOptions matcher;
  const fs::path folder = tempFolder("save");
  auto map = makeMap();
  ASSERT_TRUE(map);
  const pp::Status nothing = map->save((folder / "map.ply").string());
  ASSERT_FALSE(nothing.ok());
  EXPECT_NE(nothing.error().find("nothing mapped yet"), std::string::npos) << nothing.error();

  fuseTwoViews(*map, scene, matcher);
  const std::size_t voxels = map->occupied().size();
  for (const char* name : {"map.ply", "map.pcd", "map.bt", "map.ot"}) {
    const pp::Status saved = map->save((folder / name).string());
    EXPECT_TRUE(saved.ok()) << name << ": " << saved.error();
    EXPECT_GT(fs::file_size(folder / name), 1000u) << name;
  }
  const auto back = dm::readCloud((folder / "map.ply").string());
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(back->size(), voxels);

  const pp::Status unknown = map->save((folder / "map.xyz").string());
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.error().find(".xyz"), std::string::npos) << unknown.error();
  EXPECT_FALSE(map->save("/proc/no/such/folder/map.ply").ok());
  EXPECT_FALSE(map->save("/proc/no/such/folder/map.bt").ok());
  EXPECT_EQ(map->occupied().size(), voxels) << "a failed save lost something";

  dm::DenseMapOptions no_octomap;
  no_octomap.octomap = false;
  auto voxels_only = makeMap(no_octomap);
  ASSERT_TRUE(voxels_only);
  fuseTwoViews(*voxels_only, scene, matcher);
  EXPECT_EQ(voxels_only->octomap(), nullptr);
  const pp::Status no_tree = voxels_only->save((folder / "map.bt").string());
  ASSERT_FALSE(no_tree.ok());
  EXPECT_NE(no_tree.error().find("OctoMap"), std::string::npos) << no_tree.error();
  fs::remove_all(folder);
}

TEST(DenseMap, TheWorldsTerrainFromAShortSequenceAtTheTruePosesMatchesItsGroundTruth) {
  // 12 frames of the gravel test site's loop, fused at the true left-camera poses: what the
  // SLAM's poses add is measured by dense_map_eval (README).
  const pp::world::Scene scene = ss::testing::smallSite();
  pp::world::SequenceConfig cfg;
  cfg.loop_radius_x_m = cfg.loop_radius_y_m = 4.0;
  cfg.max_frames = 12;
  cfg.pan_every_m = 0;
  const auto seq = ss::testing::renderSequence(scene, cfg);
  ss::DisparityOptions matcher;
  auto created = dm::DenseMap::create(seq.camera, dm::DenseMapOptions());
  ASSERT_TRUE(created.ok()) << created.error();
  dm::DenseMap& map = **created;
  for (std::size_t i = 0; i < seq.left.size(); i += 3) {
    const cv::Mat disparity = ss::computeDisparity(seq.left[i], seq.right[i], matcher);
    ASSERT_TRUE(
        map.addKeyframe(static_cast<int>(i), seq.truth[i].pose, seq.left[i], seq.right[i], disparity, matcher).ok());
  }
  const dm::Cloud fused = map.occupied();
  ASSERT_GT(fused.size(), 2000u);
  const pp::world::Renderer renderer(scene);
  dm::Cloud reference;
  pcl::copyPointCloud(pp::world::demPointCloud(pp::world::groundTruthDem(renderer, 0.02)), reference);
  dm::MapEvaluationOptions options;
  options.icp = false;  // the true poses: any offset is the map's own
  const auto evaluation = dm::evaluateMap(fused, reference, options);
  ASSERT_TRUE(evaluation.ok()) << evaluation.error();
  std::printf("world terrain at the true poses: %d voxels, RMSE %.4f m, median %.4f m, p95 %.4f m\n",
              evaluation->points, evaluation->rmse_m, evaluation->median_m, evaluation->p95_m);
  EXPECT_LT(evaluation->rmse_m, 0.06);  // 0.045 m when written
  EXPECT_GT(evaluation->below_threshold, 0.99);

  const auto dem = map.dem();
  ASSERT_TRUE(dem.ok()) << dem.error();
  EXPECT_GT(dem->cellsWithData(), 100);
  EXPECT_DOUBLE_EQ(dem->max.cell_m, 0.3);
}

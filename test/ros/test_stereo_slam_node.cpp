// stereo_slam against a real master. A synthetic stereo bag (construction rig, no mast pans)
// replayed by rosbag play into the node: every pair is processed, ~odometry and tf map ->
// base_link follow the ground truth of the bag within 5 cm and 2 degrees, ~path, ~map_points and
// ~keyframes arrive. A second node instance fed directly: bad input (stereo images of two sizes,
// an unsupported encoding, NaN camera_info, unsynchronised stamps, time going back) is reported on
// /rosout and in diagnostics, the node carries on and tracks when good pairs return; ~save to an
// unwritable folder is a failed response saying why; ~reset starts a new map. A third instance
// takes raw (distorted, unrectified) pairs with their calibration and tracks the true motion.
#include <algorithm>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <mutex>

#include <unistd.h>

#include <diagnostic_msgs/DiagnosticArray.h>
#include <geometry_msgs/PoseArray.h>
#include <geometry_msgs/PoseStamped.h>
#include <gtest/gtest.h>
#include <nav_msgs/OccupancyGrid.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <pcl_conversions/pcl_conversions.h>
#include <ros/ros.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <rosgraph_msgs/Log.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/MarkerArray.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "planetary_perception/ExportDem.h"
#include "planetary_perception/SaveMap.h"
#include "planetary_perception/dense_mapping/cloud.h"
#include "planetary_perception/ros/conversions.h"
#include "planetary_perception/ros/tf_lookup.h"
#include "planetary_perception/stereo_slam/slam.h"

#include "spin_until.h"

namespace pp = planetary_perception;
namespace ss = planetary_perception::stereo_slam;
namespace fs = std::filesystem;

namespace {

using planetary_perception::testing::spinUntil;

constexpr double kDeg = M_PI / 180.0;

std::string bagPath() {
  std::string bag;
  ros::NodeHandle("~").getParam("bag", bag);
  return bag;
}

/// The first frames of the bag: images and camera_info by stamp, and the true base poses.
struct BagFrames {
  std::map<ros::Time, sensor_msgs::Image> left, right;
  std::map<ros::Time, sensor_msgs::CameraInfo> info_left, info_right;
  std::map<ros::Time, pp::Pose> T_map_base;  ///< /ground_truth/base_pose
  std::map<ros::Time, pp::Pose> T_map_cam;   ///< /ground_truth/camera_pose
};

const BagFrames& bagFrames() {
  static const BagFrames frames = [] {
    BagFrames f;
    rosbag::Bag bag(bagPath(), rosbag::bagmode::Read);
    for (const rosbag::MessageInstance& m : rosbag::View(bag)) {
      const std::string& topic = m.getTopic();
      if (topic == "/fetch_camera/left/image_rect") {
        auto msg = m.instantiate<sensor_msgs::Image>();
        f.left[msg->header.stamp] = *msg;
      } else if (topic == "/fetch_camera/right/image_rect") {
        auto msg = m.instantiate<sensor_msgs::Image>();
        f.right[msg->header.stamp] = *msg;
      } else if (topic == "/fetch_camera/left/camera_info") {
        auto msg = m.instantiate<sensor_msgs::CameraInfo>();
        f.info_left[msg->header.stamp] = *msg;
      } else if (topic == "/fetch_camera/right/camera_info") {
        auto msg = m.instantiate<sensor_msgs::CameraInfo>();
        f.info_right[msg->header.stamp] = *msg;
      } else if (topic == "/ground_truth/base_pose") {
        auto msg = m.instantiate<geometry_msgs::PoseStamped>();
        f.T_map_base[msg->header.stamp] = pp::glue::toPose(msg->pose);
      } else if (topic == "/ground_truth/camera_pose") {
        auto msg = m.instantiate<geometry_msgs::PoseStamped>();
        f.T_map_cam[msg->header.stamp] = pp::glue::toPose(msg->pose);
      }
    }
    return f;
  }();
  return frames;
}

/// Collects what a node publishes: odometry by stamp, the latest path, cloud and keyframes, its
/// /rosout lines and diagnostics.
class NodeOutputs {
 public:
  explicit NodeOutputs(const std::string& node) : node_("/" + node) {
    ros::NodeHandle nh;
    subs_.push_back(
        nh.subscribe<nav_msgs::Odometry>(node + "/odometry", 200, [this](const nav_msgs::OdometryConstPtr& m) {
          std::lock_guard<std::mutex> lock(mutex_);
          odometry[m->header.stamp] = *m;
        }));
    subs_.push_back(nh.subscribe<nav_msgs::Path>(node + "/path", 5, [this](const nav_msgs::PathConstPtr& m) {
      std::lock_guard<std::mutex> lock(mutex_);
      path = m;
    }));
    subs_.push_back(nh.subscribe<sensor_msgs::PointCloud2>(node + "/map_points", 5,
                                                           [this](const sensor_msgs::PointCloud2ConstPtr& m) {
                                                             std::lock_guard<std::mutex> lock(mutex_);
                                                             cloud = m;
                                                           }));
    subs_.push_back(nh.subscribe<geometry_msgs::PoseArray>(node + "/keyframes", 5,
                                                           [this](const geometry_msgs::PoseArrayConstPtr& m) {
                                                             std::lock_guard<std::mutex> lock(mutex_);
                                                             keyframes = m;
                                                           }));
    subs_.push_back(nh.subscribe<rosgraph_msgs::Log>("/rosout", 500, [this](const rosgraph_msgs::LogConstPtr& m) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (m->name == node_) log.push_back(*m);
    }));
    subs_.push_back(nh.subscribe<diagnostic_msgs::DiagnosticArray>(
        "/diagnostics", 50, [this](const diagnostic_msgs::DiagnosticArrayConstPtr& m) {
          std::lock_guard<std::mutex> lock(mutex_);
          for (const auto& s : m->status)
            if (s.name == node_.substr(1) + ": stereo slam") diagnostics = s;
        }));
  }

  /// Whether a /rosout line of the node at level or above contains text.
  bool logged(const std::string& text, std::uint8_t level = rosgraph_msgs::Log::WARN) {
    std::lock_guard<std::mutex> lock(mutex_);
    return std::any_of(log.begin(), log.end(), [&](const rosgraph_msgs::Log& l) {
      return l.level >= level && l.msg.find(text) != std::string::npos;
    });
  }

  /// A value of the node's latest diagnostic status, or "".
  std::string diagnostic(const std::string& key) {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& kv : diagnostics.values)
      if (kv.key == key) return kv.value;
    return "";
  }

  std::string allLog() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::string s;
    for (const auto& l : log) s += l.msg + "\n";
    return s;
  }

  std::mutex mutex_;
  std::map<ros::Time, nav_msgs::Odometry> odometry;
  nav_msgs::PathConstPtr path;
  sensor_msgs::PointCloud2ConstPtr cloud;
  geometry_msgs::PoseArrayConstPtr keyframes;
  std::vector<rosgraph_msgs::Log> log;
  diagnostic_msgs::DiagnosticStatus diagnostics;

 private:
  std::string node_;
  std::vector<ros::Subscriber> subs_;
};

}  // namespace

TEST(StereoSlamNode, TheBagReplayFollowsTheGroundTruth) {
  const BagFrames& bag = bagFrames();
  ASSERT_GE(bag.T_map_base.size(), 30u);
  const ros::Time last = bag.left.rbegin()->first;
  tf2_ros::Buffer buffer(ros::Duration(120));
  tf2_ros::TransformListener listener(buffer);
  NodeOutputs out("stereo_slam");
  // Deterministic mode: every pair the node received is processed; wait for the last one.
  ASSERT_TRUE(spinUntil(
      [&] {
        std::lock_guard<std::mutex> lock(out.mutex_);
        return out.odometry.count(last) > 0;
      },
      240))
      << "no odometry at the last stamp of the bag " << last << "; got " << out.odometry.size() << " poses; log:\n"
      << out.allLog();
  ASSERT_TRUE(spinUntil(
      [&] {
        std::lock_guard<std::mutex> lock(out.mutex_);
        return out.path && !out.path->poses.empty() && out.path->poses.back().header.stamp == last && out.cloud &&
               out.keyframes;
      },
      10));
  std::lock_guard<std::mutex> lock(out.mutex_);
  // rosbag play may lose the first pairs to subscription set-up; every later one is tracked.
  EXPECT_GE(out.odometry.size(), bag.left.size() - 3);
  EXPECT_EQ(out.path->header.frame_id, "map");
  EXPECT_EQ(out.path->poses.size(), out.odometry.size());

  // The map is the base's pose at the first pair tracked: the ground truth relative to it.
  const ros::Time first = out.path->poses.front().header.stamp;
  const pp::Pose T_path_first = pp::glue::toPose(out.path->poses.front().pose);
  EXPECT_LT(pp::poseDistance(T_path_first, pp::Pose::Identity()).translation_m, 1e-3);
  ASSERT_EQ(bag.T_map_base.count(first), 1u) << first;
  const pp::Pose T_truth_first = bag.T_map_base.at(first);
  double worst_m = 0, worst_rad = 0;
  for (const auto& [stamp, odometry] : out.odometry) {
    EXPECT_EQ(odometry.header.frame_id, "map");
    EXPECT_EQ(odometry.child_frame_id, "base_link");
    ASSERT_EQ(bag.T_map_base.count(stamp), 1u) << stamp;
    const pp::Pose truth = T_truth_first.inverse() * bag.T_map_base.at(stamp);
    const pp::PoseDistance d = pp::poseDistance(pp::glue::toPose(odometry.pose.pose), truth);
    worst_m = std::max(worst_m, d.translation_m);
    worst_rad = std::max(worst_rad, d.rotation_rad);
    EXPECT_GT(odometry.pose.covariance[0], 0.0) << stamp;
    EXPECT_GT(odometry.pose.covariance[35], 0.0) << stamp;
  }
  const pp::Pose T_final = pp::glue::toPose(out.odometry.at(last).pose.pose);
  const pp::Pose truth_final = T_truth_first.inverse() * bag.T_map_base.at(last);
  const pp::PoseDistance final_error = pp::poseDistance(T_final, truth_final);
  std::printf("stereo_slam: %zu poses over %.2f m; final error %.1f mm, %.2f deg; worst %.1f mm, %.2f deg\n",
              out.odometry.size(), truth_final.translation().norm(), 1e3 * final_error.translation_m,
              final_error.rotation_rad / kDeg, 1e3 * worst_m, worst_rad / kDeg);
  EXPECT_GT(truth_final.translation().norm(), 1.0) << "the clip is too short to test anything";
  EXPECT_LT(final_error.translation_m, 0.05);
  EXPECT_LT(final_error.rotation_rad, 2 * kDeg);
  EXPECT_LT(worst_m, 0.05);
  EXPECT_LT(worst_rad, 2 * kDeg);
  // The path's last pose is the last odometry's (up to the bundle adjustment since).
  EXPECT_LT(pp::poseDistance(pp::glue::toPose(out.path->poses.back().pose), T_final).translation_m, 0.01);

  // tf map -> odom -> base_link gives the odometry's pose at its stamp.
  auto T_tf = pp::glue::lookupTransform(buffer, "map", "base_link", last, ros::Duration(5));
  ASSERT_TRUE(T_tf.ok()) << T_tf.error();
  EXPECT_LT(pp::poseDistance(*T_tf, T_final).translation_m, 1e-4);
  EXPECT_LT(pp::poseDistance(*T_tf, T_final).rotation_rad, 1e-4);
  auto T_odom = pp::glue::lookupTransform(buffer, "odom", "base_link", last, ros::Duration(1));
  EXPECT_TRUE(T_odom.ok()) << T_odom.error();

  // The sparse map and the keyframes, in map.
  EXPECT_EQ(out.cloud->header.frame_id, "map");
  EXPECT_GT(out.cloud->width * out.cloud->height, 100u);
  EXPECT_GE(out.keyframes->poses.size(), 2u);
  EXPECT_EQ(out.keyframes->header.frame_id, "map");
}

TEST(StereoSlamNode, TheDenseMapOfTheReplayIsPublishedSavedAndExported) {
  // After the replay (the test above waited for it): the latched dense topics of its keyframes.
  ros::NodeHandle nh;
  std::mutex mutex;
  sensor_msgs::PointCloud2ConstPtr dense;
  visualization_msgs::MarkerArrayConstPtr markers;
  nav_msgs::OccupancyGridConstPtr dem;
  sensor_msgs::ImageConstPtr shade;
  const auto keep = [&](auto& slot) {
    return [&](const auto& m) {
      std::lock_guard<std::mutex> lock(mutex);
      slot = m;
    };
  };
  auto s1 = nh.subscribe<sensor_msgs::PointCloud2>("stereo_slam/dense_points", 1, keep(dense));
  auto s2 = nh.subscribe<visualization_msgs::MarkerArray>("stereo_slam/octomap_markers", 1, keep(markers));
  auto s3 = nh.subscribe<nav_msgs::OccupancyGrid>("stereo_slam/dem", 1, keep(dem));
  auto s4 = nh.subscribe<sensor_msgs::Image>("stereo_slam/hillshade", 1, keep(shade));
  // The odometry of the last pair comes before its keyframe is fused: wait for the final map, the
  // one the diagnostics count (every keyframe fused, as many voxels as published).
  NodeOutputs out("stereo_slam");
  const bool arrived = spinUntil(
      [&] {
        const std::string keyframes = out.diagnostic("keyframes"), voxels = out.diagnostic("dense map voxels");
        std::lock_guard<std::mutex> lock(mutex);
        return dense && dense->width > 0 && markers && dem && !dem->data.empty() && shade && shade->width > 0 &&
               !keyframes.empty() && keyframes == out.diagnostic("dense map keyframes") &&
               voxels == std::to_string(dense->width);
      },
      60);
  if (!arrived) {
    spinUntil([&] { return !out.diagnostic("dense map voxels").empty(); }, 5);
    std::lock_guard<std::mutex> lock(mutex);
    const auto state = [](const auto& m, std::size_t size) {
      return !m ? std::string("none") : "size " + std::to_string(size);
    };
    FAIL() << "the dense topics did not all arrive non-empty: ~dense_points " << state(dense, dense ? dense->width : 0)
           << ", ~octomap_markers " << state(markers, markers ? markers->markers.size() : 0) << ", ~dem "
           << state(dem, dem ? dem->data.size() : 0) << ", ~hillshade " << state(shade, shade ? shade->width : 0)
           << "; the node's diagnostics: " << out.diagnostics.message << ", pairs processed "
           << out.diagnostic("pairs processed") << ", keyframes " << out.diagnostic("keyframes")
           << ", dense map keyframes " << out.diagnostic("dense map keyframes") << ", voxels "
           << out.diagnostic("dense map voxels") << ", not fused " << out.diagnostic("keyframes not fused")
           << "; log:\n"
           << out.allLog();
  }
  EXPECT_EQ(dense->header.frame_id, "map");
  pcl::PointCloud<pcl::PointXYZRGB> cloud;
  pcl::fromROSMsg(*dense, cloud);
  ASSERT_GT(cloud.size(), 2000u);
  // The map is the base's pose at the first pair, on the sand: the terrain around it lies near
  // z = 0 (dunes of 0.2 m, rocks), which a wrong camera-to-map chain would not give.
  std::vector<float> z;
  for (const auto& p : cloud) z.push_back(p.z);
  std::nth_element(z.begin(), z.begin() + static_cast<long>(z.size() / 2), z.end());
  EXPECT_LT(std::abs(z[z.size() / 2]), 0.3) << "median height of the dense map in map";
  ASSERT_EQ(markers->markers.size(), 2u);  // DELETEALL, then the cubes
  EXPECT_EQ(markers->markers[1].type, visualization_msgs::Marker::CUBE_LIST);
  EXPECT_GT(markers->markers[1].points.size(), 1000u);
  EXPECT_EQ(dem->header.frame_id, "map");
  EXPECT_FLOAT_EQ(dem->info.resolution, 0.3f);
  EXPECT_GT(std::count_if(dem->data.begin(), dem->data.end(), [](std::int8_t v) { return v >= 0; }), 20);
  EXPECT_EQ(shade->encoding, "mono8");

  const fs::path folder = fs::temp_directory_path() / ("pp_dense_map_" + std::to_string(::getpid()));
  planetary_perception::SaveMap save;
  for (const char* name : {"map.ot", "map.bt", "map.ply"}) {
    save.request.path = (folder / name).string();
    ASSERT_TRUE(ros::service::call("stereo_slam/save_dense_map", save));
    EXPECT_TRUE(save.response.success) << save.response.message;
    EXPECT_TRUE(fs::is_regular_file(folder / name)) << name;
  }
  const auto back = pp::dense_mapping::readCloud((folder / "map.ply").string());
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(back->size(), cloud.size());
  save.request.path = "/proc/pp_no_such_folder/map.bt";
  ASSERT_TRUE(ros::service::call("stereo_slam/save_dense_map", save));
  EXPECT_FALSE(save.response.success);
  EXPECT_NE(save.response.message.find("/proc/pp_no_such_folder"), std::string::npos) << save.response.message;
  save.request.path = (folder / "map.xyz").string();
  ASSERT_TRUE(ros::service::call("stereo_slam/save_dense_map", save));
  EXPECT_FALSE(save.response.success);
  EXPECT_NE(save.response.message.find(".xyz"), std::string::npos) << save.response.message;

  planetary_perception::ExportDem exported;
  exported.request.directory = (folder / "dem").string();
  ASSERT_TRUE(ros::service::call("stereo_slam/export_dem", exported));
  EXPECT_TRUE(exported.response.success) << exported.response.message;
  EXPECT_TRUE(fs::is_regular_file(exported.response.dem_path)) << exported.response.dem_path;
  EXPECT_TRUE(fs::is_regular_file(exported.response.hillshade_path)) << exported.response.hillshade_path;
  EXPECT_GT(exported.response.cells_with_data, 20u);
  exported.request.resolution_m = -1;
  ASSERT_TRUE(ros::service::call("stereo_slam/export_dem", exported));
  EXPECT_FALSE(exported.response.success);
  EXPECT_NE(exported.response.message.find("resolution_m"), std::string::npos) << exported.response.message;
  exported.request.resolution_m = 0;
  exported.request.directory = "/proc/pp_no_such_folder";
  ASSERT_TRUE(ros::service::call("stereo_slam/export_dem", exported));
  EXPECT_FALSE(exported.response.success);
  EXPECT_NE(exported.response.message.find("/proc/pp_no_such_folder"), std::string::npos) << exported.response.message;

  // Cleared: nothing to save, the SLAM's map kept; the topics empty.
  std_srvs::Trigger clear;
  ASSERT_TRUE(ros::service::call("stereo_slam/clear_dense_map", clear));
  EXPECT_TRUE(clear.response.success) << clear.response.message;
  save.request.path = (folder / "again.ply").string();
  ASSERT_TRUE(ros::service::call("stereo_slam/save_dense_map", save));
  EXPECT_FALSE(save.response.success);
  EXPECT_NE(save.response.message.find("nothing mapped yet"), std::string::npos) << save.response.message;
  EXPECT_TRUE(spinUntil(
      [&] {
        std::lock_guard<std::mutex> lock(mutex);
        return dense->width == 0;
      },
      10));
  planetary_perception::SaveMap slam_save;
  slam_save.request.path = (folder / "slam").string();
  ASSERT_TRUE(ros::service::call("stereo_slam/save", slam_save));
  EXPECT_TRUE(slam_save.response.success) << "the SLAM's map went with the dense map: " << slam_save.response.message;
  fs::remove_all(folder);
}

TEST(StereoSlamNode, DiagnosticsCountEveryPairAndNoDrop) {
  NodeOutputs out("stereo_slam");
  ASSERT_TRUE(spinUntil([&] { return !out.diagnostic("pairs processed").empty(); }, 10));
  EXPECT_EQ(out.diagnostic("dropped frames"), "0");
  EXPECT_EQ(out.diagnostic("queue length"), "0");
  EXPECT_EQ(out.diagnostic("tracking state"), ss::toString(ss::TrackingState::kTracking)) << out.diagnostics.message;
  EXPECT_GE(std::stoi(out.diagnostic("pairs processed")), static_cast<int>(bagFrames().left.size()) - 3);
  EXPECT_EQ(out.diagnostic("bad input"), "0");
}

namespace {

/// Feeds the second node instance (frames direct_map, direct_odom, direct_base; camera
/// direct_camera) with the bag's images under new stamps.
class DirectFeed {
 public:
  DirectFeed() {
    ros::NodeHandle nh;
    for (const char* side : {"left", "right"}) {
      images_.push_back(nh.advertise<sensor_msgs::Image>(std::string("direct_camera/") + side + "/image_rect", 5));
      infos_.push_back(nh.advertise<sensor_msgs::CameraInfo>(std::string("direct_camera/") + side + "/camera_info", 5));
    }
    // The camera 1.5 m above the base, looking forward (optical z along the base's x).
    Eigen::Matrix3d R;
    R << 0, 0, 1, -1, 0, 0, 0, -1, 0;
    statics_.sendTransform(pp::glue::toTransformStamped(pp::makePose(R, Eigen::Vector3d(0, 0, 1.5)), "direct_base",
                                                        "direct_camera", ros::Time(0)));
    spinUntil([this] { return images_[1].getNumSubscribers() > 0 && infos_[1].getNumSubscribers() > 0; }, 30);
  }

  /// The bag's frame k at stamp; modify changes the messages first.
  void publish(std::size_t k, const ros::Time& stamp,
               const std::function<void(sensor_msgs::Image&, sensor_msgs::Image&, sensor_msgs::CameraInfo&,
                                        sensor_msgs::CameraInfo&)>& modify = {},
               double right_offset_s = 0) {
    const BagFrames& bag = bagFrames();
    auto at = [k](const auto& m) { return std::next(m.begin(), static_cast<long>(k))->second; };
    sensor_msgs::Image l = at(bag.left), r = at(bag.right);
    sensor_msgs::CameraInfo li = at(bag.info_left), ri = at(bag.info_right);
    l.header.stamp = li.header.stamp = ri.header.stamp = stamp;
    r.header.stamp = stamp + ros::Duration(right_offset_s);
    l.header.frame_id = li.header.frame_id = "direct_camera";
    r.header.frame_id = ri.header.frame_id = "direct_camera_right";
    if (modify) modify(l, r, li, ri);
    infos_[0].publish(li);
    infos_[1].publish(ri);
    images_[0].publish(l);
    images_[1].publish(r);
    ros::spinOnce();
  }

 private:
  std::vector<ros::Publisher> images_, infos_;
  tf2_ros::StaticTransformBroadcaster statics_;
};

/// Whether the node's path starts at the stamp, with the base at the map's origin.
bool startsAtTheBase(NodeOutputs& out, const ros::Time& stamp) {
  std::lock_guard<std::mutex> lock(out.mutex_);
  return out.path && !out.path->poses.empty() && out.path->poses.front().header.stamp >= stamp &&
         pp::poseDistance(pp::glue::toPose(out.path->poses.front().pose), pp::Pose::Identity()).translation_m < 1e-3;
}

ros::Time directStamp() {
  static double t = 2000;
  return ros::Time(t += 0.2);
}

}  // namespace

TEST(StereoSlamNode, BadInputIsReportedAndTheNodeTracksWhenGoodInputReturns) {
  NodeOutputs out("stereo_slam_direct");
  DirectFeed feed;
  const auto odometryAt = [&](const ros::Time& t, double timeout_s = 30) {
    return spinUntil(
        [&] {
          std::lock_guard<std::mutex> lock(out.mutex_);
          return out.odometry.count(t) > 0;
        },
        timeout_s);
  };
  // Good pairs: tracking.
  std::size_t frame = 0;
  ros::Time t;
  for (; frame < 3; ++frame) feed.publish(frame, t = directStamp());
  ASSERT_TRUE(odometryAt(t)) << out.allLog();
  {
    std::lock_guard<std::mutex> lock(out.mutex_);
    EXPECT_EQ(out.odometry.at(t).header.frame_id, "direct_map");
    EXPECT_EQ(out.odometry.at(t).child_frame_id, "direct_base");
  }

  // Stereo images of two sizes.
  feed.publish(frame, directStamp(), [](sensor_msgs::Image&, sensor_msgs::Image& r, auto&, auto&) {
    r.height /= 2;
    r.data.resize(r.step * r.height);
  });
  EXPECT_TRUE(spinUntil([&] { return out.logged("the images of a stereo pair must have one size"); }, 10))
      << out.allLog();
  // An encoding the node does not take (mono16 of the same pixels).
  feed.publish(frame, directStamp(), [](sensor_msgs::Image& l, sensor_msgs::Image&, auto&, auto&) {
    const cv::Mat grey = *pp::glue::toCvImage(l, "mono8");
    cv::Mat wide;
    grey.convertTo(wide, CV_16U, 256);
    l = pp::glue::toImageMsg(wide, "mono16", l.header);
  });
  EXPECT_TRUE(spinUntil([&] { return out.logged("encoding 'mono16' is not supported (mono8, bgr8"); }, 10))
      << out.allLog();
  // NaN camera_info.
  feed.publish(frame, directStamp(), [](auto&, auto&, sensor_msgs::CameraInfo& li, auto&) {
    li.K[0] = li.P[0] = std::numeric_limits<double>::quiet_NaN();
  });
  EXPECT_TRUE(spinUntil([&] { return out.logged("/direct_camera/left/camera_info: K must be finite"); }, 10))
      << out.allLog();
  EXPECT_TRUE(spinUntil([&] { return out.diagnostic("bad input") == "3"; }, 5)) << out.diagnostic("bad input");

  // Unsynchronised stamps: never a pair; a warning after unsynced_warning_s (2 s here).
  const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(4);
  while (ros::WallTime::now() < until) {
    feed.publish(frame, directStamp(), {}, 0.05);
    spinUntil([] { return false; }, 0.2);
  }
  EXPECT_TRUE(spinUntil([&] { return out.logged("without a synchronised pair"); }, 5)) << out.allLog();
  EXPECT_TRUE(spinUntil(
      [&] {
        std::lock_guard<std::mutex> lock(out.mutex_);
        return out.diagnostics.message.find("without a synchronised pair") != std::string::npos;
      },
      5))
      << out.diagnostics.message;

  // Good pairs again: tracking goes on from the same map.
  std::size_t tracked_before;
  {
    std::lock_guard<std::mutex> lock(out.mutex_);
    tracked_before = out.odometry.size();
  }
  for (int i = 0; i < 3; ++i, ++frame) feed.publish(frame, t = directStamp());
  ASSERT_TRUE(odometryAt(t)) << out.allLog();
  {
    std::lock_guard<std::mutex> lock(out.mutex_);
    EXPECT_EQ(out.odometry.size(), tracked_before + 3);
  }
  EXPECT_TRUE(
      spinUntil([&] { return out.diagnostic("tracking state") == ss::toString(ss::TrackingState::kTracking); }, 5))
      << out.diagnostics.message;

  // Time going back (a bag loop): a warning and a new map, which starts at the base's pose.
  for (std::size_t k = 0; k < 3; ++k) feed.publish(k, t = ros::Time(1000 + 0.2 * k));
  ASSERT_TRUE(odometryAt(t)) << out.allLog();
  EXPECT_TRUE(spinUntil([&] { return out.logged("time jumped back"); }, 5)) << out.allLog();
  EXPECT_TRUE(spinUntil([&] { return startsAtTheBase(out, ros::Time(1000)); }, 5));
}

// The third instance (input: raw, camera raw_camera, frames raw_map / raw_odom / raw_base) gets
// the bag's pairs as a distorted camera turned by R would have seen them, with that calibration
// (K, D, R, P) in camera_info: it rectifies them and tracks the camera's true motion.
TEST(StereoSlamNode, RawPairsAreRectifiedFromTheirCalibration) {
  const BagFrames& bag = bagFrames();
  NodeOutputs out("stereo_slam_raw");
  ros::NodeHandle nh;
  std::vector<ros::Publisher> images, infos;
  for (const char* side : {"left", "right"}) {
    images.push_back(nh.advertise<sensor_msgs::Image>(std::string("raw_camera/") + side + "/image_raw", 5));
    infos.push_back(nh.advertise<sensor_msgs::CameraInfo>(std::string("raw_camera/") + side + "/camera_info", 5));
  }
  // The calibration: the bag's rectified P, raw K = P's 3x3, barrel distortion, small rotations.
  const sensor_msgs::CameraInfo& rect_left = bag.info_left.begin()->second;
  const sensor_msgs::CameraInfo& rect_right = bag.info_right.begin()->second;
  const std::vector<double> D = {-0.2, 0.05, 0.0005, -0.0003, 0.0};
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, 1, 0.1).normalized();
  const Eigen::Matrix3d R[2] = {Eigen::AngleAxisd(0.02, axis).toRotationMatrix(),
                                Eigen::AngleAxisd(0.018, axis).toRotationMatrix()};
  sensor_msgs::CameraInfo raw_info[2] = {rect_left, rect_right};
  cv::Mat map_x[2], map_y[2];
  for (int c = 0; c < 2; ++c) {
    sensor_msgs::CameraInfo& info = raw_info[c];
    info.distortion_model = "plumb_bob";
    info.D = D;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        info.K[3 * i + j] = info.P[4 * i + j];
        info.R[3 * i + j] = R[c](i, j);
      }
    // Raw pixel -> rectified pixel, to warp the rectified image into the raw one.
    const cv::Matx33d K(info.K.data()), Rm(info.R.data());
    const cv::Matx34d P(info.P.data());
    std::vector<cv::Point2f> raw_px, rect_px;
    for (int v = 0; v < static_cast<int>(info.height); ++v)
      for (int u = 0; u < static_cast<int>(info.width); ++u) raw_px.emplace_back(u, v);
    cv::undistortPoints(raw_px, rect_px, K, D, Rm, P);
    map_x[c].create(info.height, info.width, CV_32F);
    map_y[c].create(info.height, info.width, CV_32F);
    for (std::size_t i = 0; i < rect_px.size(); ++i) {
      map_x[c].at<float>(static_cast<int>(i / info.width), static_cast<int>(i % info.width)) = rect_px[i].x;
      map_y[c].at<float>(static_cast<int>(i / info.width), static_cast<int>(i % info.width)) = rect_px[i].y;
    }
  }
  // tf knows the raw camera: raw_base -> raw_camera = M * [R | 0], M the rectified camera's mounting.
  Eigen::Matrix3d forward;
  forward << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  const pp::Pose M = pp::makePose(forward, Eigen::Vector3d(0, 0, 1.5));
  tf2_ros::StaticTransformBroadcaster statics;
  statics.sendTransform(pp::glue::toTransformStamped(M * pp::makePose(R[0], Eigen::Vector3d::Zero()), "raw_base",
                                                     "raw_camera", ros::Time(0)));
  ASSERT_TRUE(spinUntil([&] { return images[1].getNumSubscribers() > 0 && infos[1].getNumSubscribers() > 0; }, 30));

  constexpr std::size_t kFrames = 15;
  std::vector<ros::Time> stamps;
  for (std::size_t k = 0; k < kFrames; ++k) {
    const ros::Time t(3000 + 0.2 * static_cast<double>(k));
    stamps.push_back(t);
    for (int c = 0; c < 2; ++c) {
      const sensor_msgs::Image& rect = std::next((c ? bag.right : bag.left).begin(), static_cast<long>(k))->second;
      cv::Mat raw;
      cv::remap(*pp::glue::toCvImage(rect, "mono8"), raw, map_x[c], map_y[c], cv::INTER_LINEAR);
      std_msgs::Header h;
      h.stamp = t;
      h.frame_id = c ? "raw_camera_right" : "raw_camera";
      sensor_msgs::CameraInfo info = raw_info[c];
      info.header = h;
      infos[static_cast<std::size_t>(c)].publish(info);
      images[static_cast<std::size_t>(c)].publish(pp::glue::toImageMsg(raw, "mono8", h));
    }
    spinUntil([] { return false; }, 0.05);
  }
  ASSERT_TRUE(spinUntil(
      [&] {
        std::lock_guard<std::mutex> lock(out.mutex_);
        return out.odometry.count(stamps.back()) > 0;
      },
      60))
      << out.allLog();
  // The camera's motion from the first pair, estimated (T_cam0_camk = M^-1 T_map_base(k) M) and true.
  const pp::Pose T_map_base = [&] {
    std::lock_guard<std::mutex> lock(out.mutex_);
    return pp::glue::toPose(out.odometry.at(stamps.back()).pose.pose);
  }();
  const pp::Pose estimated = M.inverse() * T_map_base * M;
  const pp::Pose truth = bag.T_map_cam.begin()->second.inverse() *
                         std::next(bag.T_map_cam.begin(), static_cast<long>(kFrames - 1))->second;
  const pp::PoseDistance d = pp::poseDistance(estimated, truth);
  EXPECT_GT(truth.translation().norm(), 0.5);
  EXPECT_LT(d.translation_m, 0.03) << "over " << truth.translation().norm() << " m";
  EXPECT_LT(d.rotation_rad, 1.0 * kDeg);
}

TEST(StereoSlamNode, SaveFailsSayingWhyAndResetStartsANewMap) {
  NodeOutputs out("stereo_slam_direct");
  DirectFeed feed;
  ASSERT_TRUE(ros::service::waitForService("stereo_slam_direct/save", ros::Duration(10)));
  // After the test above the node has a map (its time-jump pair started one).
  planetary_perception::SaveMap save;
  save.request.path = "/proc/pp_stereo_slam_map";
  ASSERT_TRUE(ros::service::call("stereo_slam_direct/save", save));
  EXPECT_FALSE(save.response.success);
  EXPECT_NE(save.response.message.find("/proc/pp_stereo_slam_map"), std::string::npos) << save.response.message;

  // A writable folder: the library's files.
  const fs::path folder = fs::temp_directory_path() / ("pp_stereo_slam_map_" + std::to_string(::getpid()));
  ros::Time t;
  for (std::size_t k = 1; k < 4; ++k) feed.publish(k, t = directStamp());
  ASSERT_TRUE(spinUntil(
      [&] {
        std::lock_guard<std::mutex> lock(out.mutex_);
        return out.odometry.count(t) > 0;
      },
      30))
      << out.allLog();
  save.request.path = folder.string();
  ASSERT_TRUE(ros::service::call("stereo_slam_direct/save", save));
  EXPECT_TRUE(save.response.success) << save.response.message;
  EXPECT_EQ(save.response.path, folder.string());
  EXPECT_TRUE(fs::is_directory(folder));
  EXPECT_FALSE(fs::is_empty(folder));
  fs::remove_all(folder);

  std_srvs::Trigger reset;
  ASSERT_TRUE(ros::service::call("stereo_slam_direct/reset", reset));
  EXPECT_TRUE(reset.response.success);
  EXPECT_NE(reset.response.message.find("keyframes dropped"), std::string::npos) << reset.response.message;
  save.request.path = folder.string();
  ASSERT_TRUE(ros::service::call("stereo_slam_direct/save", save));
  EXPECT_FALSE(save.response.success);
  EXPECT_NE(save.response.message.find("no map yet"), std::string::npos) << save.response.message;
  // The next pairs start a new map at the base.
  const ros::Time start = directStamp();
  feed.publish(4, start);
  for (std::size_t k = 5; k < 7; ++k) feed.publish(k, t = directStamp());
  ASSERT_TRUE(spinUntil(
      [&] {
        std::lock_guard<std::mutex> lock(out.mutex_);
        return out.odometry.count(t) > 0;
      },
      30))
      << out.allLog();
  EXPECT_TRUE(spinUntil([&] { return startsAtTheBase(out, start); }, 5));
}

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_stereo_slam_node");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}

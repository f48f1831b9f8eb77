// stereo_slam: stereo SLAM on a rectified pair (library planetary_perception_stereo_slam, after
// S-PTAM as the construction-mapping paper modifies it). Subscribes left/image_rect,
// right/image_rect and their camera_info in sync; publishes ~odometry (base_link in map), ~path
// (the trajectory, corrected by loop closures), ~map_points (latched) and ~keyframes; tf map ->
// odom -> base_link (REP 105); services ~reset and ~save; diagnostics.
//
// The dense map (library planetary_perception_dense_mapping): each keyframe's disparity is
// filtered and fused into a voxel map and an OctoMap at the keyframe's pose, re-fused when loop
// closure or bundle adjustment moves keyframes; published as ~dense_points, ~octomap_points,
// ~octomap_markers, ~dem (OccupancyGrid) and ~hillshade; services ~save_dense_map, ~export_dem and
// ~clear_dense_map.
//
// Threads: the synchroniser's callback only queues the pair (deterministic: every pair, in order;
// else the newest one, the ones it replaces counted as dropped); one worker thread converts,
// checks, runs StereoSlam::process and publishes. Bad input (sizes, encodings, camera_info) is
// reported (ROS_ERROR, diagnostics) and the pair dropped; the node carries on.
//
// The map is the base's pose at the first pair: the SLAM's initial camera pose is tf base_link ->
// camera at that stamp. At every pair T_map_base = T_map_cam * T_cam_base with T_cam_base from tf
// at the pair's stamp (the mast may pan). odom -> base_link composes the frame-to-frame motion of
// the base, without the jumps of loop closures and relocalizations, which go to map -> odom.
#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include <diagnostic_updater/diagnostic_updater.h>
#include <geometry_msgs/PoseArray.h>
#include <image_transport/image_transport.h>
#include <image_transport/subscriber_filter.h>
#include <message_filters/subscriber.h>
#include <message_filters/sync_policies/approximate_time.h>
#include <message_filters/sync_policies/exact_time.h>
#include <message_filters/synchronizer.h>
#include <nav_msgs/OccupancyGrid.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/transform_broadcaster.h>
#include <visualization_msgs/MarkerArray.h>
#include <opencv2/imgproc.hpp>

#include "planetary_perception/ExportDem.h"
#include "planetary_perception/SaveMap.h"
#include "planetary_perception/ros/activity.h"
#include "planetary_perception/ros/conversions.h"
#include "planetary_perception/ros/param_loader.h"
#include "planetary_perception/ros/tf_lookup.h"
#include "planetary_perception/stereo_slam/place_recognition.h"
#include "planetary_perception/stereo_slam/rectification.h"
#include "planetary_perception/stereo_slam/slam.h"
#include "planetary_perception/stereo_slam/stereo_slam_node_config.h"

namespace pp = planetary_perception;
namespace ss = planetary_perception::stereo_slam;
namespace dm = planetary_perception::dense_mapping;
namespace glue = planetary_perception::glue;
namespace fs = std::filesystem;
using diagnostic_msgs::DiagnosticStatus;
using sensor_msgs::CameraInfo;
using sensor_msgs::CameraInfoConstPtr;
using sensor_msgs::Image;
using sensor_msgs::ImageConstPtr;

namespace {

/// A pair more than this many seconds behind (queued, deterministic mode) is a warning in diagnostics.
constexpr std::size_t kQueueWarning = 30;
/// The same kind of problem is logged at most this often [s, wall time].
constexpr double kThrottleS = 5.0;

/// The library's covariance of T_map_cam (rotation vector, translation; a perturbation on the
/// right, in the camera frame) as the covariance of T_map_base = T_map_cam * T_cam_base in ROS
/// order (x, y, z, rotation about x, y, z) on the axes of the map frame.
pp::Matrix6d baseCovariance(const pp::Matrix6d& c_cam, const pp::Pose& T_cam_base, const pp::Pose& T_map_base) {
  // T_map_cam Exp(xi) T_cam_base = T_map_base Exp(Ad(T_base_cam) xi).
  const pp::Pose T_base_cam = T_cam_base.inverse();
  const Eigen::Matrix3d R = T_base_cam.linear();
  pp::Matrix6d adjoint = pp::Matrix6d::Zero();
  adjoint.topLeftCorner<3, 3>() = R;
  adjoint.bottomRightCorner<3, 3>() = R;
  adjoint.bottomLeftCorner<3, 3>() = pp::skew(T_base_cam.translation()) * R;
  // Base-frame perturbation to the map's axes, and (rotation, translation) to (translation, rotation).
  pp::Matrix6d to_map = pp::Matrix6d::Zero();
  to_map.topRightCorner<3, 3>() = T_map_base.linear();
  to_map.bottomLeftCorner<3, 3>() = T_map_base.linear();
  const pp::Matrix6d J = to_map * adjoint;
  return J * c_cam * J.transpose();
}

ros::Time toRos(std::int64_t ns) {
  ros::Time t;
  t.fromNSec(static_cast<std::uint64_t>(ns));
  return t;
}

std::string size(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

/// A synchronised pair as it arrived.
struct Pair {
  ImageConstPtr left, right;
  CameraInfoConstPtr info_left, info_right;
};

/// A pair converted and checked.
struct Input {
  cv::Mat left, right;
  pp::StereoCamera camera;
  Eigen::Matrix3d R_rect_raw = Eigen::Matrix3d::Identity();  ///< input raw: the left rectification (x_rect = R x_raw)
};

/// Per kind of problem, whether it may be logged again (wall time, so that a paused or not yet
/// started simulated clock does not silence the node).
class Throttle {
 public:
  bool ready(const std::string& kind) {
    std::lock_guard<std::mutex> lock(mutex_);
    const ros::WallTime now = ros::WallTime::now();
    auto it = last_.find(kind);
    if (it != last_.end() && (now - it->second).toSec() < kThrottleS) return false;
    last_[kind] = now;
    return true;
  }

 private:
  std::mutex mutex_;
  std::map<std::string, ros::WallTime> last_;
};

class StereoSlamNode {
 public:
  StereoSlamNode(ros::NodeHandle nh, ros::NodeHandle pnh) : nh_(nh), it_(nh), tf_(ros::Duration(30)), listener_(tf_) {
    listener_.subscribe(nh);
    cfg_ = glue::loadConfig<ss::StereoSlamNodeConfig>(pnh);
    // The vocabulary is read when the map starts (at the first pair): a bad file must stop the
    // node now, naming the parameter.
    if (cfg_.slam.loop.enabled && !cfg_.slam.loop.vocabulary.empty()) {
      const auto vocabulary = ss::Vocabulary::load(cfg_.slam.loop.vocabulary);
      if (!vocabulary)
        throw pp::ConfigError("parameter '" + pnh.resolveName("slam/loop/vocabulary") + "': " + vocabulary.error());
    }
    odometry_pub_ = pnh.advertise<nav_msgs::Odometry>("odometry", 10);
    path_pub_ = pnh.advertise<nav_msgs::Path>("path", 1, true);
    points_pub_ = pnh.advertise<sensor_msgs::PointCloud2>("map_points", 1, true);
    keyframes_pub_ = pnh.advertise<geometry_msgs::PoseArray>("keyframes", 1, true);
    reset_service_ = pnh.advertiseService("reset", &StereoSlamNode::onReset, this);
    save_service_ = pnh.advertiseService("save", &StereoSlamNode::onSave, this);
    dense_points_pub_ = pnh.advertise<sensor_msgs::PointCloud2>("dense_points", 1, true);
    octomap_points_pub_ = pnh.advertise<sensor_msgs::PointCloud2>("octomap_points", 1, true);
    octomap_markers_pub_ = pnh.advertise<visualization_msgs::MarkerArray>("octomap_markers", 1, true);
    dem_pub_ = pnh.advertise<nav_msgs::OccupancyGrid>("dem", 1, true);
    // A plain latched publisher: image_transport publishes only while someone subscribes, so a
    // latched hillshade would be lost on the viewers that come later.
    hillshade_pub_ = pnh.advertise<Image>("hillshade", 1, true);
    save_dense_service_ = pnh.advertiseService("save_dense_map", &StereoSlamNode::onSaveDense, this);
    export_dem_service_ = pnh.advertiseService("export_dem", &StereoSlamNode::onExportDem, this);
    clear_dense_service_ = pnh.advertiseService("clear_dense_map", &StereoSlamNode::onClearDense, this);
    subscribe();
    diagnostics_.setHardwareID("stereo camera " + left_.getTopic());
    diagnostics_.add("stereo slam", this, &StereoSlamNode::diagnose);
    // Wall timers: diagnostics and warnings go on while a simulated clock is paused.
    diagnostics_timer_ = nh.createWallTimer(ros::WallDuration(1.0), [this](const ros::WallTimerEvent&) {
      diagnostics_.force_update();
      std::string unsynced;
      {
        std::lock_guard<std::mutex> lock(stats_mutex_);
        unsynced = unsyncedMessage();
      }
      if (!unsynced.empty() && throttle_.ready("unsynced")) ROS_WARN("stereo_slam: %s", unsynced.c_str());
    });
    worker_ = std::thread([this] { work(); });
    const std::string loops = !cfg_.slam.loop.enabled             ? "disabled"
                              : cfg_.slam.loop.vocabulary.empty() ? "off (no vocabulary)"
                                                                  : "with " + cfg_.slam.loop.vocabulary;
    ROS_INFO("stereo_slam: %s and %s (%s sync), %s; frames %s -> %s -> %s; loop closure %s", left_.getTopic().c_str(),
             right_.getTopic().c_str(), cfg_.sync.c_str(),
             cfg_.deterministic ? "deterministic (every pair processed in order)"
                                : "real time (the newest pair processed, the others dropped)",
             cfg_.map_frame.c_str(), cfg_.odom_frame.c_str(), cfg_.base_frame.c_str(), loops.c_str());
    if (cfg_.dense_map)
      ROS_INFO("stereo_slam: dense map of %.3f m voxels (seen %d times)%s, DEM cells of %.2f m",
               cfg_.dense.voxels.resolution_m, cfg_.dense.voxels.min_hits,
               cfg_.dense.octomap ? (", OctoMap of " + std::to_string(cfg_.dense.occupancy.resolution_m) + " m").c_str()
                                  : "",
               cfg_.dense.dem.resolution_m);
  }

  ~StereoSlamNode() {
    {
      std::lock_guard<std::mutex> lock(queue_mutex_);
      stopping_ = true;
    }
    queue_cv_.notify_all();
    if (worker_.joinable()) worker_.join();
  }

 private:
  using Exact = message_filters::sync_policies::ExactTime<Image, Image, CameraInfo, CameraInfo>;
  using Approx = message_filters::sync_policies::ApproximateTime<Image, Image, CameraInfo, CameraInfo>;

  void subscribe() {
    const int q = cfg_.queue_size;
    // Raw images are rectified here from their camera_info (K, D, R, P), as image_proc would.
    const std::string image = cfg_.input == "raw" ? "image_raw" : "image_rect";
    left_.subscribe(it_, "left/" + image, q);
    right_.subscribe(it_, "right/" + image, q);
    left_info_.subscribe(nh_, "left/camera_info", q);
    right_info_.subscribe(nh_, "right/camera_info", q);
    // Left images that never make a pair mean stamps that do not match: counted for the warning.
    left_.registerCallback(boost::function<void(const ImageConstPtr&)>([this](const ImageConstPtr&) {
      std::lock_guard<std::mutex> lock(stats_mutex_);
      ++left_images_;
      if (unpaired_left_++ == 0) first_unpaired_ = ros::WallTime::now();
    }));
    if (cfg_.sync == "exact") {
      exact_ = std::make_unique<message_filters::Synchronizer<Exact>>(Exact(q), left_, right_, left_info_, right_info_);
      exact_->registerCallback(&StereoSlamNode::onPair, this);
      // A bag played in a loop: when the last pair of a pass completes, the synchroniser drops all
      // older incomplete pairs, the next pass's first among them if part of it has come. That pair
      // is completed here from its messages still to come (after the synchroniser's callbacks, so
      // before any later pair completes: each topic comes in order).
      exact_->registerDropCallback(&StereoSlamNode::onDropped, this);
      left_.registerCallback(&StereoSlamNode::rescue<0, Image>, this);
      right_.registerCallback(&StereoSlamNode::rescue<1, Image>, this);
      left_info_.registerCallback(&StereoSlamNode::rescue<2, CameraInfo>, this);
      right_info_.registerCallback(&StereoSlamNode::rescue<3, CameraInfo>, this);
    } else {
      approx_ =
          std::make_unique<message_filters::Synchronizer<Approx>>(Approx(q), left_, right_, left_info_, right_info_);
      approx_->setMaxIntervalDuration(ros::Duration(cfg_.max_interval_s));
      approx_->registerCallback(&StereoSlamNode::onPair, this);
    }
  }

  /// An incomplete pair the synchroniser dropped; kept when stamped well before the last pair (the
  /// next pass of a looped bag). Under the synchroniser's lock, on the spinner's one thread.
  void onDropped(const ImageConstPtr& l, const ImageConstPtr& r, const CameraInfoConstPtr& li,
                 const CameraInfoConstPtr& ri) {
    const ros::Time stamp = l ? l->header.stamp : r ? r->header.stamp : li ? li->header.stamp : ri->header.stamp;
    if (stamp + ros::Duration(1.0) < last_synced_) rescued_ = {stamp, {l, r, li, ri}};
  }

  /// Completes the rescued pair with message i when it is the pair's; queues the pair once whole.
  template <int i, class M>
  void rescue(const boost::shared_ptr<const M>& m) {
    if (!rescued_ || m->header.stamp != rescued_->stamp) return;
    Pair& p = rescued_->pair;
    if constexpr (i == 0) p.left = p.left ? p.left : m;
    if constexpr (i == 1) p.right = p.right ? p.right : m;
    if constexpr (i == 2) p.info_left = p.info_left ? p.info_left : m;
    if constexpr (i == 3) p.info_right = p.info_right ? p.info_right : m;
    if (!p.left || !p.right || !p.info_left || !p.info_right) return;
    const Pair whole = p;
    rescued_.reset();
    ROS_INFO("stereo_slam: the pair at %.3f, dropped by the synchroniser at a jump back in time, is put back",
             whole.left->header.stamp.toSec());
    onPair(whole.left, whole.right, whole.info_left, whole.info_right);
  }

  /// Queues the pair, nothing else (the worker does the rest).
  void onPair(const ImageConstPtr& l, const ImageConstPtr& r, const CameraInfoConstPtr& li,
              const CameraInfoConstPtr& ri) {
    last_synced_ = l->header.stamp;
    activity_.input();
    {
      std::lock_guard<std::mutex> lock(stats_mutex_);
      unpaired_left_ = 0;
    }
    {
      std::lock_guard<std::mutex> lock(queue_mutex_);
      if (!cfg_.deterministic && !queue_.empty()) {
        dropped_ += static_cast<long>(queue_.size());
        queue_.clear();
      }
      queue_.push_back({l, r, li, ri});
    }
    queue_cv_.notify_one();
  }

  void work() {
    for (;;) {
      Pair pair;
      {
        std::unique_lock<std::mutex> lock(queue_mutex_);
        const bool ready =
            queue_cv_.wait_for(lock, std::chrono::milliseconds(200), [this] { return stopping_ || !queue_.empty(); });
        if (stopping_) return;
        if (!ready) {
          // Idle: what a rate limit held back is published now (the end of a bag, a pause).
          lock.unlock();
          std::lock_guard<std::mutex> slam_lock(slam_mutex_);
          flushHeldBack();
          continue;
        }
        pair = queue_.front();
        queue_.pop_front();
      }
      std::lock_guard<std::mutex> slam_lock(slam_mutex_);
      process(pair);
    }
  }

  /// Converts and checks a pair; fails saying what is wrong with it, naming the topics.
  pp::Result<Input> convert(const Pair& pair) const {
    using R = pp::Result<Input>;
    const pp::CameraInfo li = glue::toCameraInfo(*pair.info_left), ri = glue::toCameraInfo(*pair.info_right);
    if (const std::string p = li.problem(); !p.empty())
      return R::failure("camera_info on " + left_info_.getTopic() + ": " + p);
    if (const std::string p = ri.problem(); !p.empty())
      return R::failure("camera_info on " + right_info_.getTopic() + ": " + p);
    std::optional<ss::StereoRectifier> rectifier;
    if (cfg_.input == "raw") {
      auto created = rectifierFor(li, ri);
      if (!created)
        return R::failure("camera_info on " + left_info_.getTopic() + " and " + right_info_.getTopic() +
                          " cannot rectify the raw pair: " + created.error());
      rectifier = *created;
    }
    auto camera = rectifier ? pp::Result<pp::StereoCamera>::success(rectifier->camera())
                            : pp::StereoCamera::fromCameraInfo(li, ri);
    if (!camera)
      return R::failure("camera_info on " + left_info_.getTopic() + " and " + right_info_.getTopic() +
                        " is not a rectified stereo pair: " + camera.error());
    for (const auto& [image, topic] :
         {std::pair{pair.left, left_.getTopic()}, std::pair{pair.right, right_.getTopic()}})
      if (const auto size = glue::checkImageSize(*image, cfg_.max_image_px); !size)
        return R::failure("image on " + topic + ": " + size.error());
    auto left = glue::toMono8OrBgr8(*pair.left);
    if (!left) return R::failure("image on " + left_.getTopic() + ": " + left.error());
    auto right = glue::toMono8OrBgr8(*pair.right);
    if (!right) return R::failure("image on " + right_.getTopic() + ": " + right.error());
    if (left->size() != right->size())
      return R::failure("the left image (" + left_.getTopic() + ") is " + size(left->cols, left->rows) +
                        " but the right one (" + right_.getTopic() + ") " + size(right->cols, right->rows) +
                        ": the images of a stereo pair must have one size");
    if (left->cols != li.width || left->rows != li.height)
      return R::failure("the images are " + size(left->cols, left->rows) + " but camera_info on " +
                        left_info_.getTopic() + " says " + size(li.width, li.height));
    Input in{*left, *right, *camera};
    if (rectifier) {
      auto rectified = rectifier->rectify(in.left, in.right);
      if (!rectified) return R::failure(rectified.error());
      in.left = rectified->first;
      in.right = rectified->second;
      in.R_rect_raw = rectifier->leftRectification();
    }
    if (in.left.type() != in.right.type()) {  // one colour, one grey: both grey
      if (in.left.channels() == 3) cv::cvtColor(in.left, in.left, cv::COLOR_BGR2GRAY);
      if (in.right.channels() == 3) cv::cvtColor(in.right, in.right, cv::COLOR_BGR2GRAY);
    }
    return R::success(std::move(in));
  }

  /// The rectifier of a raw calibration, made again only when the calibration changes.
  pp::Result<ss::StereoRectifier> rectifierFor(const pp::CameraInfo& li, const pp::CameraInfo& ri) const {
    const auto same = [](const pp::CameraInfo& a, const pp::CameraInfo& b) {
      return a.width == b.width && a.height == b.height && a.D == b.D && a.K == b.K && a.R == b.R && a.P == b.P;
    };
    if (!rectifier_ || !same(li, rectifier_info_[0]) || !same(ri, rectifier_info_[1])) {
      auto created = ss::StereoRectifier::create(li, ri);
      if (!created) return created;
      rectifier_ = std::move(created.value());
      rectifier_info_[0] = li;
      rectifier_info_[1] = ri;
    }
    return pp::Result<ss::StereoRectifier>::success(*rectifier_);
  }

  /// Empty when the camera is the one the map was started with.
  std::string cameraChange(const pp::StereoCamera& c) const {
    const pp::StereoCamera& m = slam_->camera();
    const auto differs = [](double a, double b) { return std::abs(a - b) > 1e-6 * std::max(1.0, std::abs(a)); };
    if (c.left().width() != m.left().width() || c.left().height() != m.left().height())
      return "image size " + size(c.left().width(), c.left().height()) + ", the map's camera " +
             size(m.left().width(), m.left().height());
    if (differs(c.left().fx(), m.left().fx()) || differs(c.left().fy(), m.left().fy()) ||
        differs(c.left().cx(), m.left().cx()) || differs(c.left().cy(), m.left().cy()) ||
        differs(c.baseline(), m.baseline()))
      return "another calibration (fx " + std::to_string(c.left().fx()) + " px, baseline " +
             std::to_string(c.baseline()) + " m; the map's: fx " + std::to_string(m.left().fx()) + " px, baseline " +
             std::to_string(m.baseline()) + " m)";
    return "";
  }

  /// T_cam_base at stamp, polling tf for at most tf_timeout_s of wall time.
  pp::Result<pp::Pose> cameraToBase(const std::string& camera_frame, const ros::Time& stamp) {
    const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(cfg_.tf_timeout_s);
    while (ros::ok() && ros::WallTime::now() < until && !tf_.canTransform(camera_frame, cfg_.base_frame, stamp))
      ros::WallDuration(0.005).sleep();
    return glue::lookupTransform(tf_, camera_frame, cfg_.base_frame, stamp, ros::Duration(0));
  }

  /// Logs (once per kind of problem: the message up to its first ':' every kThrottleS) and counts.
  void badInput(const std::string& why, const ros::Time& stamp) {
    if (throttle_.ready(why.substr(0, why.find(':'))))
      ROS_ERROR("stereo_slam: dropping the pair at %.3f: %s (the node carries on)", stamp.toSec(), why.c_str());
    activity_.refused();
    std::lock_guard<std::mutex> lock(stats_mutex_);
    ++bad_input_;
    last_problem_ = why;
    last_pair_ok_ = false;
  }

  void skipped(const std::string& kind, const std::string& why, const ros::Time& stamp) {
    if (throttle_.ready(kind)) ROS_WARN("stereo_slam: skipping the pair at %.3f: %s", stamp.toSec(), why.c_str());
    activity_.refused();
    std::lock_guard<std::mutex> lock(stats_mutex_);
    ++skipped_;
    last_problem_ = why;
    last_pair_ok_ = false;
  }

  /// Everything for one pair, under slam_mutex_.
  void process(const Pair& pair) {
    const ros::WallTime start = ros::WallTime::now();
    const ros::Time stamp = pair.left->header.stamp;
    const std::int64_t stamp_ns = static_cast<std::int64_t>(stamp.toNSec());
    if (slam_ && stamp_ns <= last_stamp_ns_) {
      const double back_s = 1e-9 * static_cast<double>(last_stamp_ns_ - stamp_ns);
      if (stamp_ns == last_stamp_ns_) return skipped("stamp", "its stamp is the last pair's", stamp);
      if (cfg_.time_jump == "drop")
        return skipped("time", "time jumped back by " + std::to_string(back_s) + " s (time_jump: drop)", stamp);
      ROS_WARN("stereo_slam: time jumped back by %.3f s (a bag loop?): resetting the map (time_jump: reset)", back_s);
      resetMap();
    }

    auto in = convert(pair);
    if (!in) return badInput(in.error(), stamp);
    if (slam_) {
      if (const std::string change = cameraChange(in->camera); !change.empty())
        return badInput("the stereo camera differs from the one the map was started with: " + change +
                            "; call ~reset to start a new map with it",
                        stamp);
    }
    const std::string camera_frame =
        pair.left->header.frame_id.empty() ? cfg_.camera_frame : pair.left->header.frame_id;
    auto T_cam_base = cameraToBase(camera_frame, stamp);
    if (!T_cam_base) {
      if (!slam_)
        return skipped("tf",
                       "the map starts at the first pair with tf " + cfg_.base_frame + " -> " + camera_frame + ": " +
                           T_cam_base.error(),
                       stamp);
      if (!last_T_cam_base_) return skipped("tf", T_cam_base.error(), stamp);
      if (throttle_.ready("tf"))
        ROS_WARN("stereo_slam: the pair at %.3f uses the last camera mounting known: %s", stamp.toSec(),
                 T_cam_base.error().c_str());
      T_cam_base = pp::Result<pp::Pose>::success(*last_T_cam_base_);
    }
    last_T_cam_base_ = *T_cam_base;
    // tf knows the raw camera; the SLAM's camera is the rectified one, turned by R.
    if (cfg_.input == "raw")
      T_cam_base = pp::Result<pp::Pose>::success(pp::makePose(in->R_rect_raw, Eigen::Vector3d::Zero()) * *T_cam_base);

    if (!slam_) {
      auto created = ss::StereoSlam::create(in->camera, cfg_.slam);
      if (!created) return badInput("cannot start the SLAM: " + created.error(), stamp);
      slam_ = std::move(created.value());
      if (cfg_.dense_map) {
        auto dense = dm::DenseMap::create(in->camera, cfg_.dense);
        if (!dense) {
          slam_.reset();
          return badInput("cannot start the dense map: " + dense.error(), stamp);
        }
        dense_ = std::move(dense.value());
      }
      const Eigen::Vector3d t = T_cam_base->inverse().translation();
      ROS_INFO("stereo_slam: starting a map at %.3f: %s, camera frame %s at (%.3f, %.3f, %.3f) m in %s", stamp.toSec(),
               size(in->camera.left().width(), in->camera.left().height()).c_str(), camera_frame.c_str(), t.x(), t.y(),
               t.z(), cfg_.base_frame.c_str());
    }

    // Until the map starts (enough stereo points), the map is the base's pose at the latest pair.
    if (slam_->state() == ss::TrackingState::kNotInitialized) slam_->setInitialPose(T_cam_base->inverse());
    auto processed = slam_->process(stamp_ns, in->left, in->right);
    if (!processed) return badInput("StereoSlam::process: " + processed.error(), stamp);
    const ss::FrameResult& r = *processed;
    last_stamp_ns_ = stamp_ns;
    std_msgs::Header header;
    header.stamp = stamp;
    header.frame_id = cfg_.map_frame;

    const bool tracking = r.state == ss::TrackingState::kTracking;
    if (tracking) publishPose(r, *T_cam_base, header);
    if (r.state != previous_state_) {
      if (r.state == ss::TrackingState::kLost)
        ROS_WARN("stereo_slam: tracking lost at %.3f: %s", stamp.toSec(), r.message.c_str());
      else if (tracking && previous_state_ == ss::TrackingState::kLost)
        ROS_INFO("stereo_slam: tracking again at %.3f%s", stamp.toSec(), r.relocalized ? " (relocalized)" : "");
    }
    if (r.loop_closed) ROS_INFO("stereo_slam: loop closed at %.3f: %s", stamp.toSec(), r.message.c_str());
    previous_state_ = r.state;
    if (dense_ && r.keyframe) fuseKeyframe(r, *in, stamp);

    // The path (every pair, rate-limited; at once after a loop closure), map points and keyframes
    // (at keyframes, rate-limited; at once after a loop closure).
    if (tracking) path_dirty_ = true;
    if (r.keyframe || r.loop_closed) map_dirty_ = true;
    if (path_dirty_ &&
        (r.loop_closed || 1e-9 * static_cast<double>(stamp_ns - last_path_ns_) >= cfg_.path_min_period_s))
      publishPath(stamp);
    if (map_dirty_ &&
        (r.loop_closed || 1e-9 * static_cast<double>(stamp_ns - last_map_ns_) >= cfg_.map_points_min_period_s))
      publishMap(stamp);
    if (dense_dirty_ &&
        (r.loop_closed || 1e-9 * static_cast<double>(stamp_ns - last_dense_ns_) >= cfg_.dense_map_min_period_s))
      publishDense(stamp);

    std::lock_guard<std::mutex> lock(stats_mutex_);
    ++processed_;
    last_pair_ok_ = true;
    last_state_ = r.state;
    last_result_ = r;
    last_node_s_ = (ros::WallTime::now() - start).toSec();
    activity_.processed(last_node_s_, tracking);  // succeeded: pairs tracked
    total_slam_s_ += r.seconds;
    keyframes_ = slam_->map().keyframeCount();
    map_points_ = slam_->map().pointCount();
    loops_ = slam_->loopsClosed();
  }

  /// Odometry and tf of base_link for a tracked pair.
  void publishPose(const ss::FrameResult& r, const pp::Pose& T_cam_base, const std_msgs::Header& header) {
    const pp::Pose T_map_base = r.T_map_cam * T_cam_base;
    const std::int64_t stamp_ns = static_cast<std::int64_t>(header.stamp.toNSec());
    // The base's motion since the last tracked pair, without loop-closure or relocalization jumps.
    pp::Pose delta = pp::Pose::Identity();
    double dt_s = 0;
    if (!T_odom_base_) {
      T_odom_base_ = T_map_base;  // map -> odom starts as the identity
    } else if (previous_state_ == ss::TrackingState::kTracking && !r.relocalized) {
      pp::Pose previous = *T_map_base_previous_;
      if (r.loop_closed) {  // the previous pose as the loop closure corrected it
        const ss::Trajectory trajectory = slam_->trajectory();
        const auto mounting = T_cam_base_at_.find(previous_stamp_ns_);
        for (auto it = trajectory.rbegin(); it != trajectory.rend() && mounting != T_cam_base_at_.end(); ++it)
          if (it->stamp_ns == previous_stamp_ns_) {
            previous = it->pose * mounting->second;
            break;
          }
      }
      delta = previous.inverse() * T_map_base;
      dt_s = 1e-9 * static_cast<double>(stamp_ns - previous_stamp_ns_);
      T_odom_base_ = *T_odom_base_ * delta;
    }  // else: the first pose after being lost: odom holds still, map -> odom takes the jump
    T_map_base_previous_ = T_map_base;
    previous_stamp_ns_ = stamp_ns;
    T_cam_base_at_[stamp_ns] = T_cam_base;
    if (cfg_.path_max_length > 0)
      while (static_cast<int>(T_cam_base_at_.size()) > cfg_.path_max_length)
        T_cam_base_at_.erase(T_cam_base_at_.begin());

    if (cfg_.publish_tf) {
      std::vector<geometry_msgs::TransformStamped> transforms{
          glue::toTransformStamped(*T_odom_base_, cfg_.odom_frame, cfg_.base_frame, header.stamp)};
      if (cfg_.publish_map_tf)
        transforms.push_back(glue::toTransformStamped(T_map_base * T_odom_base_->inverse(), cfg_.map_frame,
                                                      cfg_.odom_frame, header.stamp));
      broadcaster_.sendTransform(transforms);
    }
    nav_msgs::Odometry odometry;
    odometry.header = header;
    odometry.child_frame_id = cfg_.base_frame;
    odometry.pose = glue::toPoseWithCovarianceMsg({T_map_base, baseCovariance(r.covariance, T_cam_base, T_map_base)});
    if (dt_s > 0) odometry.twist.twist = glue::toTwistMsg(delta, dt_s);
    odometry_pub_.publish(odometry);
  }

  /// The base's pose for a camera pose of the trajectory (the mounting at its stamp, or the nearest one known).
  pp::Pose basePose(const ss::StampedPose& p) const {
    auto it = T_cam_base_at_.lower_bound(p.stamp_ns);
    if (it == T_cam_base_at_.end()) {
      if (T_cam_base_at_.empty()) return p.pose;
      --it;
    }
    return p.pose * it->second;
  }

  void publishPath(const ros::Time& stamp) {
    nav_msgs::Path path;
    path.header.stamp = stamp;
    path.header.frame_id = cfg_.map_frame;
    if (slam_) {
      const ss::Trajectory trajectory = slam_->trajectory();
      std::size_t first = 0;
      if (cfg_.path_max_length > 0 && trajectory.size() > static_cast<std::size_t>(cfg_.path_max_length))
        first = trajectory.size() - static_cast<std::size_t>(cfg_.path_max_length);
      path.poses.reserve(trajectory.size() - first);
      for (std::size_t i = first; i < trajectory.size(); ++i) {
        geometry_msgs::PoseStamped p;
        p.header.stamp = toRos(trajectory[i].stamp_ns);
        p.header.frame_id = cfg_.map_frame;
        p.pose = glue::toPoseMsg(basePose(trajectory[i]));
        path.poses.push_back(p);
      }
    }
    path_pub_.publish(path);
    last_path_ns_ = static_cast<std::int64_t>(stamp.toNSec());
    path_dirty_ = false;
  }

  /// The sparse map points and the keyframes' (left camera) poses.
  void publishMap(const ros::Time& stamp) {
    std_msgs::Header header;
    header.stamp = stamp;
    header.frame_id = cfg_.map_frame;
    pcl::PointCloud<pcl::PointXYZ> cloud;
    geometry_msgs::PoseArray keyframes;
    keyframes.header = header;
    if (slam_) {
      for (const ss::MapPoint& p : slam_->map().points())
        if (!p.bad)
          cloud.push_back(pcl::PointXYZ(static_cast<float>(p.position.x()), static_cast<float>(p.position.y()),
                                        static_cast<float>(p.position.z())));
      for (const ss::StampedPose& k : slam_->keyframeTrajectory()) keyframes.poses.push_back(glue::toPoseMsg(k.pose));
    }
    cloud.width = static_cast<std::uint32_t>(cloud.size());
    cloud.height = 1;
    points_pub_.publish(glue::toPointCloud2(cloud, header));
    keyframes_pub_.publish(keyframes);
    last_map_ns_ = static_cast<std::int64_t>(stamp.toNSec());
    map_dirty_ = false;
  }

  void flushHeldBack() {
    if (!slam_ || last_stamp_ns_ == 0) return;
    if (path_dirty_) publishPath(toRos(last_stamp_ns_));
    if (map_dirty_) publishMap(toRos(last_stamp_ns_));
    if (dense_dirty_) publishDense(toRos(last_stamp_ns_));
  }

  /// Fuses a new keyframe into the dense map, and moves the keyframes the SLAM moved.
  void fuseKeyframe(const ss::FrameResult& r, const Input& in, const ros::Time& stamp) {
    const ros::WallTime start = ros::WallTime::now();
    cv::Mat disparity = r.disparity;
    if (disparity.empty()) {  // slam/keyframe_disparity off: the dense map makes its own
      cv::Mat left = in.left, right = in.right;
      if (left.channels() == 3) cv::cvtColor(left, left, cv::COLOR_BGR2GRAY);
      if (right.channels() == 3) cv::cvtColor(right, right, cv::COLOR_BGR2GRAY);
      disparity = ss::computeDisparity(left, right, cfg_.slam.disparity);
    }
    const ss::SlamMap& map = slam_->map();
    const auto added = dense_->addKeyframe(r.keyframe_id, map.keyframe(r.keyframe_id).T_map_cam, in.left, in.right,
                                           disparity, cfg_.slam.disparity);
    if (!added && throttle_.ready("dense"))
      ROS_ERROR("stereo_slam: keyframe %d at %.3f not in the dense map: %s", r.keyframe_id, stamp.toSec(),
                added.error().c_str());
    // Bundle adjustment moves recent keyframes by millimetres, a loop closure all of them: the
    // OctoMap is rebuilt only then.
    std::map<int, pp::Pose> poses;
    for (const ss::Keyframe& k : map.keyframes()) poses.emplace(k.id, k.T_map_cam);
    const int refused = dense_->updatePoses(poses, r.loop_closed);
    if (r.loop_closed)
      ROS_INFO("stereo_slam: %d keyframes re-fused into the dense map after the loop closure", refused);
    dense_dirty_ = true;
    std::lock_guard<std::mutex> lock(stats_mutex_);
    if (!added) ++dense_failures_;
    last_fuse_s_ = (ros::WallTime::now() - start).toSec();
    dense_keyframes_ = dense_->keyframeCount();
    dense_voxels_ = dense_->voxels().occupiedCount();
    octomap_leaves_ = dense_->octomap() ? dense_->octomap()->occupiedCount() : 0;
    dense_bytes_ = dense_->memoryBytes();
  }

  /// The fused voxels, the OctoMap's occupied leaves (points and cubes), the DEM and its hillshade;
  /// all empty without a dense map.
  void publishDense(const ros::Time& stamp) {
    std_msgs::Header header;
    header.stamp = stamp;
    header.frame_id = cfg_.map_frame;
    dm::Cloud fused, leaves;
    if (dense_) {
      fused = dense_->occupied();
      if (dense_->octomap()) leaves = dense_->octomap()->occupiedCentres();
    }
    dense_points_pub_.publish(glue::toPointCloud2(fused, header));
    octomap_points_pub_.publish(glue::toPointCloud2(leaves, header));
    if (cfg_.dense_map_markers) {
      visualization_msgs::MarkerArray markers;
      visualization_msgs::Marker clear;
      clear.action = visualization_msgs::Marker::DELETEALL;
      markers.markers.push_back(clear);
      if (!leaves.empty()) {
        visualization_msgs::Marker cubes;
        cubes.header = header;
        cubes.ns = "octomap";
        cubes.type = visualization_msgs::Marker::CUBE_LIST;
        cubes.action = visualization_msgs::Marker::ADD;
        cubes.pose.orientation.w = 1;
        cubes.scale.x = cubes.scale.y = cubes.scale.z = dense_->octomap()->options().resolution_m;
        cubes.points.reserve(leaves.size());
        cubes.colors.reserve(leaves.size());
        for (const dm::Point& p : leaves) {
          geometry_msgs::Point q;
          q.x = p.x, q.y = p.y, q.z = p.z;
          std_msgs::ColorRGBA c;
          c.r = p.r / 255.0f, c.g = p.g / 255.0f, c.b = p.b / 255.0f, c.a = 1;
          cubes.points.push_back(q);
          cubes.colors.push_back(c);
        }
        markers.markers.push_back(cubes);
      }
      octomap_markers_pub_.publish(markers);
    }
    nav_msgs::OccupancyGrid grid;
    grid.header = header;
    Image shade;
    shade.header = header;
    if (!fused.empty()) {  // the DEM of the voxels just gathered, not gathered again by DenseMap::dem()
      if (const auto dem = dm::buildDem(fused, cfg_.dense.dem)) {
        grid = demGrid(dem->max, header);
        shade = glue::toImageMsg(
            dm::hillshade(dem->max, cfg_.dense.dem.sun_azimuth_deg, cfg_.dense.dem.sun_elevation_deg), "mono8", header);
      }
    }
    dem_pub_.publish(grid);
    hillshade_pub_.publish(shade);
    last_dense_ns_ = static_cast<std::int64_t>(stamp.toNSec());
    dense_dirty_ = false;
  }

  /// The DEM as an OccupancyGrid for rviz: heights scaled to 0..100 between the lowest and the
  /// highest cell, -1 where unknown (rows flipped: the grid's row 0 is at its origin, the south).
  static nav_msgs::OccupancyGrid demGrid(const pp::Dem& dem, const std_msgs::Header& header) {
    nav_msgs::OccupancyGrid grid;
    grid.header = header;
    grid.info.map_load_time = header.stamp;
    grid.info.resolution = static_cast<float>(dem.cell_m);
    grid.info.width = static_cast<std::uint32_t>(dem.height.cols);
    grid.info.height = static_cast<std::uint32_t>(dem.height.rows);
    grid.info.origin.position.x = dem.x0_m - dem.cell_m / 2;
    grid.info.origin.position.y = dem.y_max_m - (dem.height.rows - 0.5) * dem.cell_m;
    grid.info.origin.orientation.w = 1;
    double lo = 0, hi = 0;
    cv::minMaxLoc(dem.height, &lo, &hi, nullptr, nullptr, dem.height == dem.height);
    const double span = hi > lo ? hi - lo : 1.0;
    grid.data.resize(static_cast<std::size_t>(dem.height.rows) * static_cast<std::size_t>(dem.height.cols), -1);
    for (int r = 0; r < dem.height.rows; ++r)
      for (int c = 0; c < dem.height.cols; ++c) {
        const float z = dem.height.at<float>(r, c);
        if (std::isfinite(z))
          grid.data[static_cast<std::size_t>(dem.height.rows - 1 - r) * grid.info.width + static_cast<std::size_t>(c)] =
              static_cast<std::int8_t>(std::lround(100.0 * (z - lo) / span));
      }
    return grid;
  }

  /// Forgets the map; the next pair starts a new one (with its camera_info and tf). Under slam_mutex_.
  void resetMap() {
    slam_.reset();
    dense_.reset();
    T_odom_base_.reset();
    T_map_base_previous_.reset();
    last_T_cam_base_.reset();
    T_cam_base_at_.clear();
    previous_state_ = ss::TrackingState::kNotInitialized;
    const ros::Time stamp = toRos(last_stamp_ns_);
    last_stamp_ns_ = previous_stamp_ns_ = last_path_ns_ = last_map_ns_ = last_dense_ns_ = 0;
    publishPath(stamp);  // empty: displays clear
    publishMap(stamp);
    publishDense(stamp);
    std::lock_guard<std::mutex> lock(stats_mutex_);
    ++resets_;
    dense_keyframes_ = 0;
    dense_voxels_ = octomap_leaves_ = dense_bytes_ = 0;
    last_state_ = ss::TrackingState::kNotInitialized;
    keyframes_ = map_points_ = loops_ = 0;
  }

  bool onReset(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    std::lock_guard<std::mutex> lock(slam_mutex_);
    const bool had_map = slam_ != nullptr;
    const int keyframes = had_map ? slam_->map().keyframeCount() : 0;
    resetMap();
    res.success = true;
    res.message = had_map ? "map of " + std::to_string(keyframes) + " keyframes dropped; the next pair starts a new one"
                          : "no map yet; the next pair starts one";
    ROS_INFO("stereo_slam: ~reset: %s", res.message.c_str());
    return true;
  }

  bool onSave(planetary_perception::SaveMap::Request& req, planetary_perception::SaveMap::Response& res) {
    res.success = false;
    if (req.path.empty()) {
      res.message = "no path given (a folder for the keyframe and frame trajectories and the map points)";
      return true;
    }
    std::error_code ec;
    const fs::path folder = fs::absolute(req.path, ec);
    res.path = ec ? req.path : folder.string();
    std::lock_guard<std::mutex> lock(slam_mutex_);
    if (!slam_) {
      res.message = "no map yet: no stereo pair processed since the start or the last reset";
      return true;
    }
    fs::create_directories(folder, ec);
    if (ec) {
      res.message = "cannot create the folder " + res.path + ": " + ec.message();
      return true;
    }
    const pp::Status saved = slam_->save(res.path);
    res.success = saved.ok();
    res.message =
        saved ? "saved " + std::to_string(slam_->map().keyframeCount()) + " keyframes and the map points to " + res.path
              : saved.error();
    if (res.success)
      ROS_INFO("stereo_slam: ~save: %s", res.message.c_str());
    else
      ROS_WARN("stereo_slam: ~save: %s", res.message.c_str());
    return true;
  }

  /// Why the dense map cannot answer a service now, or empty. Under slam_mutex_.
  std::string noDenseMap() const {
    if (!cfg_.dense_map) return "the dense map is disabled (dense_map/enabled: false)";
    if (!dense_ || dense_->empty()) return "nothing mapped yet: no keyframe fused since the start, a reset or a clear";
    return "";
  }

  /// An absolute path, with its parent folders made; empty and `why` set when that fails.
  static std::string prepare(const std::string& path, bool is_folder, std::string& why) {
    std::error_code ec;
    const fs::path p = fs::absolute(path, ec);
    if (ec) return why = path + ": " + ec.message(), "";
    const fs::path folder = is_folder ? p : p.parent_path();
    fs::create_directories(folder, ec);
    if (ec) return why = "cannot create the folder " + folder.string() + ": " + ec.message(), "";
    return p.string();
  }

  bool onSaveDense(planetary_perception::SaveMap::Request& req, planetary_perception::SaveMap::Response& res) {
    res.success = false;
    res.path = req.path;
    std::lock_guard<std::mutex> lock(slam_mutex_);
    if (req.path.empty())
      res.message = "no path given (.bt or .ot for the OctoMap, .pcd or .ply for the fused voxels)";
    else if (const std::string why = noDenseMap(); !why.empty())
      res.message = why;
    else if (const std::string path = prepare(req.path, false, res.message); !path.empty()) {
      res.path = path;
      const pp::Status saved = dense_->save(path);
      res.success = saved.ok();
      res.message = saved
                        ? "saved the dense map of " + std::to_string(dense_->keyframeCount()) + " keyframes to " + path
                        : saved.error();
    }
    if (res.success)
      ROS_INFO("stereo_slam: ~save_dense_map: %s", res.message.c_str());
    else
      ROS_WARN("stereo_slam: ~save_dense_map: %s", res.message.c_str());
    return true;
  }

  bool onExportDem(planetary_perception::ExportDem::Request& req, planetary_perception::ExportDem::Response& res) {
    res.success = false;
    std::lock_guard<std::mutex> lock(slam_mutex_);
    const double azimuth = req.sun_elevation_deg == 0 ? cfg_.dense.dem.sun_azimuth_deg : req.sun_azimuth_deg;
    const double elevation = req.sun_elevation_deg == 0 ? cfg_.dense.dem.sun_elevation_deg : req.sun_elevation_deg;
    if (req.directory.empty())
      res.message = "no directory given";
    else if (!(req.resolution_m >= 0) || !std::isfinite(req.resolution_m))
      res.message =
          "resolution_m must be 0 (the configured " + std::to_string(cfg_.dense.dem.resolution_m) + " m) or positive";
    else if (!(elevation > 0 && elevation <= 90) || !std::isfinite(azimuth))
      res.message = "sun_elevation_deg must be in (0, 90] (0: the configured one) and sun_azimuth_deg finite";
    else if (const std::string why = noDenseMap(); !why.empty())
      res.message = why;
    else if (const std::string folder = prepare(req.directory, true, res.message); !folder.empty()) {
      const auto dem = dense_->dem(req.resolution_m);
      const auto files =
          dem ? dm::writeDem(*dem, folder, azimuth, elevation) : pp::Result<dm::DemFiles>::failure(dem.error());
      res.success = files.ok();
      if (files) {
        res.dem_path = files->dem_path;
        res.hillshade_path = files->hillshade_path;
        res.cells_with_data = static_cast<std::uint32_t>(dem->cellsWithData());
        res.message = "DEM of " + std::to_string(dem->max.height.cols) + "x" + std::to_string(dem->max.height.rows) +
                      " cells of " + std::to_string(dem->max.cell_m) + " m (" + std::to_string(res.cells_with_data) +
                      " with data) in " + folder;
      } else {
        res.message = files.error();
      }
    }
    if (res.success)
      ROS_INFO("stereo_slam: ~export_dem: %s", res.message.c_str());
    else
      ROS_WARN("stereo_slam: ~export_dem: %s", res.message.c_str());
    return true;
  }

  bool onClearDense(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    std::lock_guard<std::mutex> lock(slam_mutex_);
    if (!cfg_.dense_map) {
      res.success = false;
      res.message = noDenseMap();
      return true;
    }
    const int keyframes = dense_ ? dense_->keyframeCount() : 0;
    if (dense_) dense_->clear();
    publishDense(toRos(last_stamp_ns_));
    res.success = true;
    res.message = "dense map of " + std::to_string(keyframes) +
                  " keyframes cleared; the SLAM map is kept and the next keyframes fill it again";
    ROS_INFO("stereo_slam: ~clear_dense_map: %s", res.message.c_str());
    std::lock_guard<std::mutex> stats(stats_mutex_);
    dense_keyframes_ = 0;
    dense_voxels_ = octomap_leaves_ = dense_bytes_ = 0;
    return true;
  }

  /// The warning when left images arrive without pairs, or empty. Under stats_mutex_.
  std::string unsyncedMessage() const {
    if (unpaired_left_ == 0 || (ros::WallTime::now() - first_unpaired_).toSec() < cfg_.unsynced_warning_s) return "";
    return std::to_string(unpaired_left_) + " images on " + left_.getTopic() + " in " +
           std::to_string(static_cast<int>((ros::WallTime::now() - first_unpaired_).toSec())) +
           " s without a synchronised pair: the stamps of the left and right images (" + right_.getTopic() +
           ") and their camera_info must " +
           (cfg_.sync == "exact" ? "be equal (sync: exact)" : "lie within max_interval_s (sync: approximate)");
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
    std::size_t queued;
    long dropped;
    {
      std::lock_guard<std::mutex> lock(queue_mutex_);
      queued = queue_.size();
      dropped = dropped_;
    }
    std::lock_guard<std::mutex> lock(stats_mutex_);
    const std::string unsynced = unsyncedMessage();
    const char* state = ss::toString(last_state_);
    if (!unsynced.empty())
      stat.summary(DiagnosticStatus::WARN, unsynced);
    else if (activity_.inputs() == 0)
      stat.summary(DiagnosticStatus::WARN,
                   "no synchronised stereo pair received yet on " + left_.getTopic() + " and " + right_.getTopic());
    else if (!last_pair_ok_)
      stat.summary(DiagnosticStatus::WARN, "last pair dropped: " + last_problem_);
    else if (last_state_ != ss::TrackingState::kTracking)
      stat.summary(DiagnosticStatus::WARN,
                   std::string(state) + (last_result_.message.empty() ? "" : ": ") + last_result_.message);
    else if (queued > kQueueWarning)
      stat.summary(DiagnosticStatus::WARN, "falling behind: " + std::to_string(queued) + " pairs queued");
    else
      stat.summary(DiagnosticStatus::OK, "tracking " + std::to_string(last_result_.tracked) + " map points");
    stat.add("tracking state", state);
    activity_.addTo(stat);  // inputs: synchronised pairs
    stat.add("inliers (tracked map points)", last_result_.tracked);
    stat.add("features (left)", last_result_.features);
    stat.add("stereo matches", last_result_.stereo_matches);
    stat.add("time per frame [s]", last_result_.seconds);
    stat.add("time per frame, node [s]", last_node_s_);
    stat.add("mean time per frame [s]", processed_ > 0 ? total_slam_s_ / static_cast<double>(processed_) : 0.0);
    stat.add("keyframes", keyframes_);
    stat.add("map points", map_points_);
    stat.add("loops closed", loops_);
    stat.add("left images received", left_images_);
    stat.add("pairs received", activity_.inputs());
    stat.add("pairs processed", processed_);
    stat.add("dropped frames", dropped);
    stat.add("queue length", queued);
    stat.add("bad input", bad_input_);
    stat.add("skipped (tf, stamps)", skipped_);
    stat.add("resets", resets_);
    stat.add("last problem", last_problem_);
    stat.add("deterministic", cfg_.deterministic);
    if (cfg_.dense_map) {
      stat.add("dense map keyframes", dense_keyframes_);
      stat.add("dense map voxels", dense_voxels_);
      stat.add("octomap occupied leaves", octomap_leaves_);
      stat.add("dense map memory [MB]", 1e-6 * static_cast<double>(dense_bytes_));
      stat.add("dense fusion time, last keyframe [s]", last_fuse_s_);
      stat.add("keyframes not fused", dense_failures_);
    }
  }

  ros::NodeHandle nh_;
  ss::StereoSlamNodeConfig cfg_;
  image_transport::ImageTransport it_;
  image_transport::SubscriberFilter left_, right_;
  message_filters::Subscriber<CameraInfo> left_info_, right_info_;
  std::unique_ptr<message_filters::Synchronizer<Exact>> exact_;
  // The spinner's thread only (synchroniser and subscriber callbacks).
  ros::Time last_synced_;
  struct Rescued {
    ros::Time stamp;
    Pair pair;
  };
  std::optional<Rescued> rescued_;
  std::unique_ptr<message_filters::Synchronizer<Approx>> approx_;
  ros::Publisher odometry_pub_, path_pub_, points_pub_, keyframes_pub_;
  ros::Publisher dense_points_pub_, octomap_points_pub_, octomap_markers_pub_, dem_pub_, hillshade_pub_;
  ros::ServiceServer reset_service_, save_service_, save_dense_service_, export_dem_service_, clear_dense_service_;
  tf2_ros::Buffer tf_;
  glue::ReplayTfListener listener_;  // a replayed bag's first transforms survive the jump back
  tf2_ros::TransformBroadcaster broadcaster_;
  diagnostic_updater::Updater diagnostics_;
  ros::WallTimer diagnostics_timer_;
  Throttle throttle_;

  // The queue between the callback and the worker.
  std::mutex queue_mutex_;
  std::condition_variable queue_cv_;
  std::deque<Pair> queue_;
  long dropped_ = 0;
  bool stopping_ = false;
  std::thread worker_;

  // The SLAM and what the worker keeps between pairs (services lock it too).
  std::mutex slam_mutex_;
  std::unique_ptr<ss::StereoSlam> slam_;
  std::unique_ptr<dm::DenseMap> dense_;  ///< with the SLAM's map, when dense_map/enabled
  std::int64_t last_dense_ns_ = 0;
  bool dense_dirty_ = false;
  std::int64_t last_stamp_ns_ = 0, previous_stamp_ns_ = 0, last_path_ns_ = 0, last_map_ns_ = 0;
  ss::TrackingState previous_state_ = ss::TrackingState::kNotInitialized;
  std::optional<pp::Pose> T_odom_base_, T_map_base_previous_, last_T_cam_base_;
  std::map<std::int64_t, pp::Pose> T_cam_base_at_;  ///< per tracked stamp, for ~path
  bool path_dirty_ = false, map_dirty_ = false;
  mutable std::optional<ss::StereoRectifier> rectifier_;  // input raw: of the last calibration (worker thread)
  mutable pp::CameraInfo rectifier_info_[2];

  // For diagnostics.
  std::mutex stats_mutex_;
  long left_images_ = 0, unpaired_left_ = 0, processed_ = 0, bad_input_ = 0, skipped_ = 0, resets_ = 0;
  ros::WallTime first_unpaired_;
  bool last_pair_ok_ = true;
  std::string last_problem_;
  ss::TrackingState last_state_ = ss::TrackingState::kNotInitialized;
  ss::FrameResult last_result_;
  double last_node_s_ = 0, total_slam_s_ = 0;
  glue::Activity activity_;
  int keyframes_ = 0, map_points_ = 0, loops_ = 0;
  int dense_keyframes_ = 0;
  long dense_failures_ = 0;
  std::size_t dense_voxels_ = 0, octomap_leaves_ = 0, dense_bytes_ = 0;
  double last_fuse_s_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "stereo_slam");
  return pp::glue::runNode([] {
    StereoSlamNode node(ros::NodeHandle(), ros::NodeHandle("~"));
    ros::spin();
  });
}

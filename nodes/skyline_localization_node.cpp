// skyline_localization: global position and heading of a camera on a digital elevation model from
// the skyline of its image (the skyline-localization paper; library
// planetary_perception_skyline_localization). Subscribes `image`, `sky_mask` and `camera_info` in
// approximate sync; publishes ~fix (always), ~pose (accepted fixes), ~score_map, ~overlay and
// ~skyline; service ~localize. The camera's pitch and roll come from tf (gravity_frame -> the
// image's frame) or from parameters; the heading and position come from the match on the database's
// grid, refined beyond it (refine/levels) on panoramas rendered from the DEM on the fly.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>

#include <diagnostic_updater/diagnostic_updater.h>
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <image_transport/image_transport.h>
#include <image_transport/subscriber_filter.h>
#include <message_filters/subscriber.h>
#include <message_filters/sync_policies/approximate_time.h>
#include <message_filters/synchronizer.h>
#include <nav_msgs/OccupancyGrid.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/image_encodings.h>
#include <tf2_ros/transform_listener.h>

#include "planetary_perception/LocalizeSkyline.h"
#include "planetary_perception/SkylineFix.h"
#include "planetary_perception/ros/activity.h"
#include "planetary_perception/ros/conversions.h"
#include "planetary_perception/ros/param_loader.h"
#include "planetary_perception/ros/tf_lookup.h"
#include "planetary_perception/skyline_localization/skyline_localization_config.h"

namespace pp = planetary_perception;
namespace sky = planetary_perception::skyline;
namespace glue = planetary_perception::glue;
namespace enc = sensor_msgs::image_encodings;
using FixMsg = planetary_perception::SkylineFix;
using sensor_msgs::CameraInfo;
using sensor_msgs::CameraInfoConstPtr;
using sensor_msgs::Image;
using sensor_msgs::ImageConstPtr;

namespace {

constexpr double kDeg = M_PI / 180.0;
/// Variance of what a skyline fix does not measure (z, roll, pitch) [m^2, rad^2].
constexpr double kUnknownVariance = 1e6;

/// The camera position (terrain plus camera height) and heading as a yaw about +z, with the
/// fix's x, y, heading covariance in ROS order and a large variance on what it does not measure.
geometry_msgs::PoseWithCovariance poseMsg(const sky::SkylineFix& fix, double camera_height_m) {
  glue::PoseWithCovariance p;
  p.pose = pp::makePose(Eigen::AngleAxisd(fix.heading_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix(),
                        Eigen::Vector3d(fix.position.x(), fix.position.y(), fix.ground_z_m + camera_height_m));
  p.covariance.setZero();
  const int ros_index[3] = {0, 1, 5};  // x, y, yaw
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) p.covariance(ros_index[i], ros_index[j]) = fix.covariance(i, j);
  for (const int k : {2, 3, 4}) p.covariance(k, k) = kUnknownVariance;
  return glue::toPoseWithCovarianceMsg(p);
}

/// The score map as an occupancy grid: 100 P (clamped to 0..100), -1 where no candidate is valid.
nav_msgs::OccupancyGrid scoreGrid(const sky::SkylineFix& fix, const sky::CandidateGrid& grid,
                                  const std_msgs::Header& header) {
  nav_msgs::OccupancyGrid g;
  g.header = header;
  g.info.map_load_time = header.stamp;
  g.info.resolution = static_cast<float>(grid.spacing_m);
  g.info.width = static_cast<std::uint32_t>(fix.score_map.cols);
  g.info.height = static_cast<std::uint32_t>(fix.score_map.rows);
  const Eigen::Vector2d south_west = grid.position(0);  // the centre of the south-west cell
  g.info.origin.position.x = south_west.x() - 0.5 * grid.spacing_m;
  g.info.origin.position.y = south_west.y() - 0.5 * grid.spacing_m;
  g.info.origin.orientation.w = 1.0;
  g.data.reserve(fix.score_map.total());
  for (int r = 0; r < fix.score_map.rows; ++r)  // row 0 at the south in both
    for (int c = 0; c < fix.score_map.cols; ++c) {
      const float p = fix.score_map.at<float>(r, c);
      g.data.push_back(std::isfinite(p) ? static_cast<std::int8_t>(std::lround(std::clamp(100.0 * p, 0.0, 100.0)))
                                        : std::int8_t{-1});
    }
  return g;
}

/// One image with its sky mask and calibration.
struct Input {
  ImageConstPtr image, mask;
  CameraInfoConstPtr info;
};

/// Pitch and roll given with a ~localize request [rad].
struct RequestOrientation {
  double pitch_rad = 0, roll_rad = 0;
};

class SkylineLocalizationNode {
 public:
  SkylineLocalizationNode(ros::NodeHandle nh, ros::NodeHandle pnh) : it_(nh), listener_(tf_) {
    cfg_ = glue::loadConfig<sky::SkylineLocalizationConfig>(pnh);
    const auto param = [&pnh](const std::string& key) { return "parameter '" + pnh.resolveName(key) + "': "; };
    auto dem = sky::loadDem(cfg_.dem, cfg_.dem_options);
    if (!dem) throw pp::ConfigError(param("dem") + dem.error());
    dem_ = std::move(dem.value());
    loadOrBuildDatabase(param("database"));
    matcher_ = std::make_unique<sky::SkylineMatcher>(db_, cfg_.matching);

    fix_pub_ = pnh.advertise<FixMsg>("fix", 1, true);
    pose_pub_ = pnh.advertise<geometry_msgs::PoseWithCovarianceStamped>("pose", 1, true);
    score_map_pub_ = pnh.advertise<nav_msgs::OccupancyGrid>("score_map", 1, true);
    image_transport::ImageTransport pit(pnh);
    overlay_pub_ = pit.advertise("overlay", 1);
    skyline_pub_ = pit.advertise("skyline", 1);
    service_ = pnh.advertiseService("localize", &SkylineLocalizationNode::onService, this);
    subscribe(nh);
    diagnostics_.setHardwareID(cfg_.dem);
    diagnostics_.add("skyline localization", this, &SkylineLocalizationNode::diagnose);
    diagnostics_timer_ = nh.createTimer(ros::Duration(1.0), [this](const ros::TimerEvent&) {
      diagnostics_.update();
      std::lock_guard<std::mutex> lock(mutex_);
      if (unsynced_images_ > cfg_.queue_size)
        ROS_WARN_THROTTLE(10.0, "skyline_localization: %s", unsyncedMessage().c_str());
    });
    const std::string orientation = cfg_.orientation_source == "tf"
                                        ? "tf " + cfg_.gravity_frame + " -> the image's frame"
                                        : "the camera_pitch_deg and camera_roll_deg parameters";
    const std::string refinement = cfg_.refine.levels > 0
                                       ? cfg_.refine.method + " refinement, " + std::to_string(cfg_.refine.levels) +
                                             " levels about " + std::to_string(cfg_.refine.candidates) + " candidate(s)"
                                       : "no refinement";
    ROS_INFO(
        "skyline_localization: DEM %s (%dx%d at %g m), database %s (%d candidates, %d valid), sky from %s (%s), "
        "orientation from %s, %s",
        cfg_.dem.c_str(), dem_.cols(), dem_.rows(), dem_.cell_m, cfg_.database.c_str(), db_.grid.size(),
        static_cast<int>(std::count(db_.valid.begin(), db_.valid.end(), 1)), mask_sub_.getTopic().c_str(),
        cfg_.mask_type.c_str(), orientation.c_str(), refinement.c_str());
  }

 private:
  using Approx3 = message_filters::sync_policies::ApproximateTime<Image, Image, CameraInfo>;

  /// Loads the database, or builds and saves it when it is missing (and allowed to); a database
  /// made for another DEM, grid or render options stops the node.
  void loadOrBuildDatabase(const std::string& param) {
    const std::string& file = cfg_.database;
    if (!std::filesystem::exists(file)) {
      if (!cfg_.build_database_if_missing)
        throw pp::ConfigError(param + file +
                              " does not exist (build_database_if_missing is false: build it with "
                              "skyline_database_build)");
      if (const std::string why = cfg_.grid.problem(); !why.empty())
        throw pp::ConfigError(param + "cannot build " + file + ": grid: " + why);
      ROS_WARN(
          "skyline_localization: %s does not exist: building it from %s, %d candidates (%d x %d, %g m apart), "
          "%d azimuths each; this can take a while",
          file.c_str(), cfg_.dem.c_str(), cfg_.grid.size(), cfg_.grid.cols(), cfg_.grid.rows(), cfg_.grid.spacing_m,
          cfg_.render.bins());
      sky::BuildOptions options;
      options.progress = false;
      const ros::WallTime start = ros::WallTime::now();
      auto built = sky::buildDatabase(dem_, cfg_.grid, cfg_.render, options);
      if (!built) throw pp::ConfigError(param + "cannot build " + file + ": " + built.error());
      db_ = std::move(built.value());
      const auto saved = sky::saveDatabase(db_, file);
      if (saved)
        ROS_INFO("skyline_localization: built %s in %.1f s", file.c_str(), (ros::WallTime::now() - start).toSec());
      else
        ROS_WARN("skyline_localization: built the database but cannot save it (it will be built again next time): %s",
                 saved.error().c_str());
    } else {
      auto loaded = sky::loadDatabase(file);
      if (!loaded) throw pp::ConfigError(param + loaded.error());
      db_ = std::move(loaded.value());
    }
    if (const std::string why = sky::mismatch(db_, dem_, cfg_.render, &cfg_.grid); !why.empty())
      throw pp::ConfigError(param + file + " was not made for this DEM, grid and render options (" + why +
                            "): delete it (it is rebuilt when build_database_if_missing is true) or rebuild it with "
                            "skyline_database_build");
  }

  void subscribe(ros::NodeHandle& nh) {
    const int q = cfg_.queue_size;
    if (cfg_.orientation_source == "imu")
      imu_sub_ = nh.subscribe<sensor_msgs::Imu>("imu", 10, [this](const sensor_msgs::ImuConstPtr& m) {
        std::lock_guard<std::mutex> lock(mutex_);
        imu_ = m;
      });
    image_sub_.subscribe(it_, "image", q);
    mask_sub_.subscribe(it_, "sky_mask", q);
    info_sub_.subscribe(nh, "camera_info", q);
    // Every image is counted (images that never make a set mean stamps that do not match); recent
    // masks and the latest camera_info are kept for ~localize requests that bring their own image.
    image_sub_.registerCallback(boost::function<void(const ImageConstPtr&)>([this](const ImageConstPtr&) {
      activity_.input();
      std::lock_guard<std::mutex> lock(mutex_);
      ++unsynced_images_;
    }));
    mask_sub_.registerCallback(boost::function<void(const ImageConstPtr&)>([this](const ImageConstPtr& m) {
      std::lock_guard<std::mutex> lock(mutex_);
      recent_masks_.push_back(m);
      while (static_cast<int>(recent_masks_.size()) > cfg_.queue_size) recent_masks_.pop_front();
    }));
    info_sub_.registerCallback(boost::function<void(const CameraInfoConstPtr&)>([this](const CameraInfoConstPtr& i) {
      std::lock_guard<std::mutex> lock(mutex_);
      latest_info_ = i;
    }));
    sync_ = std::make_unique<message_filters::Synchronizer<Approx3>>(Approx3(q), image_sub_, mask_sub_, info_sub_);
    sync_->setMaxIntervalDuration(ros::Duration(cfg_.max_interval_s));
    sync_->registerCallback(&SkylineLocalizationNode::onSynced, this);
  }

  void onSynced(const ImageConstPtr& image, const ImageConstPtr& mask, const CameraInfoConstPtr& info) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      latest_ = {image, mask, info};
      ++sets_received_;
      unsynced_images_ = 0;
    }
    if (!cfg_.localize_every_image) return;
    const ros::Time stamp = image->header.stamp;
    if (!last_localized_.isZero() && (stamp - last_localized_).toSec() < cfg_.min_period_s) return;
    if (localize({image, mask, info}, std::nullopt)) last_localized_ = stamp;
  }

  /// ~localize: the latest synchronised set, or the request's image with the kept sky mask of its
  /// stamp (within max_interval_s) and the latest camera_info.
  bool onService(planetary_perception::LocalizeSkyline::Request& req,
                 planetary_perception::LocalizeSkyline::Response& res) {
    const auto refuse = [&res](const std::string& why) {
      res.success = false;
      res.message = why;
      res.fix.accepted = false;
      res.fix.message = why;
      return true;
    };
    Input in;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (req.image.height == 0) {
        in = latest_;
        if (!in.image)
          return refuse("no synchronised image, sky mask and camera_info received yet on " + image_sub_.getTopic() +
                        ", " + mask_sub_.getTopic() + " and " + info_sub_.getTopic());
      } else {
        auto image = boost::make_shared<Image>(req.image);
        if (!latest_info_) return refuse("no camera_info received yet on " + info_sub_.getTopic());
        in.info = latest_info_;
        if (image->header.frame_id.empty()) image->header.frame_id = in.info->header.frame_id;
        for (const auto& m : recent_masks_)
          if (std::abs((m->header.stamp - image->header.stamp).toSec()) <= cfg_.max_interval_s) in.mask = m;
        if (!in.mask) {
          char why[256];
          std::snprintf(why, sizeof why,
                        "no sky mask on %s within max_interval_s (%g s) of the request image's stamp %.3f",
                        mask_sub_.getTopic().c_str(), cfg_.max_interval_s, image->header.stamp.toSec());
          return refuse(std::string(why) +
                        (recent_masks_.empty() ? " (none received yet)"
                                               : " (the latest is at " +
                                                     std::to_string(recent_masks_.back()->header.stamp.toSec()) + ")"));
        }
        in.image = image;
      }
    }
    const auto fix = localize(in, RequestOrientation{req.camera_pitch_rad, req.camera_roll_rad});
    if (!fix) return refuse("internal: no fix");  // localize() with a request orientation always gives one
    res.fix = *fix;
    res.success = fix->accepted;
    res.message = fix->message;
    return true;
  }

  /// The levelled orientation of the optical frame: from tf or the parameters; with a request,
  /// its pitch and roll replace the parameters and stand in for a failed tf lookup.
  pp::Result<Eigen::Matrix3d> orientation(const std_msgs::Header& header,
                                          const std::optional<RequestOrientation>& request, std::string* note) {
    using R = pp::Result<Eigen::Matrix3d>;
    if (cfg_.orientation_source == "parameters")
      return R::success(request ? sky::levelledFromOptical(request->pitch_rad, request->roll_rad)
                                : sky::levelledFromOptical(cfg_.camera_pitch_deg * kDeg, cfg_.camera_roll_deg * kDeg));
    if (cfg_.orientation_source == "imu") {
      const auto R_world_optical = imuOrientation(header);
      if (R_world_optical) return R::success(sky::levelledFromOptical(*R_world_optical));
      if (!request) return R::failure(R_world_optical.error());
      *note = "; no IMU orientation, used the request's pitch and roll (" + R_world_optical.error() + ")";
      return R::success(sky::levelledFromOptical(request->pitch_rad, request->roll_rad));
    }
    const auto T =
        glue::lookupTransform(tf_, cfg_.gravity_frame, header.frame_id, header.stamp, ros::Duration(cfg_.tf_timeout_s));
    if (T) return R::success(sky::levelledFromOptical(Eigen::Matrix3d(T->linear())));
    if (!request) return R::failure(T.error());
    *note = "; tf failed, used the request's pitch and roll (" + T.error() + ")";
    return R::success(sky::levelledFromOptical(request->pitch_rad, request->roll_rad));
  }

  /// The optical frame's orientation in the IMU's gravity-aligned frame: the newest IMU
  /// orientation (within imu_max_age_s of the image) times the camera's mounting from tf.
  pp::Result<Eigen::Matrix3d> imuOrientation(const std_msgs::Header& header) {
    using R = pp::Result<Eigen::Matrix3d>;
    sensor_msgs::ImuConstPtr imu;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      imu = imu_;
    }
    if (!imu) return R::failure("no message on " + imu_sub_.getTopic() + " yet");
    if (imu->orientation_covariance[0] < 0) return R::failure(imu_sub_.getTopic() + " carries no orientation");
    if (std::abs((imu->header.stamp - header.stamp).toSec()) > cfg_.imu_max_age_s)
      return R::failure("the newest orientation on " + imu_sub_.getTopic() + " is " +
                        std::to_string(std::abs((imu->header.stamp - header.stamp).toSec())) +
                        " s from the image (imu_max_age_s " + std::to_string(cfg_.imu_max_age_s) + ")");
    const auto mount = glue::lookupTransform(tf_, imu->header.frame_id, header.frame_id, ros::Time(0),
                                             ros::Duration(cfg_.tf_timeout_s));
    if (!mount) return R::failure("no mounting of the camera on the IMU: " + mount.error());
    const Eigen::Quaterniond q(imu->orientation.w, imu->orientation.x, imu->orientation.y, imu->orientation.z);
    if (std::abs(q.norm() - 1.0) > 1e-3)
      return R::failure(imu_sub_.getTopic() + ": orientation is not a unit quaternion");
    return R::success(q.normalized().toRotationMatrix() * mount->linear());
  }

  /// Converts, delineates, matches and publishes. Empty only when tf gives no orientation for a
  /// topic image (skipped); else the fix message, published, saying what happened.
  std::optional<FixMsg> localize(const Input& in, const std::optional<RequestOrientation>& request) {
    const ros::WallTime start = ros::WallTime::now();
    const std_msgs::Header& header = in.image->header;
    FixMsg msg;
    msg.header.stamp = header.stamp;
    msg.header.frame_id = cfg_.dem_frame;
    msg.pose.pose.orientation.w = 1.0;
    const auto finish = [&](const std::string& message, bool accepted, double ambiguity) {
      msg.message = message;
      msg.processing_time_s = (ros::WallTime::now() - start).toSec();
      fix_pub_.publish(msg);
      std::lock_guard<std::mutex> lock(mutex_);
      ++localizations_;
      accepted_ += accepted ? 1 : 0;
      last_accepted_ = accepted, last_message_ = message, last_ambiguity_ = ambiguity;
      last_processing_s_ = msg.processing_time_s;
      activity_.processed(msg.processing_time_s, accepted);
      return msg;
    };
    const auto bad_input = [&](const std::string& why) {
      ROS_ERROR_THROTTLE(5.0, "skyline_localization: dropping the image on %s (stamp %.3f): %s",
                         image_sub_.getTopic().c_str(), header.stamp.toSec(), why.c_str());
      return finish(why, false, 1.0);
    };

    auto image = glue::toMono8OrBgr8(*in.image);
    if (!image) return bad_input("image on " + image_sub_.getTopic() + ": " + image.error());
    auto mask_image = glue::toCvImage(*in.mask, enc::MONO8);
    if (!mask_image) return bad_input("sky mask on " + mask_sub_.getTopic() + ": " + mask_image.error());
    auto camera = pp::PinholeCamera::fromCameraInfo(glue::toCameraInfo(*in.info));
    if (!camera) return bad_input("camera_info on " + info_sub_.getTopic() + ": " + camera.error());
    if (cfg_.orientation_source == "tf" && header.frame_id.empty() && !request)
      return bad_input("the image on " + image_sub_.getTopic() + " has no frame_id (orientation_source tf)");

    std::string note;
    const auto R_levelled_optical = orientation(header, request, &note);
    if (!R_levelled_optical) {
      ROS_WARN_THROTTLE(5.0, "skyline_localization: skipping the image at %.3f: no orientation from tf %s -> %s: %s",
                        header.stamp.toSec(), cfg_.gravity_frame.c_str(), header.frame_id.c_str(),
                        R_levelled_optical.error().c_str());
      return std::nullopt;
    }

    const cv::Mat sky_mask = sky::skyMask(*mask_image, cfg_.mask_type == "labels" ? cfg_.sky_label : -1);
    // No sky, no skyline: an upstream fault (a failed segmentation, the wrong mask_type or sky_label).
    if (cv::countNonZero(sky_mask) == 0)
      return bad_input(
          "the sky mask on " + mask_sub_.getTopic() + " has no sky pixel" +
          (cfg_.mask_type == "labels" ? " (none equals sky_label " + std::to_string(cfg_.sky_label) + ")" : ""));
    const auto skyline = sky::delineate(*image, sky_mask, *camera, *R_levelled_optical, cfg_.delineation);
    if (!skyline)  // a mask or camera_info of another size than the image, named with both sizes
      return bad_input("the image on " + image_sub_.getTopic() + ", its sky mask on " + mask_sub_.getTopic() +
                       " and camera_info on " + info_sub_.getTopic() + " do not fit: " + skyline.error());
    if (skyline_pub_.getNumSubscribers() > 0)
      skyline_pub_.publish(glue::toImageMsg(sky::drawSkyline(*image, *skyline), enc::BGR8, header));

    // The grid's fix, then refined beyond the grid (panoramas rendered on the fly about the best
    // candidates: the bulk of the processing time).
    sky::SkylineFix fix = matcher_->match(*skyline);
    if (cfg_.refine.levels > 0 && fix.valid) {
      const ros::WallTime refine_start = ros::WallTime::now();
      fix = sky::refineFix(fix, *skyline, db_, dem_, cfg_.matching, cfg_.refine);
      const double refine_s = (ros::WallTime::now() - refine_start).toSec();
      std::lock_guard<std::mutex> lock(mutex_);
      last_refine_s_ = refine_s;
    }
    msg.candidates = static_cast<std::uint32_t>(std::max(fix.candidates, 0));
    msg.skyline_points = static_cast<std::uint32_t>(std::max(fix.points, 0));
    msg.accepted = fix.accepted;
    if (!fix.score_map.empty()) score_map_pub_.publish(scoreGrid(fix, db_.grid, msg.header));
    if (!fix.valid) {
      char columns[160];
      std::snprintf(columns, sizeof columns,
                    " (skyline: %zu columns, %d all sky, %d all terrain, %d removed by DBSCAN)", skyline->points.size(),
                    skyline->columns_all_sky, skyline->columns_all_terrain, skyline->removed_by_dbscan);
      return finish("no fix: " + fix.message + columns + note, false, 1.0);
    }

    msg.pose = poseMsg(fix, db_.render.camera_height_m);
    msg.heading_rad = fix.heading_rad;
    msg.score = fix.rmse_rad;
    msg.second_score = fix.runner_up_rmse_rad;
    msg.ambiguity = fix.ambiguity;
    msg.skyline_range_m = fix.median_range_m;
    if (overlay_pub_.getNumSubscribers() > 0)
      overlay_pub_.publish(glue::toImageMsg(sky::drawMatch(db_, fix, *skyline), enc::BGR8, header));
    char best[160];
    std::snprintf(best, sizeof best, "(%.1f, %.1f) m, heading %.2f deg, %d skyline points, %d good candidates",
                  fix.position.x(), fix.position.y(), fix.heading_rad / kDeg, fix.points, fix.good_candidates);
    const std::string message =
        (fix.accepted ? "accepted: " + std::string(best) + "; " + fix.message : fix.message + "; best " + best) + note;
    if (fix.accepted) {
      geometry_msgs::PoseWithCovarianceStamped pose;
      pose.header = msg.header;
      pose.pose = msg.pose;
      pose_pub_.publish(pose);
    }
    return finish(message, fix.accepted, fix.ambiguity);
  }

  std::string unsyncedMessage() const {
    return std::to_string(unsynced_images_) + " images on " + image_sub_.getTopic() +
           " since the last synchronised set: the stamps of the image, its sky mask on " + mask_sub_.getTopic() +
           " and camera_info on " + info_sub_.getTopic() + " must lie within max_interval_s";
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (unsynced_images_ > cfg_.queue_size)
      stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, unsyncedMessage());
    else if (localizations_ == 0)
      stat.summary(
          diagnostic_msgs::DiagnosticStatus::WARN,
          sets_received_ == 0 ? "no synchronised image, sky mask and camera_info received yet" : "no localization yet");
    else
      stat.summary(last_accepted_ ? diagnostic_msgs::DiagnosticStatus::OK : diagnostic_msgs::DiagnosticStatus::WARN,
                   last_message_);
    stat.add("state", sets_received_ == 0   ? "waiting for an image, sky mask and camera_info"
                      : localizations_ == 0 ? "no localization yet"
                      : last_accepted_      ? "fix accepted"
                                            : "last fix rejected");
    activity_.addTo(stat);  // succeeded: accepted fixes
    stat.add("images received", activity_.inputs());
    stat.add("synchronised sets", sets_received_);
    stat.add("localizations", localizations_);
    stat.add("accepted", accepted_);
    stat.add("last fix accepted", last_accepted_);
    stat.add("last ambiguity", last_ambiguity_);
    stat.add("last processing time [s]", last_processing_s_);  // refinement included
    stat.add("last refinement time [s]", last_refine_s_);
    stat.add("refinement levels", cfg_.refine.levels);
    stat.add("candidates", db_.grid.size());
    stat.add("database", cfg_.database);
  }

  sky::SkylineLocalizationConfig cfg_;
  sky::Dem dem_;
  sky::SkylineDatabase db_;                       // the matcher keeps a reference: never moved after
  std::unique_ptr<sky::SkylineMatcher> matcher_;  // it is made
  image_transport::ImageTransport it_;
  image_transport::SubscriberFilter image_sub_, mask_sub_;
  ros::Subscriber imu_sub_;
  sensor_msgs::ImuConstPtr imu_;  // newest, under mutex_
  message_filters::Subscriber<CameraInfo> info_sub_;
  std::unique_ptr<message_filters::Synchronizer<Approx3>> sync_;
  ros::Publisher fix_pub_, pose_pub_, score_map_pub_;
  image_transport::Publisher overlay_pub_, skyline_pub_;
  ros::ServiceServer service_;
  tf2_ros::Buffer tf_;
  tf2_ros::TransformListener listener_;
  diagnostic_updater::Updater diagnostics_;
  ros::Timer diagnostics_timer_;

  std::mutex mutex_;
  Input latest_;
  std::deque<ImageConstPtr> recent_masks_;
  CameraInfoConstPtr latest_info_;
  ros::Time last_localized_;
  bool last_accepted_ = false;
  std::string last_message_;
  double last_ambiguity_ = 1.0, last_processing_s_ = 0.0, last_refine_s_ = 0.0;
  long sets_received_ = 0, unsynced_images_ = 0, localizations_ = 0, accepted_ = 0;
  glue::Activity activity_;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "skyline_localization");
  return pp::glue::runNode([] {
    SkylineLocalizationNode node(ros::NodeHandle(), ros::NodeHandle("~"));
    ros::spin();
  });
}

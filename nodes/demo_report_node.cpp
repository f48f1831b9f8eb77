// demo_report: waits for what the suite publishes and prints it for `make demo`, then exits.
// Its last line is "demo: OK" when everything it was told to expect arrived, else "demo: FAILED".
// Each node adds its results here.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <vector>

#include <actionlib/client/simple_action_client.h>
#include <geometry_msgs/PoseStamped.h>
#include <nav_msgs/Odometry.h>
#include <pcl_conversions/pcl_conversions.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <ros/service.h>
#include <ros/topic.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>
#include <tf2_ros/transform_listener.h>

#include "planetary_perception/ExportDem.h"
#include "planetary_perception/SaveMap.h"
#include "planetary_perception/ServoToTargetAction.h"
#include "planetary_perception/SkylineFix.h"
#include "planetary_perception/TubeLocalization.h"
#include "planetary_perception/common/demo_report_config.h"
#include "planetary_perception/common/frames.h"
#include "planetary_perception/common/se3.h"
#include "planetary_perception/ros/conversions.h"
#include "planetary_perception/ros/param_loader.h"
#include "planetary_perception/ros/tf_lookup.h"
#include "planetary_perception/toolpoint_servoing/servo_geometry.h"

namespace pp = planetary_perception;

namespace {

// Rounding noise would print as "-0.0".
Eigen::Vector3d tidy(const Eigen::Vector3d& v) {
  return v.unaryExpr([](double x) { return std::abs(x) < 1e-9 ? 0.0 : x; });
}

/// Sends one ServoToTarget goal and prints its result beside the truth; false when it failed.
bool reportServo(const pp::DemoReportConfig::ServoGoal& cfg, ros::NodeHandle& nh, const tf2_ros::Buffer& buffer,
                 double timeout_s) {
  using Client = actionlib::SimpleActionClient<planetary_perception::ServoToTargetAction>;
  const std::string name = nh.resolveName(cfg.action);
  const ros::Duration wait(timeout_s);
  Client client(cfg.action, true);
  const auto image = ros::topic::waitForMessage<sensor_msgs::Image>(cfg.context_camera + "/image_raw", nh, wait);
  const auto info = ros::topic::waitForMessage<sensor_msgs::CameraInfo>(cfg.context_camera + "/camera_info", nh, wait);
  if (!image || !info || !client.waitForServer(wait)) {
    std::printf("\n%s: MISSING (no %s within %.0f s)\n", name.c_str(),
                !image  ? "context image"
                : !info ? "context camera_info"
                        : "action server",
                timeout_s);
    return false;
  }
  planetary_perception::ServoToTargetGoal goal;
  goal.context_image = *image;
  goal.context_camera_info = *info;
  if (!cfg.roi.empty()) {
    goal.roi.x_offset = cfg.roi[0], goal.roi.y_offset = cfg.roi[1];
    goal.roi.width = cfg.roi[2], goal.roi.height = cfg.roi[3];
  } else {
    goal.target_u_px = cfg.target_px[0], goal.target_v_px = cfg.target_px[1];
  }
  const ros::WallTime start = ros::WallTime::now();
  client.sendGoal(goal);
  const bool done = client.waitForResult(ros::Duration(cfg.timeout_s));
  const auto result = client.getResult();
  if (!done || !result) {
    client.cancelGoal();
    std::printf("\nservo (%s): FAILED: no result within %.0f s\n", name.c_str(), cfg.timeout_s);
    return false;
  }
  const auto& e = result->final_error;
  std::printf(
      "\nservo (%s): %s in %u registrations (%.1f s), final error: scale %+.2f %%, rotation %+.2f deg, "
      "translation %.1f px (%.1f mm) at %.3f m\n  %s\n",
      name.c_str(), result->success ? "SUCCESS" : "FAILED", result->iterations, (ros::WallTime::now() - start).toSec(),
      100 * e.scale_error, e.rotation_error_rad * 180 / M_PI, e.translation_error_px, 1e3 * e.translation_error_m,
      e.distance_m, result->message.c_str());
  // The truth: the simulated arm's camera against the region's surface points.
  const auto truth = ros::topic::waitForMessage<geometry_msgs::PoseStamped>(cfg.ground_truth, nh, wait);
  const auto tool_info = ros::topic::waitForMessage<sensor_msgs::CameraInfo>(cfg.toolpoint_camera_info, nh, wait);
  if (!truth || !tool_info) {
    std::printf("  true error MISSING: nothing on %s\n",
                (!truth ? cfg.ground_truth : cfg.toolpoint_camera_info).c_str());
    return false;
  }
  const auto T_world_context =
      pp::glue::lookupTransform(buffer, truth->header.frame_id, image->header.frame_id, ros::Time(0), wait);
  const auto context = pp::PinholeCamera::fromCameraInfo(pp::glue::toCameraInfo(*info));
  const auto tool = pp::PinholeCamera::fromCameraInfo(pp::glue::toCameraInfo(*tool_info));
  if (!T_world_context || !context || !tool) {
    std::printf("  true error MISSING: %s\n", (!T_world_context ? T_world_context.error()
                                               : !context       ? context.error()
                                                                : tool.error())
                                                  .c_str());
    return false;
  }
  const pp::toolpoint::PixelRect roi{static_cast<int>(result->roi.x_offset), static_cast<int>(result->roi.y_offset),
                                     static_cast<int>(result->roi.width), static_cast<int>(result->roi.height)};
  const auto t = pp::toolpoint::trueTargetError(*T_world_context, *context, pp::glue::toPose(truth->pose), *tool, roi);
  if (!t) {
    std::printf("  true error MISSING: %s\n", t.error().c_str());
    return false;
  }
  std::printf(
      "  true error (%s): centre %.1f mm on the surface, corners %.1f px, scale %+.2f %%, rotation %+.2f deg, "
      "distance %.3f m; region x %u, y %u, %ux%u px\n",
      cfg.ground_truth.c_str(), 1e3 * t->centre_m, t->corner_px, 100 * t->scale_error, t->rotation_rad * 180 / M_PI,
      t->distance_m, result->roi.x_offset, result->roi.y_offset, result->roi.width, result->roi.height);
  return result->success;
}

/// Calls one of a SLAM node's save services and prints what it wrote; false when it failed.
template <class Service>
bool callSave(const std::string& name, Service& srv, double timeout_s) {
  if (!ros::service::waitForService(name, ros::Duration(timeout_s))) {
    std::printf("  %s: MISSING (no service within %.0f s)\n", name.c_str(), timeout_s);
    return false;
  }
  if (!ros::service::call(name, srv) || !srv.response.success) {
    std::printf("  %s: FAILED: %s\n", name.c_str(), srv.response.message.c_str());
    return false;
  }
  return true;
}

/// Writes a SLAM's keyframe map and, when it has one, its dense map (OctoMap, PLY, DEM and
/// hillshade) into output_dir/<node's name>/ through the node's services, and prints the paths.
bool saveSlamMaps(const pp::DemoReportConfig::SlamTopic& cfg, const std::string& output_dir, ros::NodeHandle& nh,
                  double timeout_s) {
  if (cfg.node.empty() || output_dir.empty()) return true;
  const std::string node = nh.resolveName(cfg.node);
  const std::string folder = output_dir + "/" + node.substr(node.find_last_of('/') + 1);
  std::printf("%s: map files written:\n", node.c_str());
  planetary_perception::SaveMap map;
  map.request.path = folder + "/slam_map";
  if (!callSave(node + "/save", map, timeout_s)) return false;
  std::printf("  keyframes, trajectories and map points: %s\n", map.response.path.c_str());
  if (cfg.dense_points.empty()) return true;
  for (const char* extension : {".ot", ".ply"}) {
    planetary_perception::SaveMap dense;
    dense.request.path = folder + "/dense_map" + extension;
    if (!callSave(node + "/save_dense_map", dense, timeout_s)) return false;
    std::printf("  dense map (%s): %s\n", extension + 1, dense.response.path.c_str());
  }
  planetary_perception::ExportDem dem;
  dem.request.directory = folder + "/dem";
  if (!callSave(node + "/export_dem", dem, timeout_s)) return false;
  std::printf("  DEM (%u cells with data): %s\n  hillshade: %s\n", dem.response.cells_with_data,
              dem.response.dem_path.c_str(), dem.response.hillshade_path.c_str());
  return true;
}

/// A SLAM's odometry and the ground truth of the sequence it runs on, collected from the start
/// (the bag plays while the other items are waited for) on a queue of their own.
class SlamRecorder {
 public:
  SlamRecorder(ros::NodeHandle& nh, const pp::DemoReportConfig::SlamTopic& cfg) : cfg_(cfg) {
    ros::NodeHandle own(nh);
    own.setCallbackQueue(&queue_);
    odometry_sub_ = own.subscribe<nav_msgs::Odometry>(cfg.odometry, 1000, [this](const nav_msgs::OdometryConstPtr& m) {
      std::lock_guard<std::mutex> lock(mutex_);
      odometry_[m->header.stamp] = pp::glue::toPose(m->pose.pose);
    });
    truth_sub_ = own.subscribe<geometry_msgs::PoseStamped>(cfg.ground_truth, 1000,
                                                           [this](const geometry_msgs::PoseStampedConstPtr& m) {
                                                             std::lock_guard<std::mutex> lock(mutex_);
                                                             truth_[m->header.stamp] = pp::glue::toPose(m->pose);
                                                             last_truth_ = ros::WallTime::now();
                                                           });
    if (!cfg.dense_points.empty())
      dense_sub_ = own.subscribe<sensor_msgs::PointCloud2>(cfg.dense_points, 1,
                                                           [this](const sensor_msgs::PointCloud2ConstPtr& m) {
                                                             std::lock_guard<std::mutex> lock(mutex_);
                                                             dense_ = m;
                                                           });
    spinner_.start();
  }

  /// Waits for the odometry of the last ground-truth stamp (no new ground truth for 3 s), then
  /// prints; false when no odometry came.
  bool report(ros::NodeHandle& nh) {
    const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(cfg_.timeout_s);
    const auto done = [this] {
      std::lock_guard<std::mutex> lock(mutex_);
      return !truth_.empty() && (ros::WallTime::now() - last_truth_).toSec() > 3.0 &&
             odometry_.count(truth_.rbegin()->first) > 0;
    };
    while (ros::ok() && !done() && ros::WallTime::now() < until) ros::WallDuration(0.1).sleep();
    const auto dense = [this] {
      std::lock_guard<std::mutex> lock(mutex_);
      return cfg_.dense_points.empty() || (dense_ && dense_->width > 0);
    };
    const ros::WallTime dense_until = ros::WallTime::now() + ros::WallDuration(10);
    while (ros::ok() && !dense() && ros::WallTime::now() < dense_until) ros::WallDuration(0.1).sleep();
    std::lock_guard<std::mutex> lock(mutex_);
    const std::string name = nh.resolveName(cfg_.odometry);
    if (odometry_.empty()) {
      std::printf("\n%s: MISSING (no odometry within %.0f s; %zu ground-truth poses on %s)\n", name.c_str(),
                  cfg_.timeout_s, truth_.size(), nh.resolveName(cfg_.ground_truth).c_str());
      return false;
    }
    // The SLAM's map is the base's first pose: compare both relative to the first pose tracked.
    const ros::Time first = odometry_.begin()->first, last = odometry_.rbegin()->first;
    const auto t0 = truth_.find(first), t1 = truth_.find(last);
    if (t0 == truth_.end() || t1 == truth_.end()) {
      std::printf("\n%s: %zu poses, ground truth MISSING at their stamps on %s\n", name.c_str(), odometry_.size(),
                  nh.resolveName(cfg_.ground_truth).c_str());
      return false;
    }
    double sum2 = 0, path_m = 0;
    const pp::Pose E0 = odometry_.begin()->second.inverse(), G0 = t0->second.inverse();
    std::optional<Eigen::Vector3d> previous;
    for (const auto& [stamp, T] : odometry_) {
      const auto g = truth_.find(stamp);
      if (g == truth_.end()) continue;
      const Eigen::Vector3d p = (G0 * g->second).translation();
      sum2 += ((E0 * T).translation() - p).squaredNorm();
      if (previous) path_m += (p - *previous).norm();
      previous = p;
    }
    const pp::PoseDistance end = pp::poseDistance(E0 * odometry_.rbegin()->second, G0 * t1->second);
    std::printf(
        "\n%s: %zu of %zu pairs tracked, %.2f m driven (%.1f s); against %s relative to the first pose: final "
        "error %.1f mm, %.2f deg (%.2f %% of the distance), RMS position error %.1f mm\n",
        name.c_str(), odometry_.size(), truth_.size(), path_m, (last - first).toSec(),
        nh.resolveName(cfg_.ground_truth).c_str(), 1e3 * end.translation_m, end.rotation_rad * 180.0 / M_PI,
        path_m > 0 ? 100.0 * end.translation_m / path_m : 0.0,
        1e3 * std::sqrt(sum2 / static_cast<double>(odometry_.size())));
    return cfg_.dense_points.empty() || reportDense(nh);
  }

  /// The dense map's latest cloud (the node publishes it at keyframes and when the input pauses):
  /// its voxels and their heights in the map, the base's first pose. Under mutex_.
  bool reportDense(ros::NodeHandle& nh) {
    const std::string name = nh.resolveName(cfg_.dense_points);
    if (!dense_ || dense_->width == 0) {
      std::printf("%s: MISSING (no dense map points)\n", name.c_str());
      return false;
    }
    pcl::PointCloud<pcl::PointXYZ> cloud;
    pcl::fromROSMsg(*dense_, cloud);
    std::vector<float> z;
    for (const auto& p : cloud) z.push_back(p.z);
    std::sort(z.begin(), z.end());
    std::printf("%s: %zu fused voxels in %s, heights %.2f to %.2f m (median %.2f m) about the base's first pose\n",
                name.c_str(), z.size(), dense_->header.frame_id.c_str(), z[z.size() / 20], z[19 * z.size() / 20],
                z[z.size() / 2]);
    return true;
  }

 private:
  pp::DemoReportConfig::SlamTopic cfg_;
  ros::CallbackQueue queue_;
  ros::AsyncSpinner spinner_{1, &queue_};
  ros::Subscriber odometry_sub_, truth_sub_, dense_sub_;
  sensor_msgs::PointCloud2ConstPtr dense_;
  std::mutex mutex_;
  std::map<ros::Time, pp::Pose> odometry_, truth_;
  ros::WallTime last_truth_;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "demo_report");
  int missing = 0;
  const int started = pp::glue::runNode([&missing] {
    ros::NodeHandle nh, pnh("~");
    const auto cfg = pp::glue::loadConfig<pp::DemoReportConfig>(pnh);
    tf2_ros::Buffer buffer;
    tf2_ros::TransformListener listener(buffer);
    std::vector<std::unique_ptr<SlamRecorder>> slams;
    for (const auto& slam : cfg.slam_topics) slams.push_back(std::make_unique<SlamRecorder>(nh, slam));

    std::printf("\n== planetary_perception demo ==\n");
    for (const auto& group : cfg.groups) {
      std::printf("\n%s (tf, relative to %s): x y z [m], roll pitch yaw [deg]\n", group.title.c_str(),
                  group.reference_frame.c_str());
      for (const std::string& frame : group.frames) {
        auto T =
            pp::glue::lookupTransform(buffer, group.reference_frame, frame, ros::Time(0), ros::Duration(cfg.timeout_s));
        if (!T) {
          std::printf("  %-36s MISSING: %s\n", frame.c_str(), T.error().c_str());
          ++missing;
          continue;
        }
        const Eigen::Vector3d t = tidy(T->translation());
        const Eigen::Vector3d rpy = tidy(pp::rpyFromRotation(T->linear()) * 180.0 / M_PI);
        std::printf("  %-36s %7.3f %7.3f %7.3f   %7.1f %7.1f %7.1f\n", frame.c_str(), t.x(), t.y(), t.z(), rpy.x(),
                    rpy.y(), rpy.z());
      }
    }
    for (const std::string& topic : cfg.camera_info_topics) {
      const auto info = ros::topic::waitForMessage<sensor_msgs::CameraInfo>(topic, nh, ros::Duration(cfg.timeout_s));
      if (!info) {
        std::printf("\n%s: MISSING (nothing within %.0f s)\n", nh.resolveName(topic).c_str(), cfg.timeout_s);
        ++missing;
        continue;
      }
      std::printf("\n%s: %ux%u, fx %.1f px, frame %s\n", nh.resolveName(topic).c_str(), info->width, info->height,
                  info->K[0], info->header.frame_id.c_str());
    }
    for (const auto& labels : cfg.label_topics) {
      const auto image = ros::topic::waitForMessage<sensor_msgs::Image>(labels.topic, nh, ros::Duration(cfg.timeout_s));
      if (!image || image->encoding != "mono8" || image->data.empty()) {
        std::printf("\n%s: MISSING (no mono8 label image within %.0f s)\n", nh.resolveName(labels.topic).c_str(),
                    cfg.timeout_s);
        ++missing;
        continue;
      }
      std::vector<std::size_t> counts(256, 0);
      for (const std::uint8_t v : image->data) ++counts[v];
      std::printf("\n%s: %ux%u, pixels per class:", nh.resolveName(labels.topic).c_str(), image->width, image->height);
      for (std::size_t k = 0; k < labels.classes.size(); ++k)
        std::printf(" %s %.1f %%", labels.classes[k].c_str(), 100.0 * counts[k] / image->data.size());
      std::printf("\n");
    }
    for (const auto& tubes : cfg.tube_topics) {
      // The first result may come from a pair published before tf was complete: wait for a success.
      planetary_perception::TubeLocalizationConstPtr result;
      const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(2 * cfg.timeout_s);
      while (ros::ok() && ros::WallTime::now() < until && !(result && result->status == result->SUCCESS))
        result = ros::topic::waitForMessage<planetary_perception::TubeLocalization>(tubes.topic, nh,
                                                                                    ros::Duration(cfg.timeout_s));
      const std::string name = nh.resolveName(tubes.topic);
      if (!result || result->status != result->SUCCESS) {
        std::printf("\n%s: MISSING (no successful localization within %.0f s%s%s)\n", name.c_str(), 2 * cfg.timeout_s,
                    result ? "; last: " : "", result ? result->message.c_str() : "");
        ++missing;
        continue;
      }
      std::printf("\n%s: %s (%.2f s)\n  tubes in %s: x y z [m], estimate against ground truth\n", name.c_str(),
                  result->message.c_str(), result->processing_time_s, result->header.frame_id.c_str());
      for (const auto& tube : result->tubes) {
        const Eigen::Vector3d t = pp::glue::toPose(tube.pose.pose).translation();
        const double sigma = std::sqrt(tube.pose.covariance[0] + tube.pose.covariance[7] + tube.pose.covariance[14]);
        auto truth = pp::glue::lookupTransform(buffer, tubes.ground_truth_frame, pp::frames::tube(tube.id),
                                               ros::Time(0), ros::Duration(cfg.timeout_s));
        if (!truth) {
          std::printf("  %-10s %7.4f %7.4f %7.4f   ground truth MISSING: %s\n", pp::frames::tube(tube.id).c_str(),
                      t.x(), t.y(), t.z(), truth.error().c_str());
          ++missing;
          continue;
        }
        const Eigen::Vector3d g = truth->translation();
        std::printf("  %-10s %7.4f %7.4f %7.4f   truth %7.4f %7.4f %7.4f   error %.1f mm (1-sigma %.1f mm)\n",
                    pp::frames::tube(tube.id).c_str(), t.x(), t.y(), t.z(), g.x(), g.y(), g.z(), 1e3 * (t - g).norm(),
                    1e3 * sigma);
      }
    }
    for (const auto& skyline : cfg.skyline_topics) {
      // Rejected fixes (or none while the database is built) until an accepted one, or the timeout.
      // One subscription (the topic is latched: waiting anew would get the same rejected fix).
      planetary_perception::SkylineFixConstPtr fix;
      ros::Subscriber sub = nh.subscribe<planetary_perception::SkylineFix>(
          skyline.topic, 10, [&fix](const planetary_perception::SkylineFixConstPtr& m) {
            if (!(fix && fix->accepted)) fix = m;
          });
      const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(skyline.timeout_s);
      while (ros::ok() && !(fix && fix->accepted) && ros::WallTime::now() < until) {
        ros::spinOnce();
        ros::WallDuration(0.05).sleep();
      }
      sub.shutdown();
      const std::string name = nh.resolveName(skyline.topic);
      if (!fix || !fix->accepted) {
        std::printf("\n%s: MISSING (no accepted fix within %.0f s%s%s)\n", name.c_str(), skyline.timeout_s,
                    fix ? "; last: " : "", fix ? fix->message.c_str() : "");
        ++missing;
        continue;
      }
      std::printf("\n%s: %s (%.2f s)\n", name.c_str(), fix->message.c_str(), fix->processing_time_s);
      const auto& p = fix->pose.pose.position;
      const double sigma_m = std::sqrt(fix->pose.covariance[0] + fix->pose.covariance[7]);
      const double sigma_deg = std::sqrt(fix->pose.covariance[35]) * 180.0 / M_PI;
      auto truth = pp::glue::lookupTransform(buffer, fix->header.frame_id, skyline.ground_truth_frame,
                                             fix->header.stamp, ros::Duration(cfg.timeout_s));
      if (!truth) {
        std::printf("  camera in %s: %.1f %.1f %.1f m, heading %.2f deg   ground truth MISSING: %s\n",
                    fix->header.frame_id.c_str(), p.x, p.y, p.z, fix->heading_rad * 180.0 / M_PI,
                    truth.error().c_str());
        ++missing;
        continue;
      }
      const Eigen::Vector3d g = truth->translation();
      const Eigen::Vector3d axis = truth->linear() * Eigen::Vector3d::UnitX();
      const double true_heading = std::atan2(axis.y(), axis.x());
      const double heading_error_deg =
          std::abs(std::remainder(fix->heading_rad - true_heading, 2 * M_PI)) * 180.0 / M_PI;
      std::printf(
          "  camera in %s: x y [m], heading [deg], estimate against ground truth (%s)\n"
          "  fix %9.1f %9.1f %8.2f   truth %9.1f %9.1f %8.2f   error %.1f m (1-sigma %.1f m), heading %.2f deg "
          "(1-sigma %.2f deg); skyline range %.0f m\n",
          fix->header.frame_id.c_str(), skyline.ground_truth_frame.c_str(), p.x, p.y, fix->heading_rad * 180.0 / M_PI,
          g.x(), g.y(), true_heading * 180.0 / M_PI, std::hypot(p.x - g.x(), p.y - g.y()), sigma_m, heading_error_deg,
          sigma_deg, fix->skyline_range_m);
    }
    for (std::size_t i = 0; i < slams.size(); ++i) {
      if (!slams[i]->report(nh)) ++missing;
      if (!saveSlamMaps(cfg.slam_topics[i], cfg.output_dir, nh, cfg.timeout_s)) ++missing;
    }
    for (const auto& servo : cfg.servo_goals)
      if (!reportServo(servo, nh, buffer, cfg.timeout_s)) ++missing;
    std::printf("\n");
    if (missing == 0)
      std::printf("demo: OK\n");
    else
      std::printf("demo: FAILED (%d items missing)\n", missing);
    std::fflush(stdout);
  });
  return started != 0 ? started : (missing == 0 ? 0 : 1);
}

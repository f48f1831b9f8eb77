// toolpoint_servo: moves the arm's toolpoint camera onto a region an operator chose in a context
// (mast) camera image, by registration servoing (the toolpoint-registration paper, section 4.5 and
// Experimental Process 1; libraries planetary_perception_toolpoint_servoing). Action
// ~servo_to_target (ServoToTarget); subscribes toolpoint_camera/image_raw and its camera_info;
// publishes the arm command (toolpoint_setpoint, PoseStamped in arm_base, or toolpoint_twist,
// TwistStamped in the toolpoint camera frame: command_type), ~registration, ~error and ~overlay.
// Per iteration a toolpoint image stamped after the last move settled is registered onto the
// context image (the registrar crops it about the predicted view), fed to the ServoController, and its
// camera move sent as a command; the first registration's prior comes from tf and the distances.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <optional>

#include <actionlib/server/simple_action_server.h>
#include <diagnostic_updater/diagnostic_updater.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TwistStamped.h>
#include <image_transport/camera_common.h>
#include <image_transport/image_transport.h>
#include <ros/ros.h>
#include <sensor_msgs/image_encodings.h>
#include <tf2_ros/transform_listener.h>
#include <opencv2/imgproc.hpp>

#include "planetary_perception/Registration2D.h"
#include "planetary_perception/ServoError.h"
#include "planetary_perception/ServoToTargetAction.h"
#include "planetary_perception/ros/activity.h"
#include "planetary_perception/ros/conversions.h"
#include "planetary_perception/ros/param_loader.h"
#include "planetary_perception/ros/tf_lookup.h"
#include "planetary_perception/toolpoint_servoing/servo_geometry.h"
#include "planetary_perception/toolpoint_servoing/toolpoint_servo_config.h"
#include "planetary_perception/toolpoint_servoing/view_chain.h"

namespace pp = planetary_perception;
namespace tp = planetary_perception::toolpoint;
namespace glue = planetary_perception::glue;
using planetary_perception::Registration2D;
using planetary_perception::ServoError;
using Server = actionlib::SimpleActionServer<planetary_perception::ServoToTargetAction>;
using GoalPtr = planetary_perception::ServoToTargetGoalConstPtr;

namespace {

Registration2D toMsg(const tp::Registration& r, const std_msgs::Header& header) {
  Registration2D m;
  m.header = header;
  m.status = static_cast<std::uint8_t>(r.status);
  m.message = r.message;
  m.method = r.method;
  const tp::Similarity& s = r.query_to_reference;
  m.scale = s.scale, m.rotation_rad = s.rotation_rad, m.translation_x_px = s.tx, m.translation_y_px = s.ty;
  const Eigen::Matrix<double, 2, 3> A = s.matrix();
  for (int i = 0; i < 6; ++i) m.affine[i] = A(i / 3, i % 3);
  m.residual_scale = r.residual.scale, m.residual_rotation_rad = r.residual.rotation_rad;
  m.correspondences = static_cast<std::uint32_t>(std::max(r.correspondences, 0));
  m.inliers = static_cast<std::uint32_t>(std::max(r.inliers, 0));
  m.matched = r.ok();
  m.processing_time_s = r.seconds;
  return m;
}

ServoError toMsg(const tp::ServoStep& step, const pp::PinholeCamera& tool, const std_msgs::Header& header) {
  ServoError m;
  m.header = header;
  m.scale_error = step.errors.scale, m.rotation_error_rad = step.errors.rotation_rad;
  m.translation_u_px = step.errors.translation_u_px, m.translation_v_px = step.errors.translation_v_px;
  m.translation_error_px = step.errors.translationPx();
  const double hfov_rad = 2 * std::atan(0.5 * tool.width() / tool.fx());
  m.translation_error_m = tp::metresPerPixel(step.distance_m, hfov_rad, tool.width()) * m.translation_error_px;
  m.distance_m = step.distance_m;
  return m;
}

std::string num(double v, const char* format = "%g") {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

sensor_msgs::RegionOfInterest toRoiMsg(const tp::PixelRect& r) {
  sensor_msgs::RegionOfInterest m;
  m.x_offset = static_cast<std::uint32_t>(r.x), m.y_offset = static_cast<std::uint32_t>(r.y);
  m.width = static_cast<std::uint32_t>(r.width), m.height = static_cast<std::uint32_t>(r.height);
  return m;
}

/// What a goal resolves to before the first registration.
struct Run {
  cv::Mat context;  // mono8 or bgr8
  std_msgs::Header context_header;
  std::optional<pp::PinholeCamera> context_camera, tool_camera;
  std::string tool_frame;
  tp::PixelRect roi;
  tp::ServoTarget target;  // its prior: the first registration's, from tf
};

class ToolpointServoNode {
 public:
  ToolpointServoNode(ros::NodeHandle nh, ros::NodeHandle pnh)
      : cfg_(glue::loadConfig<tp::ToolpointServoConfig>(pnh)),
        it_(nh),
        listener_(tf_),
        server_(
            pnh, "servo_to_target", [this](const GoalPtr& goal) { execute(goal); }, false) {
    std::string why;
    registrar_ = tp::makeRegistrar(cfg_.registration, &why);
    if (!registrar_) throw pp::ConfigError("parameter '" + pnh.resolveName("registration") + "': " + why);
    chain_ = tp::ViewChain::make(cfg_.view_chain, &why);
    if (!chain_) throw pp::ConfigError("parameter '" + pnh.resolveName("view_chain") + "': " + why);
    image_sub_ = it_.subscribe("toolpoint_camera/image_raw", 2, &ToolpointServoNode::onImage, this);
    info_sub_ =
        nh.subscribe(image_transport::getCameraInfoTopic(image_sub_.getTopic()), 2, &ToolpointServoNode::onInfo, this);
    if (cfg_.command_type == "pose")
      pose_pub_ = nh.advertise<geometry_msgs::PoseStamped>("toolpoint_setpoint", 1);
    else
      twist_pub_ = nh.advertise<geometry_msgs::TwistStamped>("toolpoint_twist", 1);
    registration_pub_ = pnh.advertise<Registration2D>("registration", 5);
    error_pub_ = pnh.advertise<ServoError>("error", 5);
    image_transport::ImageTransport pit(pnh);
    overlay_pub_ = pit.advertise("overlay", 1, true);
    diagnostics_.setHardwareID("toolpoint servo");
    diagnostics_.add("toolpoint servo", this, &ToolpointServoNode::diagnose);
    diagnostics_timer_ = nh.createTimer(ros::Duration(1.0), [this](const ros::TimerEvent&) { diagnostics_.update(); });
    server_.start();
    ROS_INFO("toolpoint_servo: %s registration, %s commands on %s, toolpoint camera %s; action %s",
             cfg_.registration.method.c_str(), cfg_.command_type.c_str(),
             (cfg_.command_type == "pose" ? pose_pub_ : twist_pub_).getTopic().c_str(), image_sub_.getTopic().c_str(),
             pnh.resolveName("servo_to_target").c_str());
  }

 private:
  void onImage(const sensor_msgs::ImageConstPtr& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    image_ = m;
    activity_.input();
  }
  void onInfo(const sensor_msgs::CameraInfoConstPtr& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    info_ = m;
  }

  /// Checks a goal and resolves what the servo needs from it, its camera_info and tf.
  pp::Result<Run> prepare(const pp::ServoToTargetGoal& goal) {
    using R = pp::Result<Run>;
    Run run;
    auto context = glue::toMono8OrBgr8(goal.context_image);
    if (!context) return R::failure("goal context_image: " + context.error());
    run.context = *context;
    auto context_camera = pp::PinholeCamera::fromCameraInfo(glue::toCameraInfo(goal.context_camera_info));
    if (!context_camera) return R::failure("goal context_camera_info: " + context_camera.error());
    run.context_camera = *context_camera;
    const int cw = run.context.cols, ch = run.context.rows;
    if (context_camera->width() != cw || context_camera->height() != ch)
      return R::failure("goal context_camera_info is " + std::to_string(context_camera->width()) + "x" +
                        std::to_string(context_camera->height()) + " but context_image is " + std::to_string(cw) + "x" +
                        std::to_string(ch));
    run.context_header = goal.context_image.header;
    if (run.context_header.frame_id.empty()) run.context_header.frame_id = cfg_.context_camera_frame;
    const double d_context = goal.context_distance_m == 0 ? cfg_.context_distance_m : goal.context_distance_m;
    if (!(d_context > 0) || !std::isfinite(d_context))
      return R::failure("goal context_distance_m must be positive (or 0 for the configured " +
                        num(cfg_.context_distance_m) + " m), got " + num(goal.context_distance_m));

    sensor_msgs::CameraInfoConstPtr info = waitForInfo();
    if (!info) {
      const long images = activity_.inputs();
      const std::string why = "no camera_info received on " + info_sub_.getTopic() + " within " +
                              num(cfg_.camera_info_timeout_s) + " s (" + std::to_string(images) +
                              " images received on " + image_sub_.getTopic() + ")";
      ROS_ERROR("toolpoint_servo: %s", why.c_str());
      return R::failure(why);
    }
    auto tool = pp::PinholeCamera::fromCameraInfo(glue::toCameraInfo(*info));
    if (!tool) return R::failure("camera_info on " + info_sub_.getTopic() + ": " + tool.error());
    run.tool_camera = *tool;
    run.tool_frame = info->header.frame_id.empty() ? cfg_.toolpoint_camera_frame : info->header.frame_id;

    const sensor_msgs::RegionOfInterest& g = goal.roi;
    char what[200];
    if (g.width > 0 && g.height > 0) {
      run.roi = {static_cast<int>(g.x_offset), static_cast<int>(g.y_offset), static_cast<int>(g.width),
                 static_cast<int>(g.height)};
      std::snprintf(what, sizeof what, "goal roi (x %u, y %u, %u x %u px)", g.x_offset, g.y_offset, g.width, g.height);
    } else {
      if (!(goal.target_u_px >= -0.5 && goal.target_u_px < cw - 0.5 && goal.target_v_px >= -0.5 &&
            goal.target_v_px < ch - 0.5))
        return R::failure("goal target pixel (" + num(goal.target_u_px) + ", " + num(goal.target_v_px) +
                          ") is outside the " + std::to_string(cw) + "x" + std::to_string(ch) +
                          " context image (and roi is empty)");
      run.roi = tp::footprintRoi({goal.target_u_px, goal.target_v_px}, *context_camera, d_context, *tool,
                                 cfg_.standoff_distance_m);
      std::snprintf(what, sizeof what,
                    "the region about target pixel (%.1f, %.1f) (x %d, y %d, %d x %d px: the toolpoint's footprint "
                    "from standoff_distance_m %.3f m)",
                    goal.target_u_px, goal.target_v_px, run.roi.x, run.roi.y, run.roi.width, run.roi.height,
                    cfg_.standoff_distance_m);
    }
    if (!run.roi.inside(cw, ch))
      return R::failure(std::string(what) + " is not inside the " + std::to_string(cw) + "x" + std::to_string(ch) +
                        " context image");

    const auto T_context_tool = glue::lookupTransform(tf_, run.context_header.frame_id, run.tool_frame, ros::Time(0),
                                                      ros::Duration(cfg_.tf_timeout_s));
    if (!T_context_tool) return R::failure(T_context_tool.error());
    const auto view = tp::viewGeometry(*T_context_tool, *context_camera, d_context, *tool);
    if (!view) return R::failure(view.error());
    run.target.prior.query_to_reference = view->tool_to_context;
    run.target.prior.translation_known = cfg_.prior_translation_from_tf;
    run.target.desired = tp::targetViewToContext(run.roi, tool->width(), tool->height());
    run.target.width = tool->width(), run.target.height = tool->height();
    run.target.hfov_rad = 2 * std::atan(0.5 * tool->width() / tool->fx());
    run.target.distance_m = view->tool_distance_m;
    // Each registration's scale then gives the camera's distance (the paper's refinement).
    run.target.context_distance_m = d_context;
    run.target.context_fx_px = context_camera->fx();
    return R::success(run);
  }

  sensor_msgs::CameraInfoConstPtr waitForInfo() {
    const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(cfg_.camera_info_timeout_s);
    while (true) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (info_ || ros::WallTime::now() >= until || !ros::ok()) return info_;
      }
      ros::WallDuration(0.01).sleep();
    }
  }

  /// The first toolpoint image stamped after `after`; empty on timeout, preemption or shutdown.
  sensor_msgs::ImageConstPtr waitForImage(const ros::Time& after) {
    const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(cfg_.image_timeout_s);
    while (ros::ok() && !server_.isPreemptRequested() && ros::WallTime::now() < until) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (image_ && image_->header.stamp > after) return image_;
      }
      ros::WallDuration(0.005).sleep();
    }
    return nullptr;
  }

  void execute(const GoalPtr& goal) {
    pp::ServoToTargetResult result;
    result.final_registration.status = Registration2D::BAD_INPUT;
    const auto finish = [&](bool success, const std::string& message, bool preempted = false) {
      result.success = success;
      result.message = message;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        ++(success ? succeeded_ : failed_);
        last_message_ = message;
      }
      if (success) {
        ROS_INFO("toolpoint_servo: %s", message.c_str());
        server_.setSucceeded(result, message);
      } else if (preempted) {
        ROS_WARN("toolpoint_servo: %s", message.c_str());
        server_.setPreempted(result, message);
      } else {
        ROS_WARN("toolpoint_servo: goal aborted: %s", message.c_str());
        server_.setAborted(result, message);
      }
    };
    const auto stop = [&](const std::string& message) {
      halt();
      finish(false, message);
    };
    last_setpoint_.reset();
    try {
      auto run = prepare(*goal);
      if (!run) return finish(false, run.error());
      result.roi = toRoiMsg(run->roi);
      tp::ServoOptions options = cfg_.servo;
      if (goal->max_iterations > 0) options.max_iterations = static_cast<int>(goal->max_iterations);
      tp::ServoController controller(options);
      if (const auto started = controller.start(run->target); !started) return finish(false, started.error());
      chain_->reset();

      ros::Time settled = ros::Time::now();
      for (int iteration = 1;; ++iteration) {
        const auto image_msg = waitForImage(settled);
        if (server_.isPreemptRequested() || !ros::ok()) {
          halt();
          return finish(false, "preempted before registration " + std::to_string(iteration), true);
        }
        if (!image_msg)
          return stop("no toolpoint image on " + image_sub_.getTopic() + " stamped after " +
                      num(settled.toSec(), "%.3f") + " within " + num(cfg_.image_timeout_s) + " s");
        auto image = glue::toMono8OrBgr8(*image_msg);
        if (!image) return stop("toolpoint image on " + image_sub_.getTopic() + ": " + image.error());
        const tp::RegistrationPrior prior = controller.nextPrior();
        tp::PixelRect overlay_crop{0, 0, run->context.cols, run->context.rows};
        std::string crop_error;
        const auto registration_start = std::chrono::steady_clock::now();
        // The direct registration onto the context, under the prior the view chain gives it.
        const tp::Registration registration = chain_->registerView(*image, prior, [&](const tp::RegistrationPrior& p) {
          // A prior that knows where the view is lets the registrar crop the context itself, each scale
          // and rotation hypothesis its own crop (as toolpoint_servo_trials registers); else the node
          // crops to the region and the predicted view.
          tp::PixelRect crop{0, 0, run->context.cols, run->context.rows};
          overlay_crop = crop;
          if (p.translation_known && cfg_.registration.reference_crop_factor > 0) {
            const cv::Rect searched =
                tp::registrationCrop(p, image->size(), run->context.size(), cfg_.registration.reference_crop_factor);
            // (empty when the view is predicted off the image: the registration then fails saying so)
            overlay_crop = {searched.x, searched.y, searched.width, searched.height};
          } else {
            const auto cropped =
                tp::referenceCrop(run->roi, p.query_to_reference, run->tool_camera->width(), run->tool_camera->height(),
                                  cfg_.reference_margin, run->context.cols, run->context.rows);
            if (!cropped) {
              crop_error = cropped.error();
              return tp::Registration{};  // kBadInput
            }
            overlay_crop = crop = *cropped;
          }
          const cv::Rect rect(crop.x, crop.y, crop.width, crop.height);
          return tp::toFullReference(registrar_->registerImages(*image, run->context(rect), tp::toCropPrior(p, crop)),
                                     crop);
        });
        if (!crop_error.empty()) return stop(crop_error);
        activity_.processed(
            std::chrono::duration<double>(std::chrono::steady_clock::now() - registration_start).count(),
            registration.ok());
        const auto link = chain_->lastLink();
        const tp::ServoStep step = controller.update(registration, link ? std::optional(link->scale) : std::nullopt);

        std_msgs::Header header = image_msg->header;
        if (header.frame_id.empty()) header.frame_id = run->tool_frame;
        std_msgs::Header reg_header = header;
        reg_header.frame_id = run->context_header.frame_id;
        pp::ServoToTargetFeedback feedback;
        feedback.iteration = static_cast<std::uint32_t>(iteration);
        feedback.state = tp::toString(step.state);
        feedback.registration = result.final_registration = toMsg(registration, reg_header);
        feedback.error = result.final_error = toMsg(step, *run->tool_camera, header);
        feedback.camera_move = glue::toTransformMsg(pp::Pose::Identity());
        result.iterations = feedback.iteration;
        registration_pub_.publish(feedback.registration);
        error_pub_.publish(feedback.error);
        publishOverlay(*run, registration, overlay_crop, iteration);
        {
          std::lock_guard<std::mutex> lock(mutex_);
          ++registrations_;
          last_state_ = feedback.state;
        }
        const std::string failed_registration =
            registration.ok()
                ? ""
                : "registration " + std::to_string(iteration) + " failed (" + tp::toString(registration.status) +
                      (registration.message.empty() ? "" : ": " + registration.message) + ")";

        if (step.state == tp::ServoState::kSucceeded) {
          server_.publishFeedback(feedback);
          halt();
          return finish(true, "reached the target in " + std::to_string(iteration) + " registrations" +
                                  (step.reason.empty() ? "" : ": " + step.reason));
        }
        if (step.state == tp::ServoState::kFailed) {
          server_.publishFeedback(feedback);
          const std::string why = step.reason.empty() ? "the servo controller failed" : step.reason;
          // The controller's reason repeats a failed registration's: say it once.
          const bool repeats = !registration.ok() && why.find(registration.message) != std::string::npos;
          return stop(failed_registration.empty() ? why
                      : repeats                   ? failed_registration
                                                  : failed_registration + "; " + why);
        }
        if (iteration >= options.max_iterations) {
          controller.halt("iterations exhausted");
          server_.publishFeedback(feedback);
          return stop("no convergence in " + std::to_string(iteration) + " registrations (max_iterations)");
        }
        if (step.reregister) {  // servo/distance_from_motion: no move, a new image, without the views before it
          ROS_INFO("toolpoint_servo: %s", step.reason.c_str());
          chain_->reset();
          server_.publishFeedback(feedback);
          settled = image_msg->header.stamp;
          continue;
        }
        if (step.probe) {  // the move measures the distance against this view, whatever its registration
          ROS_INFO("toolpoint_servo: %s", step.reason.c_str());
          chain_->measureFrom(*image, prior.query_to_reference);
        } else if (!registration.ok()) {  // tolerated (servo/max_failed_registrations): no move, a new image
          ROS_WARN("toolpoint_servo: %s; trying a new image", failed_registration.c_str());
          server_.publishFeedback(feedback);
          settled = image_msg->header.stamp;
          continue;
        }
        feedback.camera_move = glue::toTransformMsg(step.delta);
        const auto sent = command(step.delta, header, feedback);
        server_.publishFeedback(feedback);
        if (!sent) return stop(sent.error());
        if (server_.isPreemptRequested()) {
          halt();
          return finish(false, "preempted during move " + std::to_string(iteration), true);
        }
        settled = *sent;
      }
    } catch (const std::exception& e) {
      stop(std::string("internal error: ") + e.what());
    }
  }

  /// Sends the camera move as the configured command; the time after which images show its result.
  pp::Result<ros::Time> command(const pp::Pose& delta, const std_msgs::Header& image,
                                pp::ServoToTargetFeedback& feedback) {
    using R = pp::Result<ros::Time>;
    if (cfg_.command_type == "twist") {
      geometry_msgs::TwistStamped twist;
      twist.header.frame_id = image.frame_id;
      twist.header.stamp = ros::Time::now();
      twist.twist = glue::toTwistMsg(delta, cfg_.command_period_s);
      feedback.twist_command = twist;
      twist_pub_.publish(twist);
      const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(cfg_.command_period_s);
      while (ros::WallTime::now() < until && !server_.isPreemptRequested() && ros::ok())
        ros::WallDuration(0.002).sleep();
      halt();
      return R::success(ros::Time::now() + ros::Duration(cfg_.settle_s));
    }
    const auto T_base_cam =
        glue::lookupTransform(tf_, cfg_.arm_base_frame, image.frame_id, image.stamp, ros::Duration(cfg_.tf_timeout_s));
    if (!T_base_cam) return R::failure("cannot place the setpoint: " + T_base_cam.error());
    const auto T_cam_toolpoint = glue::lookupTransform(tf_, image.frame_id, cfg_.toolpoint_frame, ros::Time(0),
                                                       ros::Duration(cfg_.tf_timeout_s));
    if (!T_cam_toolpoint) return R::failure("cannot place the setpoint: " + T_cam_toolpoint.error());
    geometry_msgs::PoseStamped setpoint;
    setpoint.header.frame_id = cfg_.arm_base_frame;
    setpoint.header.stamp = ros::Time::now();
    setpoint.pose = glue::toPoseMsg(*T_base_cam * delta * *T_cam_toolpoint);
    feedback.pose_command = setpoint;
    pose_pub_.publish(setpoint);
    last_setpoint_ = setpoint;
    return R::success(setpoint.header.stamp + ros::Duration(cfg_.settle_s));
  }

  /// Stops the arm: a zero twist; or, for pose setpoints, the goal's last setpoint again (the arm
  /// finishes the step it was given, of at most the controller's largest move, and stays there:
  /// the pose tf shows may predate that setpoint's arrival, and holding it would send the arm
  /// back), else the toolpoint's current pose.
  void halt() {
    if (cfg_.command_type == "twist") {
      geometry_msgs::TwistStamped zero;
      zero.header.stamp = ros::Time::now();
      zero.header.frame_id = cfg_.toolpoint_camera_frame;
      twist_pub_.publish(zero);
      return;
    }
    if (last_setpoint_) {
      last_setpoint_->header.stamp = ros::Time::now();
      pose_pub_.publish(*last_setpoint_);
      return;
    }
    // Where the toolpoint is now, not the latest transform received.
    auto T = glue::lookupTransform(tf_, cfg_.arm_base_frame, cfg_.toolpoint_frame, ros::Time::now(),
                                   ros::Duration(cfg_.tf_timeout_s));
    if (!T) {
      ROS_ERROR("toolpoint_servo: cannot hold the toolpoint where it is: %s", T.error().c_str());
      return;
    }
    geometry_msgs::PoseStamped hold;
    hold.header.stamp = ros::Time::now();
    hold.header.frame_id = cfg_.arm_base_frame;
    hold.pose = glue::toPoseMsg(*T);
    pose_pub_.publish(hold);
  }

  /// The context image with the target region (green), the searched crop (grey) and the current
  /// view's footprint by this registration (yellow, red when it failed).
  void publishOverlay(const Run& run, const tp::Registration& reg, const tp::PixelRect& crop, int iteration) {
    if (!cfg_.publish_overlay || overlay_pub_.getNumSubscribers() == 0) return;
    cv::Mat canvas;
    if (run.context.channels() == 1)
      cv::cvtColor(run.context, canvas, cv::COLOR_GRAY2BGR);
    else
      canvas = run.context.clone();
    const int thick = std::max(1, canvas.cols / 400);
    cv::rectangle(canvas, cv::Rect(crop.x, crop.y, crop.width, crop.height), cv::Scalar(160, 160, 160), thick);
    cv::rectangle(canvas, cv::Rect(run.roi.x, run.roi.y, run.roi.width, run.roi.height), cv::Scalar(0, 220, 0),
                  2 * thick);
    const double w = run.tool_camera->width() - 0.5, h = run.tool_camera->height() - 0.5;
    std::vector<cv::Point> footprint;
    for (const cv::Point2d c :
         {cv::Point2d(-0.5, -0.5), cv::Point2d(w, -0.5), cv::Point2d(w, h), cv::Point2d(-0.5, h)}) {
      const cv::Point2d p = reg.query_to_reference.apply(c);
      footprint.emplace_back(static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y)));
    }
    const cv::Scalar colour = reg.ok() ? cv::Scalar(0, 220, 255) : cv::Scalar(0, 0, 255);
    cv::polylines(canvas, footprint, true, colour, 2 * thick);
    cv::putText(canvas, "iteration " + std::to_string(iteration) + ": " + tp::toString(reg.status),
                cv::Point(10, 30 * thick), cv::FONT_HERSHEY_SIMPLEX, 0.8 * thick, colour, thick);
    overlay_pub_.publish(glue::toImageMsg(canvas, sensor_msgs::image_encodings::BGR8, run.context_header));
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!info_)
      stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, "no camera_info received yet on " + info_sub_.getTopic());
    else if (activity_.inputs() == 0)
      stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, "no image received yet on " + image_sub_.getTopic());
    else if (server_.isActive())
      stat.summary(diagnostic_msgs::DiagnosticStatus::OK, "servoing: " + last_state_);
    else
      stat.summary(diagnostic_msgs::DiagnosticStatus::OK,
                   last_message_.empty() ? "waiting for a goal" : "idle; last goal: " + last_message_);
    stat.add("state", server_.isActive() ? "servoing: " + last_state_ : std::string("waiting for a goal"));
    activity_.addTo(stat);  // inputs: toolpoint images; processing: registrations
    stat.add("images received", activity_.inputs());
    stat.add("registrations", registrations_);
    stat.add("goals succeeded", succeeded_);
    stat.add("goals failed", failed_);
    stat.add("registration method", cfg_.registration.method);
    stat.add("command type", cfg_.command_type);
  }

  tp::ToolpointServoConfig cfg_;
  std::unique_ptr<tp::Registrar> registrar_;  // used by the action's thread only
  std::unique_ptr<tp::ViewChain> chain_;      // likewise
  image_transport::ImageTransport it_;
  image_transport::Subscriber image_sub_;
  ros::Subscriber info_sub_;
  ros::Publisher pose_pub_, twist_pub_, registration_pub_, error_pub_;
  std::optional<geometry_msgs::PoseStamped> last_setpoint_;  ///< the running goal's last pose setpoint
  image_transport::Publisher overlay_pub_;
  // The camera's pose is looked up at the registered image's stamp: a registration whose scale
  // search fails at every hypothesis can take longer than tf2's default 10 s of history.
  tf2_ros::Buffer tf_{ros::Duration(120)};
  tf2_ros::TransformListener listener_;
  diagnostic_updater::Updater diagnostics_;
  ros::Timer diagnostics_timer_;
  Server server_;

  std::mutex mutex_;  // guards what follows (callbacks vs the action's thread)
  sensor_msgs::ImageConstPtr image_;
  sensor_msgs::CameraInfoConstPtr info_;
  long registrations_ = 0, succeeded_ = 0, failed_ = 0;
  std::string last_message_, last_state_;
  glue::Activity activity_;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "toolpoint_servo");
  return glue::runNode([] {
    ToolpointServoNode node(ros::NodeHandle(), ros::NodeHandle("~"));
    ros::spin();
  });
}

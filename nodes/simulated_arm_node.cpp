// simulated_arm: a simulated arm with a toolpoint camera over a rock surface (world::SimulatedArm),
// for the toolpoint servo's tests and demo. Takes toolpoint commands (toolpoint_setpoint:
// PoseStamped of the toolpoint in arm_base, applied at once; toolpoint_twist: TwistStamped in the
// toolpoint camera frame, followed from its stamp until renewed, zeroed or timed out), clipped to the
// workspace; publishes the toolpoint camera (toolpoint_camera/image_raw + camera_info, after each
// move and at image_rate_hz), the context camera (mast_camera/image_raw + camera_info, latched),
// tf arm_base -> toolpoint (with the configured calibration error), the static arm_base -> context
// camera (and toolpoint -> toolpoint camera with camera_mount_source config), and the true
// toolpoint camera pose on ~ground_truth/toolpoint_camera_pose.
#include <algorithm>
#include <optional>

#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TwistStamped.h>
#include <image_transport/image_transport.h>
#include <ros/ros.h>
#include <sensor_msgs/image_encodings.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>
#include <tf2_ros/transform_listener.h>

#include "planetary_perception/ros/conversions.h"
#include "planetary_perception/ros/param_loader.h"
#include "planetary_perception/ros/tf_lookup.h"
#include "planetary_perception/world/simulated_arm_node_config.h"

namespace pp = planetary_perception;
namespace glue = planetary_perception::glue;
namespace enc = sensor_msgs::image_encodings;

namespace {

constexpr double kDeg = M_PI / 180.0;

class SimulatedArmNode {
 public:
  SimulatedArmNode(ros::NodeHandle nh, ros::NodeHandle pnh)
      : cfg_(glue::loadConfig<pp::world::SimulatedArmNodeConfig>(pnh)), it_(nh) {
    auto arm = pp::world::SimulatedArm::create(cfg_.arm);
    if (!arm) throw pp::ConfigError(arm.error());
    arm_ = std::move(arm.value());
    const pp::Pose start = pp::world::SimulatedArm::downLooking(cfg_.start_xyz_m.x(), cfg_.start_xyz_m.y(),
                                                                cfg_.start_xyz_m.z(), cfg_.start_roll_deg * kDeg);
    if (!arm_->setToolPose(start)) ROS_WARN("simulated_arm: the start pose was clipped to the workspace");
    mountCamera(pnh);

    tool_pub_ = it_.advertiseCamera("toolpoint_camera/image_raw", 2);
    // Plain latched publishers: image_transport sends only to subscribers present at publish time,
    // so it cannot latch the one context image for a client that connects later.
    context_image_pub_ = nh.advertise<sensor_msgs::Image>("mast_camera/image_raw", 1, true);
    context_info_pub_ = nh.advertise<sensor_msgs::CameraInfo>("mast_camera/camera_info", 1, true);
    truth_pub_ = pnh.advertise<geometry_msgs::PoseStamped>("ground_truth/toolpoint_camera_pose", 1, true);
    std_msgs::Header header;
    header.stamp = ros::Time::now();
    header.frame_id = cfg_.context_camera_frame;
    const ros::WallTime render_start = ros::WallTime::now();
    context_image_pub_.publish(glue::toImageMsg(arm_->renderContext(), enc::BGR8, header));
    context_info_pub_.publish(glue::toCameraInfoMsg(arm_->contextCamera().toCameraInfo("context"), header));
    ROS_INFO("simulated_arm: context image %dx%d rendered in %.2f s", arm_->contextCamera().width(),
             arm_->contextCamera().height(), (ros::WallTime::now() - render_start).toSec());

    setpoint_sub_ = nh.subscribe("toolpoint_setpoint", 5, &SimulatedArmNode::onSetpoint, this);
    twist_sub_ = nh.subscribe("toolpoint_twist", 5, &SimulatedArmNode::onTwist, this);
    publishPose(ros::Time::now());
    tf_timer_ = nh.createTimer(ros::Duration(1.0 / cfg_.tf_rate_hz), [this](const ros::TimerEvent&) {
      const ros::Time now = ros::Time::now();
      bool stopped = false;
      if (twist_ && (now - twist_->start).toSec() > cfg_.twist_timeout_s) {
        ROS_WARN("simulated_arm: no twist for %.1f s (twist_timeout_s): stopping", cfg_.twist_timeout_s);
        stopped = stopTwist(twist_->start + ros::Duration(cfg_.twist_timeout_s));
      } else if (twist_) {
        moveTo(twistPose(now));
      }
      publishPose(now);
      if (stopped && cfg_.publish_after_move) publishImage();
    });
    image_timer_ =
        nh.createTimer(ros::Duration(1.0 / cfg_.image_rate_hz), [this](const ros::TimerEvent&) { publishImage(); });
    ROS_INFO("simulated_arm: toolpoint camera %dx%d on %s, %s light, commands on %s and %s", arm_->toolCamera().width(),
             arm_->toolCamera().height(), tool_pub_.getTopic().c_str(), cfg_.light.c_str(),
             setpoint_sub_.getTopic().c_str(), twist_sub_.getTopic().c_str());
  }

 private:
  /// The toolpoint -> camera mount: published from the configuration, or taken from tf.
  void mountCamera(const ros::NodeHandle& pnh) {
    std::vector<geometry_msgs::TransformStamped> statics{glue::toTransformStamped(
        arm_->contextPose(), cfg_.arm_base_frame, cfg_.context_camera_frame, ros::Time::now())};
    if (cfg_.camera_mount_source == "config") {
      statics.push_back(glue::toTransformStamped(cfg_.T_toolpoint_camera, cfg_.toolpoint_frame,
                                                 cfg_.toolpoint_camera_frame, ros::Time::now()));
    } else {
      tf2_ros::Buffer buffer;
      tf2_ros::TransformListener listener(buffer);
      const auto mount = glue::lookupTransform(buffer, cfg_.toolpoint_frame, cfg_.toolpoint_camera_frame, ros::Time(0),
                                               ros::Duration(10.0));
      if (!mount)
        throw pp::ConfigError("parameter '" + pnh.resolveName("camera_mount_source") + "' is tf: " + mount.error());
      cfg_.T_toolpoint_camera = *mount;
    }
    static_broadcaster_.sendTransform(statics);
  }

  void onSetpoint(const geometry_msgs::PoseStampedConstPtr& m) {
    const std::string& topic = setpoint_sub_.getTopic();
    if (!m->header.frame_id.empty() && m->header.frame_id != cfg_.arm_base_frame) {
      ROS_ERROR_THROTTLE(2.0, "simulated_arm: dropping the setpoint on %s (stamp %.3f): frame '%s', not '%s'",
                         topic.c_str(), m->header.stamp.toSec(), m->header.frame_id.c_str(),
                         cfg_.arm_base_frame.c_str());
      return;
    }
    if (const auto ok = glue::checkPoseMsg(m->pose); !ok) {
      ROS_ERROR_THROTTLE(2.0, "simulated_arm: dropping the setpoint on %s (stamp %.3f): %s", topic.c_str(),
                         m->header.stamp.toSec(), ok.error().c_str());
      return;
    }
    const ros::Time now = ros::Time::now();
    stopTwist(commandTime(m->header));
    // tf shows T_true * T_error: the setpoint is where tf must show the toolpoint.
    const pp::Pose T_true = glue::toPose(m->pose) * cfg_.T_calibration_error.inverse() * cfg_.T_toolpoint_camera;
    if (!arm_->setToolPose(T_true))
      ROS_WARN_THROTTLE(2.0, "simulated_arm: the setpoint on %s was clipped to the workspace", topic.c_str());
    publishPose(now);
    if (cfg_.publish_after_move) publishImage();
  }

  void onTwist(const geometry_msgs::TwistStampedConstPtr& m) {
    if (!m->header.frame_id.empty() && m->header.frame_id != cfg_.toolpoint_camera_frame) {
      ROS_ERROR_THROTTLE(2.0, "simulated_arm: dropping the twist on %s (stamp %.3f): frame '%s', not '%s'",
                         twist_sub_.getTopic().c_str(), m->header.stamp.toSec(), m->header.frame_id.c_str(),
                         cfg_.toolpoint_camera_frame.c_str());
      return;
    }
    const auto& l = m->twist.linear;
    const auto& a = m->twist.angular;
    const bool zero = l.x == 0 && l.y == 0 && l.z == 0 && a.x == 0 && a.y == 0 && a.z == 0;
    const ros::Time t = commandTime(m->header);
    const bool stopped = stopTwist(t) && zero;
    if (!zero) twist_ = Twist{m->twist, arm_->toolPose(), t};
    publishPose(ros::Time::now());
    if (stopped && cfg_.publish_after_move) publishImage();
  }

  /// When a command takes effect: its stamp (when it was sent: the callback may run late, after a
  /// render), or now when unstamped; never before the running twist began.
  ros::Time commandTime(const std_msgs::Header& header) const {
    ros::Time t = header.stamp.isZero() ? ros::Time::now() : header.stamp;
    if (twist_ && t < twist_->start) t = twist_->start;
    return t;
  }

  /// Where the running twist has taken the camera at t: T_start * exp(twist (t - start)).
  pp::Pose twistPose(const ros::Time& t) const {
    return twist_->T_start * glue::toPose(twist_->twist, std::max(0.0, (t - twist_->start).toSec()));
  }

  void moveTo(const pp::Pose& T_base_cam) {
    if (!arm_->setToolPose(T_base_cam))
      ROS_WARN_THROTTLE(2.0, "simulated_arm: the twist was clipped at the workspace's edge");
  }

  /// Ends the running twist where it has taken the camera at t; false when none was running.
  bool stopTwist(const ros::Time& t) {
    if (!twist_) return false;
    moveTo(twistPose(t));
    twist_.reset();
    return true;
  }

  /// tf arm_base -> toolpoint as the arm's calibration sees it, and the true camera pose.
  void publishPose(const ros::Time& stamp) {
    const pp::Pose T_base_cam = arm_->toolPose();
    const pp::Pose T_published = T_base_cam * cfg_.T_toolpoint_camera.inverse() * cfg_.T_calibration_error;
    broadcaster_.sendTransform(glue::toTransformStamped(T_published, cfg_.arm_base_frame, cfg_.toolpoint_frame, stamp));
    geometry_msgs::PoseStamped truth;
    truth.header.stamp = stamp;
    truth.header.frame_id = cfg_.arm_base_frame;
    truth.pose = glue::toPoseMsg(T_base_cam);
    truth_pub_.publish(truth);
  }

  /// Renders and publishes the toolpoint camera's view, stamped when its pose was read.
  void publishImage() {
    std_msgs::Header header;
    header.stamp = ros::Time::now();
    header.frame_id = cfg_.toolpoint_camera_frame;
    const cv::Mat image = arm_->renderTool();
    tool_pub_.publish(glue::toImageMsg(image, enc::MONO8, header),
                      glue::toCameraInfoMsg(arm_->toolCamera().toCameraInfo("toolpoint"), header));
  }

  pp::world::SimulatedArmNodeConfig cfg_;
  std::unique_ptr<pp::world::SimulatedArm> arm_;
  image_transport::ImageTransport it_;
  image_transport::CameraPublisher tool_pub_;
  ros::Publisher context_image_pub_, context_info_pub_, truth_pub_;
  ros::Subscriber setpoint_sub_, twist_sub_;
  tf2_ros::TransformBroadcaster broadcaster_;
  tf2_ros::StaticTransformBroadcaster static_broadcaster_;
  ros::Timer tf_timer_, image_timer_;
  // One thread (ros::spin) runs every callback: the arm needs no lock.
  /// The running twist: the camera follows T_start * exp(twist (t - start)) exactly, whenever the
  /// callbacks run.
  struct Twist {
    geometry_msgs::Twist twist;
    pp::Pose T_start;
    ros::Time start;
  };
  std::optional<Twist> twist_;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "simulated_arm");
  return glue::runNode([] {
    SimulatedArmNode node(ros::NodeHandle(), ros::NodeHandle("~"));
    ros::spin();
  });
}

// toolpoint_servo against simulated_arm, with a real master, topics and tf: from a start pose
// 0.6 m over the rock, ~servo_to_target brings the toolpoint camera onto a region of the context
// image, by pose setpoints and (a second pair in namespace twist) by twists on a target pixel,
// within the stopping criteria by its own estimate and within millimetres of the truth (the
// simulated arm's true camera pose against the region's surface points); ~registration, ~error,
// ~overlay and the feedback follow every iteration; goals with a wrong encoding, a region or
// pixel outside the image, a mismatched camera_info or a bad distance are aborted naming the
// problem without moving the arm, and so is a goal whose registration fails (with its reason); a
// servo without camera_info aborts naming the topic; a cancelled goal is preempted and the arm
// holds still.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>
#include <mutex>
#include <thread>

#include <actionlib/client/simple_action_client.h>
#include <diagnostic_msgs/DiagnosticArray.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TwistStamped.h>
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <ros/topic.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <tf2_ros/transform_listener.h>

#include "planetary_perception/Registration2D.h"
#include "planetary_perception/ServoError.h"
#include "planetary_perception/ServoToTargetAction.h"
#include "planetary_perception/ros/conversions.h"
#include "planetary_perception/ros/tf_lookup.h"
#include "planetary_perception/toolpoint_servoing/servo_geometry.h"
#include "planetary_perception/world/simulated_arm.h"

namespace pp = planetary_perception;
namespace tp = planetary_perception::toolpoint;
using Client = actionlib::SimpleActionClient<pp::ServoToTargetAction>;
using State = actionlib::SimpleClientGoalState;

namespace {

constexpr double kDeg = M_PI / 180.0;

tf2_ros::Buffer& tfBuffer() {
  static tf2_ros::Buffer buffer;
  static tf2_ros::TransformListener listener(buffer);
  return buffer;
}

template <typename M>
M latest(const std::string& topic, double timeout_s = 60) {
  const auto m = ros::topic::waitForMessage<M>(topic, ros::Duration(timeout_s));
  if (!m) ADD_FAILURE() << "nothing on " << topic << " within " << timeout_s << " s";
  return m ? *m : M();
}

/// One simulated arm and the servo that drives it; prefix "" or "twist/".
struct Rig {
  explicit Rig(const std::string& prefix, const std::string& frame_prefix = "")
      : ns(prefix), frames(frame_prefix), client(prefix + "toolpoint_servo/servo_to_target", true) {
    ros::NodeHandle nh;
    setpoint = nh.advertise<geometry_msgs::PoseStamped>(prefix + "toolpoint_setpoint", 1);
    registrations = nh.subscribe<pp::Registration2D>(prefix + "toolpoint_servo/registration", 50,
                                                     [this](const pp::Registration2DConstPtr& m) {
                                                       std::lock_guard<std::mutex> lock(mutex);
                                                       registration_msgs.push_back(*m);
                                                     });
    errors =
        nh.subscribe<pp::ServoError>(prefix + "toolpoint_servo/error", 50, [this](const pp::ServoErrorConstPtr& m) {
          std::lock_guard<std::mutex> lock(mutex);
          error_msgs.push_back(*m);
        });
    // Kept as it comes: a simulated arm with image_rate_hz 0 publishes the toolpoint camera only after moves.
    tool_infos = nh.subscribe<sensor_msgs::CameraInfo>(prefix + "toolpoint_camera/camera_info", 2,
                                                       [this](const sensor_msgs::CameraInfoConstPtr& m) {
                                                         std::lock_guard<std::mutex> lock(mutex);
                                                         tool_info = *m;
                                                       });
    overlays = nh.subscribe<sensor_msgs::Image>(prefix + "toolpoint_servo/overlay", 2,
                                                [this](const sensor_msgs::ImageConstPtr& m) {
                                                  std::lock_guard<std::mutex> lock(mutex);
                                                  overlay = *m;
                                                });
    EXPECT_TRUE(client.waitForServer(ros::Duration(60))) << ns << "toolpoint_servo/servo_to_target";
    context_image = latest<sensor_msgs::Image>(prefix + "mast_camera/image_raw");
    context_info = latest<sensor_msgs::CameraInfo>(prefix + "mast_camera/camera_info");
  }

  pp::ServoToTargetGoal goal() const {
    pp::ServoToTargetGoal g;
    g.context_image = context_image;
    g.context_camera_info = context_info;
    return g;
  }

  pp::Pose truth() {
    return pp::glue::toPose(
        latest<geometry_msgs::PoseStamped>(ns + "simulated_arm/ground_truth/toolpoint_camera_pose").pose);
  }

  /// Puts the toolpoint camera looking down from (x, y, height) with a roll, through a setpoint.
  void place(double x_m, double y_m, double height_m, double roll_rad) {
    const auto mount = pp::glue::lookupTransform(
        tfBuffer(), frames + "toolpoint", frames + "toolpoint_camera_optical_frame", ros::Time(0), ros::Duration(10));
    ASSERT_TRUE(mount.ok()) << mount.error();
    const pp::Pose T_base_cam = pp::world::SimulatedArm::downLooking(x_m, y_m, height_m, roll_rad);
    geometry_msgs::PoseStamped m;
    m.header.stamp = ros::Time::now();
    m.header.frame_id = frames + "arm_base";
    m.pose = pp::glue::toPoseMsg(T_base_cam * mount->inverse());
    const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(10);
    while (setpoint.getNumSubscribers() == 0 && ros::WallTime::now() < until) ros::WallDuration(0.05).sleep();
    setpoint.publish(m);
    while (ros::WallTime::now() < until) {
      if ((truth().translation() - T_base_cam.translation()).norm() < 1e-6) break;
      ros::WallDuration(0.05).sleep();
    }
    EXPECT_LT((truth().translation() - T_base_cam.translation()).norm(), 1e-6) << "the arm did not reach the start";
    std::lock_guard<std::mutex> lock(mutex);
    registration_msgs.clear(), error_msgs.clear();
  }

  /// The true error of the arm's camera now against a region of the context image.
  tp::TrueTargetError trueError(const sensor_msgs::RegionOfInterest& roi) {
    const auto T_base_context = pp::glue::lookupTransform(
        tfBuffer(), frames + "arm_base", context_image.header.frame_id, ros::Time(0), ros::Duration(5));
    EXPECT_TRUE(T_base_context.ok()) << T_base_context.error();
    const auto context = pp::PinholeCamera::fromCameraInfo(pp::glue::toCameraInfo(context_info));
    if (!T_base_context || !context) return {};
    sensor_msgs::CameraInfo info;
    {
      std::lock_guard<std::mutex> lock(mutex);
      info = tool_info;
    }
    const auto tool = pp::PinholeCamera::fromCameraInfo(pp::glue::toCameraInfo(info));
    if (!tool) {
      ADD_FAILURE() << "no camera_info on " << ns << "toolpoint_camera/camera_info: " << tool.error();
      return {};
    }
    const tp::PixelRect r{static_cast<int>(roi.x_offset), static_cast<int>(roi.y_offset), static_cast<int>(roi.width),
                          static_cast<int>(roi.height)};
    const auto e = tp::trueTargetError(*T_base_context, *context, truth(), *tool, r);
    EXPECT_TRUE(e.ok()) << e.error();
    return e.ok() ? *e : tp::TrueTargetError{};
  }

  struct Outcome {
    State state{State::LOST};
    pp::ServoToTargetResult result;
    std::vector<pp::ServoToTargetFeedback> feedback;
  };
  Outcome run(const pp::ServoToTargetGoal& goal, double timeout_s = 90) {
    Outcome out;
    // Shared with the callback, which a spinner thread may still run after this returns.
    struct Received {
      std::mutex m;
      std::vector<pp::ServoToTargetFeedback> feedback;
    };
    const auto received = std::make_shared<Received>();
    client.sendGoal(goal, Client::SimpleDoneCallback(), Client::SimpleActiveCallback(),
                    [received](const pp::ServoToTargetFeedbackConstPtr& f) {
                      std::lock_guard<std::mutex> lock(received->m);
                      received->feedback.push_back(*f);
                    });
    EXPECT_TRUE(client.waitForResult(ros::Duration(timeout_s))) << "no result within " << timeout_s << " s";
    out.state = client.getState();
    if (client.getResult()) out.result = *client.getResult();
    // Feedback and result travel on separate topics, so the last feedback (one per registration)
    // may come after the result; the goal is tracked until it does, or for 5 s.
    const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(5);
    auto pending = [&] {
      std::lock_guard<std::mutex> lock(received->m);
      return received->feedback.size() < out.result.iterations;
    };
    while (pending() && ros::WallTime::now() < until) ros::WallDuration(0.01).sleep();
    client.stopTrackingGoal();
    std::lock_guard<std::mutex> lock(received->m);
    out.feedback = received->feedback;
    return out;
  }

  std::string ns, frames;
  Client client;
  ros::Publisher setpoint;
  ros::Subscriber registrations, errors, overlays, tool_infos;
  sensor_msgs::Image context_image;
  sensor_msgs::CameraInfo context_info, tool_info;
  std::mutex mutex;
  std::vector<pp::Registration2D> registration_msgs;
  std::vector<pp::ServoError> error_msgs;
  sensor_msgs::Image overlay;
};

Rig& poseRig() {
  static Rig rig("");
  return rig;
}

sensor_msgs::RegionOfInterest roi(int x, int y, int w, int h) {
  sensor_msgs::RegionOfInterest r;
  r.x_offset = x, r.y_offset = y, r.width = w, r.height = h;
  return r;
}

void printOutcome(const std::string& what, const Rig::Outcome& o, const tp::TrueTargetError& t) {
  const auto& e = o.result.final_error;
  std::printf(
      "%s: %s after %u registrations: %s\n  estimated: scale %+.2f %%, rotation %+.2f deg, translation %.1f px (%.1f "
      "mm) at %.3f m\n  true: centre %.1f mm, corners %.1f px, scale %+.2f %%, rotation %+.2f deg, distance %.3f m\n",
      what.c_str(), o.state.toString().c_str(), o.result.iterations, o.result.message.c_str(), 100 * e.scale_error,
      e.rotation_error_rad / kDeg, e.translation_error_px, 1e3 * e.translation_error_m, e.distance_m, 1e3 * t.centre_m,
      t.corner_px, 100 * t.scale_error, t.rotation_rad / kDeg, t.distance_m);
}

/// The stopping criteria (config/toolpoint_servo.yaml, ideal light) by the servo's own estimate,
/// and the truth within what those criteria and a registration's error allow.
void expectOnTarget(const Rig::Outcome& o, const tp::TrueTargetError& t) {
  const auto& e = o.result.final_error;
  EXPECT_LT(std::abs(e.scale_error), 0.01);
  EXPECT_LT(std::abs(e.rotation_error_rad), 1.0 * kDeg);
  EXPECT_LT(e.translation_error_px, 5.0);
  EXPECT_LT(t.centre_m, 0.006);
  EXPECT_LT(std::abs(t.scale_error), 0.03);
  EXPECT_LT(std::abs(t.rotation_rad), 2.0 * kDeg);
  EXPECT_LT(t.corner_px, 15.0);
}

}  // namespace

TEST(ToolpointServoNode, PoseSetpointsBringTheCameraOntoTheRegion) {
  Rig& rig = poseRig();
  rig.place(0.06, -0.05, 0.6, 10 * kDeg);
  pp::ServoToTargetGoal goal = rig.goal();
  goal.roi = roi(344, 268, 192, 144);
  const auto o = rig.run(goal);
  const auto truth = rig.trueError(goal.roi);
  printOutcome("pose setpoints onto an ROI", o, truth);
  ASSERT_EQ(o.state, State::SUCCEEDED) << o.result.message;
  EXPECT_TRUE(o.result.success);
  EXPECT_NE(o.result.message.find("reached the target"), std::string::npos) << o.result.message;
  expectOnTarget(o, truth);
  EXPECT_EQ(o.result.roi.x_offset, 344u);
  EXPECT_EQ(o.result.roi.width, 192u);
  ASSERT_GE(o.result.iterations, 2u);  // the first move, then at least one check
  EXPECT_EQ(o.result.final_registration.status, pp::Registration2D::SUCCESS);
  EXPECT_TRUE(o.result.final_registration.matched);
  EXPECT_EQ(o.result.final_registration.header.frame_id, rig.context_image.header.frame_id);
  EXPECT_EQ(o.result.final_error.header.frame_id, "toolpoint_camera_optical_frame");
  EXPECT_NEAR(o.result.final_error.distance_m, 0.3, 0.01);  // the ROI is the footprint from 0.3 m

  // Feedback, ~registration and ~error once per registration; a setpoint after each but the last.
  ASSERT_EQ(o.feedback.size(), o.result.iterations);
  EXPECT_EQ(o.feedback.front().state, "initial");
  EXPECT_EQ(o.feedback.back().state, "succeeded");
  for (std::size_t i = 0; i + 1 < o.feedback.size(); ++i) {
    EXPECT_EQ(o.feedback[i].iteration, i + 1);
    EXPECT_EQ(o.feedback[i].pose_command.header.frame_id, "arm_base") << i;
    EXPECT_TRUE(o.feedback[i].twist_command.header.frame_id.empty()) << i;
  }
  ros::WallDuration(0.5).sleep();
  std::lock_guard<std::mutex> lock(rig.mutex);
  EXPECT_EQ(rig.registration_msgs.size(), o.result.iterations);
  EXPECT_EQ(rig.error_msgs.size(), o.result.iterations);
  EXPECT_EQ(rig.overlay.encoding, "bgr8");
  EXPECT_EQ(rig.overlay.width, rig.context_image.width);
}

TEST(ToolpointServoNode, TwistsBringTheCameraOntoATargetPixel) {
  Rig rig("twist/", "twist/");
  rig.place(-0.05, 0.04, 0.55, -8 * kDeg);
  pp::ServoToTargetGoal goal = rig.goal();
  goal.target_u_px = 540, goal.target_v_px = 400;
  goal.context_distance_m = 1.5;
  const auto o = rig.run(goal);
  const auto truth = rig.trueError(o.result.roi);
  printOutcome("twists onto a target pixel", o, truth);
  ASSERT_EQ(o.state, State::SUCCEEDED) << o.result.message;
  expectOnTarget(o, truth);
  // The region about the pixel: the toolpoint camera's footprint from the standoff, (f_context /
  // 1.5 m) / (f_tool / 0.3 m) = 0.4 of its 480x360 image in the 960x720 context image.
  EXPECT_EQ(o.result.roi.width, 192u);
  EXPECT_EQ(o.result.roi.height, 144u);
  EXPECT_NEAR(o.result.roi.x_offset + 0.5 * o.result.roi.width - 0.5, 540, 1.0);
  EXPECT_NEAR(o.result.roi.y_offset + 0.5 * o.result.roi.height - 0.5, 400, 1.0);
  ASSERT_GE(o.feedback.size(), 3u);  // the probe, the first move, a check
  EXPECT_EQ(o.feedback.front().twist_command.header.frame_id, "twist/toolpoint_camera_optical_frame");
  EXPECT_TRUE(o.feedback.front().pose_command.header.frame_id.empty());
  // The first move is the distance probe: 0.1 m back along the optical axis, nothing else.
  const auto& probe = o.feedback.front().camera_move;
  EXPECT_NEAR(probe.translation.z, -0.1, 1e-9);
  EXPECT_NEAR(std::hypot(probe.translation.x, probe.translation.y), 0.0, 1e-9);
  EXPECT_NEAR(probe.rotation.w, 1.0, 1e-9);
}

TEST(ToolpointServoNode, BadGoalsAreAbortedNamingTheProblemAndTheArmStays) {
  Rig& rig = poseRig();
  rig.place(0.06, -0.05, 0.6, 10 * kDeg);
  const pp::Pose before = rig.truth();
  const auto expectAborted = [&](const pp::ServoToTargetGoal& goal, const std::vector<std::string>& words) {
    const auto o = rig.run(goal, 30);
    EXPECT_EQ(o.state, State::ABORTED) << o.result.message;
    EXPECT_FALSE(o.result.success);
    EXPECT_EQ(o.result.iterations, 0u);
    for (const auto& w : words) EXPECT_NE(o.result.message.find(w), std::string::npos) << o.result.message;
    std::printf("aborted as expected: %s\n", o.result.message.c_str());
  };
  pp::ServoToTargetGoal g = rig.goal();
  g.roi = roi(344, 268, 192, 144);
  g.context_image.encoding = "32FC1";
  g.context_image.step = g.context_image.width * 4;
  g.context_image.data.resize(g.context_image.step * g.context_image.height);
  expectAborted(g, {"context_image", "32FC1"});

  g = rig.goal();
  g.roi = roi(880, 600, 192, 144);
  expectAborted(g, {"roi", "not inside the 960x720 context image"});
  g.roi = roi(0, 0, 0, 0);
  g.target_u_px = -20, g.target_v_px = 100;
  expectAborted(g, {"target pixel", "outside"});
  g.target_u_px = 950, g.target_v_px = 100;  // inside, but its footprint is not
  expectAborted(g, {"target pixel", "not inside"});

  g = rig.goal();
  g.roi = roi(344, 268, 192, 144);
  g.context_camera_info.width = 1920;
  expectAborted(g, {"context_camera_info", "1920x720 but context_image is 960x720"});
  g = rig.goal();
  g.roi = roi(344, 268, 192, 144);
  g.context_distance_m = -1;
  expectAborted(g, {"context_distance_m"});
  EXPECT_LT((rig.truth().translation() - before.translation()).norm(), 1e-9) << "a bad goal moved the arm";
}

TEST(ToolpointServoNode, AFailedRegistrationAbortsWithItsReasonAndTheArmStays) {
  // A featureless context image: the first registration finds nothing to match.
  Rig& rig = poseRig();
  rig.place(0.06, -0.05, 0.6, 10 * kDeg);
  const pp::Pose before = rig.truth();
  pp::ServoToTargetGoal g = rig.goal();
  g.roi = roi(344, 268, 192, 144);
  std::fill(g.context_image.data.begin(), g.context_image.data.end(), 128);
  const auto o = rig.run(g, 60);
  std::printf("aborted as expected: %s\n", o.result.message.c_str());
  EXPECT_EQ(o.state, State::ABORTED);
  EXPECT_EQ(o.result.iterations, 1u);
  EXPECT_NE(o.result.message.find("registration 1 failed"), std::string::npos) << o.result.message;
  EXPECT_NE(o.result.final_registration.status, pp::Registration2D::SUCCESS);
  EXPECT_FALSE(o.result.final_registration.message.empty());
  ASSERT_EQ(o.feedback.size(), 1u);
  EXPECT_EQ(o.feedback[0].state, "failed");
  EXPECT_LT((rig.truth().translation() - before.translation()).norm(), 1e-9) << "a failed registration moved the arm";
}

TEST(ToolpointServoNode, WithoutCameraInfoAGoalIsAbortedNamingTheTopic) {
  // A servo whose toolpoint camera sends images but no camera_info (the .test remaps it).
  ros::NodeHandle nh;
  ros::Publisher images = nh.advertise<sensor_msgs::Image>("silent_camera/image_raw", 1);
  std::atomic<bool> stop{false};
  std::thread publisher([&] {
    sensor_msgs::Image m = latest<sensor_msgs::Image>("toolpoint_camera/image_raw");
    while (!stop) {
      m.header.stamp = ros::Time::now();
      images.publish(m);
      ros::WallDuration(0.1).sleep();
    }
  });
  // The goal goes out only once the node's diagnostics count an image: under load the image subscription
  // can take longer to connect than the node's 1 s wait for camera_info, which then rightly counts 0 images.
  std::atomic<bool> counted{false};
  ros::Subscriber diagnostics = nh.subscribe<diagnostic_msgs::DiagnosticArray>(
      "/diagnostics", 10, [&](const diagnostic_msgs::DiagnosticArrayConstPtr& array) {
        for (const auto& status : array->status) {
          if (status.name.rfind("toolpoint_servo_no_info:", 0) != 0) continue;
          for (const auto& kv : status.values)
            if (kv.key == "images received" && kv.value != "0") counted = true;
        }
      });
  const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(30);
  while (!counted && ros::WallTime::now() < until) ros::WallDuration(0.05).sleep();
  ASSERT_TRUE(counted) << "toolpoint_servo_no_info never counted an image on silent_camera/image_raw";
  Client client("toolpoint_servo_no_info/servo_to_target", true);
  ASSERT_TRUE(client.waitForServer(ros::Duration(30)));
  pp::ServoToTargetGoal g = poseRig().goal();
  g.roi = roi(344, 268, 192, 144);
  client.sendGoal(g);
  ASSERT_TRUE(client.waitForResult(ros::Duration(30)));
  stop = true;
  publisher.join();
  EXPECT_EQ(client.getState(), State::ABORTED);
  const std::string message = client.getResult()->message;
  std::printf("aborted as expected: %s\n", message.c_str());
  EXPECT_NE(message.find("no camera_info received on /silent_camera/camera_info"), std::string::npos) << message;
  EXPECT_EQ(message.find("(0 images"), std::string::npos) << "the images were not counted: " << message;
}

TEST(ToolpointServoNode, ACancelledGoalIsPreemptedAndTheArmHolds) {
  Rig& rig = poseRig();
  rig.place(0.06, -0.05, 0.6, 10 * kDeg);
  pp::ServoToTargetGoal goal = rig.goal();
  goal.roi = roi(344, 268, 192, 144);
  // Shared with the callback, which a spinner thread may still run after this test.
  const auto feedback = std::make_shared<std::atomic<int>>(0);
  rig.client.sendGoal(goal, Client::SimpleDoneCallback(), Client::SimpleActiveCallback(),
                      [feedback](const pp::ServoToTargetFeedbackConstPtr&) { ++*feedback; });
  const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(60);
  while (*feedback == 0 && ros::WallTime::now() < until) ros::WallDuration(0.01).sleep();
  ASSERT_GT(*feedback, 0) << "no feedback";
  rig.client.cancelGoal();
  ASSERT_TRUE(rig.client.waitForResult(ros::Duration(30)));
  EXPECT_EQ(rig.client.getState(), State::PREEMPTED);
  std::printf("preempted: %s\n", rig.client.getResult()->message.c_str());
  EXPECT_NE(rig.client.getResult()->message.find("preempted"), std::string::npos);
  // The step sent before the cancel may still be on its way to the arm.
  ros::WallDuration(0.5).sleep();
  const pp::Pose held = rig.truth();
  ros::WallDuration(2.0).sleep();
  EXPECT_LT((rig.truth().translation() - held.translation()).norm(), 1e-9) << "the arm moved after the cancel";
  rig.client.stopTrackingGoal();
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_toolpoint_servo");
  ros::AsyncSpinner spinner(2);
  spinner.start();
  tfBuffer();
  const int result = RUN_ALL_TESTS();
  spinner.stop();
  return result;
}

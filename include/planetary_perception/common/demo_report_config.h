// What the demo_report node waits for and prints (config/demo_report.yaml).
#pragma once

#include <string>
#include <vector>

#include "planetary_perception/common/config.h"

namespace planetary_perception {

struct DemoReportConfig {
  /// Frames that must appear in tf, printed relative to reference_frame.
  struct FrameGroup {
    std::string title;
    std::string reference_frame;
    std::vector<std::string> frames;
  };
  std::vector<FrameGroup> groups;
  std::vector<std::string> camera_info_topics;  ///< cameras whose calibration is printed
  /// Label images (mono8 class indices) whose class fractions are printed, with the class names.
  struct LabelTopic {
    std::string topic;
    std::vector<std::string> classes;
  };
  std::vector<LabelTopic> label_topics;
  /// TubeLocalization results: each tube printed beside the truth, the pose of its tf frame in
  /// ground_truth_frame (where the Fetch camera really is).
  struct TubeTopic {
    std::string topic;
    std::string ground_truth_frame;
  };
  std::vector<TubeTopic> tube_topics;
  /// SkylineFix topics: the first accepted fix printed with its position and heading errors
  /// against ground_truth_frame (the camera's true pose on the DEM: x, y and yaw = heading),
  /// waiting at most timeout_s for it (the localization builds its database at start-up).
  struct SkylineTopic {
    std::string topic;
    std::string ground_truth_frame;
    double timeout_s = 90.0;
  };
  std::vector<SkylineTopic> skyline_topics;
  /// ServoToTarget goals sent to a toolpoint servo: the context image and camera_info from
  /// context_camera's (latched) topics, the region roi ([x, y, width, height] px) or, empty, the
  /// target pixel; the result printed with its estimated errors and the true ones (the simulated
  /// arm's ground_truth toolpoint camera pose against the region's surface points, the plane z = 0
  /// of the ground truth's frame); a goal that does not succeed within timeout_s fails the demo.
  struct ServoGoal {
    std::string action;                 ///< e.g. toolpoint_servo/servo_to_target
    std::string context_camera;         ///< <context_camera>/image_raw and <context_camera>/camera_info
    std::string toolpoint_camera_info;  ///< the toolpoint camera's camera_info topic
    std::string ground_truth;           ///< geometry_msgs/PoseStamped: the true toolpoint camera pose
    std::vector<int> roi;               ///< [x, y, width, height] [px]; empty: target_px
    std::vector<double> target_px;      ///< [u, v] [px]
    double timeout_s = 120.0;
  };
  std::vector<ServoGoal> servo_goals;
  /// Stereo SLAM on a replayed sequence: the odometry (nav_msgs/Odometry of the base in the SLAM's
  /// map, which is the base's first pose) against the sequence's ground truth
  /// (geometry_msgs/PoseStamped of the base), both collected from the start; printed when the
  /// odometry of the last ground-truth stamp has arrived, or after timeout_s: the errors relative
  /// to the first pose tracked. No odometry in time fails the demo.
  struct SlamTopic {
    std::string odometry;      ///< e.g. slam_demo/stereo_slam/odometry
    std::string ground_truth;  ///< e.g. slam_demo/ground_truth/base_pose
    std::string dense_points;  ///< optional, e.g. slam_demo/stereo_slam/dense_points: the dense map's size
    std::string node;          ///< optional, e.g. slam_demo/stereo_slam: its map files saved into output_dir
    double timeout_s = 180.0;
  };
  std::vector<SlamTopic> slam_topics;
  double timeout_s = 10.0;  ///< wait for each item at most this long [s]
  std::string output_dir;   ///< where the SLAMs' map files are written (empty: not written)

  static DemoReportConfig fromConfig(ConfigReader& r) {
    DemoReportConfig c;
    for (ConfigReader& g : r.list("groups", true)) {
      FrameGroup group;
      g.require("title", group.title, nonEmpty());
      g.require("reference_frame", group.reference_frame, frameId());
      g.require("frames", group.frames);
      if (group.frames.empty()) g.fail("frames", "must name at least one frame");
      for (std::size_t i = 0; i < group.frames.size(); ++i)
        if (auto problem = frameId()(group.frames[i])) g.fail("frames[" + std::to_string(i) + "]", *problem);
      c.groups.push_back(group);
    }
    if (c.groups.empty()) r.fail("groups", "must list at least one group");
    r.read("camera_info_topics", c.camera_info_topics);
    for (ConfigReader& l : r.list("label_topics")) {
      LabelTopic t;
      l.require("topic", t.topic, nonEmpty());
      l.require("classes", t.classes);
      if (t.classes.empty()) l.fail("classes", "must name at least one class");
      c.label_topics.push_back(t);
    }
    for (ConfigReader& t : r.list("tube_topics")) {
      TubeTopic topic;
      t.require("topic", topic.topic, nonEmpty());
      t.require("ground_truth_frame", topic.ground_truth_frame, frameId());
      c.tube_topics.push_back(topic);
    }
    for (ConfigReader& t : r.list("skyline_topics")) {
      SkylineTopic topic;
      t.require("topic", topic.topic, nonEmpty());
      t.require("ground_truth_frame", topic.ground_truth_frame, frameId());
      t.read("timeout_s", topic.timeout_s, positive<double>());
      c.skyline_topics.push_back(topic);
    }
    for (ConfigReader& t : r.list("servo_goals")) {
      ServoGoal goal;
      t.require("action", goal.action, nonEmpty());
      t.require("context_camera", goal.context_camera, nonEmpty());
      t.require("toolpoint_camera_info", goal.toolpoint_camera_info, nonEmpty());
      t.require("ground_truth", goal.ground_truth, nonEmpty());
      t.read("roi", goal.roi);
      if (!goal.roi.empty() &&
          (goal.roi.size() != 4 || goal.roi[0] < 0 || goal.roi[1] < 0 || goal.roi[2] <= 0 || goal.roi[3] <= 0))
        t.fail("roi", "must be [x, y, width, height] with x, y >= 0 and a positive size");
      t.read("target_px", goal.target_px, finiteVector(2));
      if (goal.roi.empty() == goal.target_px.empty()) t.fail("roi", "give either roi or target_px");
      t.read("timeout_s", goal.timeout_s, positive<double>());
      c.servo_goals.push_back(goal);
    }
    for (ConfigReader& t : r.list("slam_topics")) {
      SlamTopic topic;
      t.require("odometry", topic.odometry, nonEmpty());
      t.require("ground_truth", topic.ground_truth, nonEmpty());
      t.read("dense_points", topic.dense_points);
      t.read("node", topic.node);
      t.read("timeout_s", topic.timeout_s, positive<double>());
      c.slam_topics.push_back(topic);
    }
    r.read("timeout_s", c.timeout_s, positive<double>());
    r.read("output_dir", c.output_dir);
    return c;
  }
};

}  // namespace planetary_perception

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
  double timeout_s = 10.0;  ///< wait for each item at most this long [s]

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
    r.read("timeout_s", c.timeout_s, positive<double>());
    return c;
  }
};

}  // namespace planetary_perception

// Parameters of the toolpoint servo node (config/toolpoint_servo.yaml): the registration method
// and its options, the servo controller's gains and stopping criteria, and how the node turns the
// controller's camera moves into arm commands.
#pragma once

#include <cstdint>
#include <string>

#include "planetary_perception/common/config.h"
#include "planetary_perception/common/frames.h"
#include "planetary_perception/toolpoint_servoing/registration.h"
#include "planetary_perception/toolpoint_servoing/servo.h"
#include "planetary_perception/toolpoint_servoing/view_chain.h"

namespace planetary_perception::toolpoint {

struct ToolpointServoConfig {
  /// "pose": a geometry_msgs/PoseStamped setpoint of the toolpoint in arm_base per move;
  /// "twist": a geometry_msgs/TwistStamped in the toolpoint camera frame held for command_period_s.
  std::string command_type = "pose";
  double command_period_s = 1.0;  ///< twist: how long each velocity is held (then a zero twist)
  double settle_s =
      0.0;  ///< a toolpoint image counts when stamped this long after a move was sent (pose) or ended (twist)
  double context_distance_m = 1.5;   ///< context camera to the surface, when a goal gives 0
  double standoff_distance_m = 0.3;  ///< goal without an ROI: the toolpoint's footprint from this distance
  double reference_margin = 0.25;    ///< the context crop: ROI and predicted view, grown by this fraction per side
  /// The first registration's prior translation (where tf puts the toolpoint camera's view) is known:
  /// the registrar crops the reference about it (reference_crop_factor) and checks the match
  /// criteria's translation against it. false: only scale and rotation, when tf is not trusted.
  bool prior_translation_from_tf = true;
  std::string arm_base_frame = frames::kArmBase;
  std::string toolpoint_frame = frames::kToolpoint;
  std::string toolpoint_camera_frame = frames::kToolpointCameraOptical;  ///< when images carry no frame_id
  std::string context_camera_frame = frames::kMastCameraOptical;         ///< when the goal's image carries none
  double tf_timeout_s = 0.5;
  double camera_info_timeout_s = 2.0;  ///< wait at a goal's start for the toolpoint camera_info
  double image_timeout_s = 10.0;       ///< wait for a toolpoint image newer than the settle time
  bool publish_overlay = true;
  RegistrationOptions registration = defaultRegistration();
  /// Each view also registered onto the previous one (view_chain.h); its registration of a view onto
  /// the previous one: the defaults below, the paper's Table 3 (same camera, same light).
  ViewChainOptions view_chain = defaultViewChain();
  ServoOptions servo;

  static ToolpointServoConfig fromConfig(ConfigReader& r) {
    ToolpointServoConfig c;
    r.read("command_type", c.command_type, oneOf({"pose", "twist"}));
    r.read("command_period_s", c.command_period_s, positive<double>());
    r.read("settle_s", c.settle_s, nonNegative<double>());
    r.read("context_distance_m", c.context_distance_m, positive<double>());
    r.read("standoff_distance_m", c.standoff_distance_m, positive<double>());
    r.read("reference_margin", c.reference_margin, inRange(0.0, 10.0));
    r.read("prior_translation_from_tf", c.prior_translation_from_tf);
    ConfigReader f = r.child("frames");
    f.read("arm_base", c.arm_base_frame, frameId());
    f.read("toolpoint", c.toolpoint_frame, frameId());
    f.read("toolpoint_camera", c.toolpoint_camera_frame, frameId());
    f.read("context_camera", c.context_camera_frame, frameId());
    r.read("tf_timeout_s", c.tf_timeout_s, nonNegative<double>());
    r.read("camera_info_timeout_s", c.camera_info_timeout_s, nonNegative<double>());
    r.read("image_timeout_s", c.image_timeout_s, positive<double>());
    r.read("publish_overlay", c.publish_overlay);
    readRegistration(r.child("registration"), c.registration);
    if (const std::string why = c.registration.problem(); !why.empty()) r.fail("registration", why);
    ConfigReader v = r.child("view_chain");
    v.read("enabled", c.view_chain.enabled);
    v.read("max_scale_disagreement", c.view_chain.max_scale_disagreement, positive<double>());
    v.read("max_rotation_disagreement_deg", c.view_chain.max_rotation_disagreement_deg, positive<double>());
    v.read("max_translation_disagreement_px", c.view_chain.max_translation_disagreement_px, positive<double>());
    readRegistration(v.child("registration"), c.view_chain.registration);
    if (const std::string why = c.view_chain.problem(); !why.empty()) r.fail("view_chain", why);
    readServo(r.child("servo"), c.servo);
    if (const std::string why = c.servo.problem(); !why.empty()) r.fail("servo", why);
    return c;
  }

 private:
  /// The library's defaults, but the reference cropped about the predicted view (twice its size:
  /// SeqSLAM needs the query at full working resolution, which a whole context image would take)
  /// and, when the prior's scale fails, scale hypotheses 1.2^k (|k| <= 3, nearest first) each
  /// judged against itself: a distance estimate 0.1 m off at 0.5 m is 20 % of scale (trials: ideal
  /// light 20 of 20 with it, 13 without).
  static RegistrationOptions defaultRegistration() {
    RegistrationOptions o;
    o.reference_crop_factor = 2.0;
    o.scale_steps = 3;
    o.scale_search_on_failure = true;
    o.criteria.scale_about_hypothesis = true;
    return o;
  }

  static ViewChainOptions defaultViewChain() {
    ViewChainOptions o;
    o.registration = defaultRegistration();
    return o;
  }

  static void readRegistration(ConfigReader g, RegistrationOptions& o) {
    g.read("method", o.method, oneOf({"seqslam", "sift", "orb", "akaze"}));
    g.read("max_dimension_px", o.max_dimension_px, inRange(64, 4096));
    g.read("passes", o.passes, inRange(1, 3));
    g.read("rotation_search_deg", o.rotation_search_deg, inRange(0.0, 45.0));
    g.read("rotation_step_deg", o.rotation_step_deg, positive<double>());
    g.read("reference_crop_factor", o.reference_crop_factor, nonNegative<double>());
    g.read("max_reference_ratio", o.max_reference_ratio, inRange(1.0, 4.0));
    g.read("scale_steps", o.scale_steps, inRange(0, 3));
    g.read("scale_step", o.scale_step, inRange(1.01, 1.99));
    g.read("scale_search_on_failure", o.scale_search_on_failure);
    ConfigReader s = g.child("seqslam");
    s.read("patch_norm_size", o.seqslam.patch_norm_size, inRange(3, 255));
    s.read("patch_norm_min_std", o.seqslam.patch_norm_min_std, nonNegative<double>());
    s.read("border_fraction", o.seqslam.border_fraction, inRange(0.0, 0.45));
    s.read("patch_size", o.seqslam.patch_size, inRange(3, 1023));
    s.read("trajectory_points", o.seqslam.trajectory_points, inRange(1, 1000));
    s.read("trajectory_length", o.seqslam.trajectory_length, inRange(0, 100000));
    s.read("trajectory_step", o.seqslam.trajectory_step, inRange(1, 10000));
    s.read("difference", o.seqslam.difference, oneOf({"ssd", "sad"}));
    s.read("contrast_invariant", o.seqslam.contrast_invariant);
    s.read("representation", o.seqslam.representation, oneOf({"intensity", "gradient", "mind"}));
    s.read("search_radius_px", o.seqslam.search_radius_px, inRange(0, 100000));
    s.read("threads", o.seqslam.threads, inRange(0, 256));
    ConfigReader ft = g.child("features");
    ft.read("max_features", o.features.max_features, inRange(10, 1000000));
    ft.read("ratio", o.features.ratio, inRange(0.0, 1.0));
    ConfigReader m = g.child("msac");
    m.read("iterations", o.msac.iterations, inRange(1, 10000000));
    m.read("threshold_px", o.msac.threshold_px, positive<double>());
    int seed = static_cast<int>(o.msac.seed);
    m.read("seed", seed, nonNegative<int>());
    o.msac.seed = static_cast<std::uint64_t>(seed);
    m.read("refine", o.msac.refine);
    ConfigReader k = g.child("criteria");
    k.read("max_scale_deviation", o.criteria.max_scale_deviation, positive<double>());
    k.read("max_rotation_deg", o.criteria.max_rotation_deg, inRange(0.0, 180.0));
    k.read("max_translation_px", o.criteria.max_translation_px, positive<double>());
    k.read("min_inliers", o.criteria.min_inliers, inRange(2, 100000));
    k.read("scale_about_hypothesis", o.criteria.scale_about_hypothesis);
  }

  static void readPid(ConfigReader p, PidGains& gains) {
    p.read("kp", gains.kp, nonNegative<double>());
    p.read("ki", gains.ki, nonNegative<double>());
    p.read("kd", gains.kd, nonNegative<double>());
  }

  static void readServo(ConfigReader s, ServoOptions& o) {
    ConfigReader gains = s.child("gains");
    readPid(gains.child("scale"), o.scale);
    readPid(gains.child("rotation"), o.rotation);
    readPid(gains.child("translation"), o.translation);
    ConfigReader stop = s.child("stop");
    stop.read("scale", o.stop.scale, positive<double>());
    stop.read("rotation_deg", o.stop.rotation_deg, positive<double>());
    stop.read("translation_px", o.stop.translation_px, positive<double>());
    s.read("initial_estimate", o.initial_estimate);
    s.read("open_loop", o.open_loop);
    s.read("max_step_m", o.max_step_m, positive<double>());
    s.read("max_step_rad", o.max_step_rad, positive<double>());
    s.read("max_initial_step_m", o.max_initial_step_m, positive<double>());
    s.read("max_initial_step_rad", o.max_initial_step_rad, positive<double>());
    s.read("min_distance_m", o.min_distance_m, positive<double>());
    s.read("max_distance_m", o.max_distance_m, positive<double>());
    if (o.max_distance_m <= o.min_distance_m) s.fail("max_distance_m", "must be larger than min_distance_m");
    s.read("max_scale_jump", o.max_scale_jump, positive<double>());
    s.read("max_iterations", o.max_iterations, inRange(1, 100000));
    s.read("max_failed_registrations", o.max_failed_registrations, inRange(1, 1000));
    ConfigReader m = s.child("distance_from_motion");
    m.read("enabled", o.distance_from_motion.enabled);
    m.read("min_scale_change", o.distance_from_motion.min_scale_change, inRange(0.01, 0.9));
    m.read("max_scale_disagreement", o.distance_from_motion.max_scale_disagreement, positive<double>());
    m.read("probe_m", o.distance_from_motion.probe_m, nonNegative<double>());
  }
};

}  // namespace planetary_perception::toolpoint

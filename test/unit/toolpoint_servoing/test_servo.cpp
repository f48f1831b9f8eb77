// The toolpoint servo controller on exact synthetic registrations: the signs of its moves and its
// initial estimate checked against the simulated arm's geometry (no rendering), the PID steps
// against the gains, and every way it halts.
#include <cmath>
#include <memory>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "planetary_perception/toolpoint_servoing/servo.h"
#include "planetary_perception/world/simulated_arm.h"

using namespace planetary_perception;
using namespace planetary_perception::toolpoint;
using world::SimulatedArm;

namespace {

constexpr double kDeg = M_PI / 180.0;

// Geometry only: a coarse surface is generated fast and never rendered.
std::unique_ptr<SimulatedArm> makeArm() {
  world::SimulatedArmConfig c;
  c.surface_resolution_m = 0.02;
  auto arm = SimulatedArm::create(c);
  if (!arm.ok()) ADD_FAILURE() << arm.error();
  return arm.ok() ? std::move(arm.value()) : nullptr;
}

// The exact toolpoint -> context similarity of the arm's current pose (both look straight down).
Similarity toolToContext(const SimulatedArm& arm) {
  const cv::Point2f ctx[3] = {{100, 100}, {800, 150}, {300, 600}};
  cv::Point2f tool[3];
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector2d p = arm.contextToTool(Eigen::Vector2d(ctx[i].x, ctx[i].y));
    tool[i] = cv::Point2f(static_cast<float>(p.x()), static_cast<float>(p.y()));
  }
  const cv::Mat A = cv::getAffineTransform(tool, ctx);
  Eigen::Matrix<double, 2, 3> M;
  for (int i = 0; i < 6; ++i) M(i / 3, i % 3) = A.at<double>(i / 3, i % 3);
  return Similarity::fromAffine(M);
}

Registration exactRegistration(const SimulatedArm& arm) {
  Registration r;
  r.status = RegistrationStatus::kSuccess;
  r.method = "exact";
  r.query_to_reference = toolToContext(arm);
  return r;
}

Registration registrationWith(RegistrationStatus status, const std::string& message) {
  Registration r;
  r.status = status;
  r.message = message;
  return r;
}

// The target: what the toolpoint camera sees from target_pose.
ServoTarget targetAt(SimulatedArm& arm, const Pose& target_pose, double distance_estimate_m) {
  const Pose start = arm.toolPose();
  EXPECT_TRUE(arm.setToolPose(target_pose));
  ServoTarget t;
  t.desired = toolToContext(arm);
  t.width = arm.toolCamera().width();
  t.height = arm.toolCamera().height();
  t.hfov_rad = 2 * std::atan(0.5 * t.width / arm.toolCamera().fx());
  t.distance_m = distance_estimate_m;
  EXPECT_TRUE(arm.setToolPose(start));
  return t;
}

// A synthetic target with an error of known components: registration = desired o E^-1, where E
// (current -> target view) has scale s, rotation theta and puts the target-view centre at
// centre + (du, dv) in the current view.
ServoTarget syntheticTarget() {
  ServoTarget t;
  t.desired = Similarity{0.4, 0.3, 200, 150};
  t.width = 960;
  t.height = 720;
  t.hfov_rad = 54 * kDeg;
  t.distance_m = 0.5;
  return t;
}

Registration syntheticRegistration(const ServoTarget& target, double s, double theta, double du, double dv) {
  const cv::Point2d c(0.5 * (target.width - 1), 0.5 * (target.height - 1));
  Similarity E{s, theta, 0, 0};
  const cv::Point2d Eq = E.apply(c + cv::Point2d(du, dv));
  E.tx = c.x - Eq.x;  // E(q) = c
  E.ty = c.y - Eq.y;
  Registration r;
  r.status = RegistrationStatus::kSuccess;
  r.query_to_reference = target.desired.compose(E);
  return r;
}

double positionError(const Pose& a, const Pose& b) { return (a.translation() - b.translation()).norm(); }

}  // namespace

TEST(Servo, OptionsAndTargetsAreChecked) {
  ServoOptions bad;
  bad.max_iterations = 0;
  EXPECT_NE(bad.problem().find("max_iterations"), std::string::npos);
  ServoController rejecting(bad);
  EXPECT_FALSE(rejecting.start(syntheticTarget()).ok());
  EXPECT_EQ(rejecting.state(), ServoState::kIdle);

  ServoController c;
  ServoTarget t = syntheticTarget();
  t.distance_m = 10.0;  // beyond max_distance_m
  const Status s = c.start(t);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().find("distance_m"), std::string::npos) << s.error();
  EXPECT_EQ(c.state(), ServoState::kIdle);
  EXPECT_EQ(c.update(syntheticRegistration(t, 1.1, 0, 0, 0)).state, ServoState::kIdle);  // not started
  EXPECT_EQ(c.iterations(), 0);
  ASSERT_TRUE(c.start(syntheticTarget()).ok());
  EXPECT_EQ(c.state(), ServoState::kInitial);
  EXPECT_STREQ(toString(c.state()), "initial");
  EXPECT_NEAR(metresPerPixel(0.5, 54 * kDeg, 960), 2 * 0.5 * std::tan(27 * kDeg) / 960, 1e-15);
}

TEST(Servo, InitialEstimateMovesTheCameraOntoTheTarget) {
  auto arm = makeArm();
  ASSERT_TRUE(arm);
  const Pose target_pose = SimulatedArm::downLooking(-0.12, 0.08, 0.4, 0.0);
  ASSERT_TRUE(arm->setToolPose(SimulatedArm::downLooking(0.1, -0.05, 0.7, 35 * kDeg)));
  ServoController c;
  ASSERT_TRUE(c.start(targetAt(*arm, target_pose, 0.7)).ok());
  const ServoStep first = c.update(exactRegistration(*arm));
  ASSERT_EQ(first.state, ServoState::kInitial) << first.reason;
  EXPECT_NEAR(first.errors.scale, 0.7 / 0.4 - 1, 1e-6);
  EXPECT_NEAR(first.errors.rotation_rad, 35 * kDeg, 1e-6);
  EXPECT_FALSE(first.clipped);
  arm->move(first.delta);
  // One move, from exact registrations and an exact distance: there (within a few mm / 0.1 deg).
  EXPECT_LT(positionError(arm->toolPose(), target_pose), 0.003);
  EXPECT_LT(poseDistance(arm->toolPose(), target_pose).rotation_rad, 0.1 * kDeg);
  // The prior for the next registration predicts the view the move made.
  const RegistrationPrior prior = c.nextPrior();
  EXPECT_TRUE(prior.translation_known);
  const Similarity truth = toolToContext(*arm);
  EXPECT_LT(cornerError(prior.query_to_reference.matrix(), truth.matrix(), 960, 720), 1.0);
  const ServoStep second = c.update(exactRegistration(*arm));
  EXPECT_EQ(second.state, ServoState::kSucceeded) << second.reason;
  EXPECT_EQ(c.state(), ServoState::kSucceeded);
  EXPECT_TRUE(second.delta.isApprox(Pose::Identity()));
}

TEST(Servo, ClosedLoopCorrectsAWrongDistanceEstimate) {
  for (const bool open_loop : {false, true}) {
    SCOPED_TRACE(open_loop ? "open loop" : "PID");
    auto arm = makeArm();
    ASSERT_TRUE(arm);
    const Pose target_pose = SimulatedArm::downLooking(0.05, -0.1, 0.45, -0.4);
    ASSERT_TRUE(arm->setToolPose(SimulatedArm::downLooking(-0.08, 0.02, 0.75, 0.3)));
    ServoOptions o;
    o.open_loop = open_loop;
    ServoController c(o);
    ASSERT_TRUE(c.start(targetAt(*arm, target_pose, 0.75 + 0.12)).ok());  // 12 cm too far
    const ServoStep first = c.update(exactRegistration(*arm));
    arm->move(first.delta);
    const double after_first = positionError(arm->toolPose(), target_pose);
    EXPECT_GT(after_first, 0.02);  // the wrong distance scales the first move
    while (c.state() == ServoState::kInitial || c.state() == ServoState::kServoing)
      arm->move(c.update(exactRegistration(*arm)).delta);
    ASSERT_EQ(c.state(), ServoState::kSucceeded) << c.last().reason;
    // Table 6 ideal criteria at 0.45 m: 1 % of the distance and 5 px of 0.5 mm.
    EXPECT_LT(positionError(arm->toolPose(), target_pose), 0.0065);
    EXPECT_LT(poseDistance(arm->toolPose(), target_pose).rotation_rad, 1 * kDeg);
    if (open_loop) {
      EXPECT_LE(c.iterations(), 5);
    }
  }
}

TEST(Servo, TheContextDistanceMakesTheFirstMoveBetter) {
  // The paper's protocol: the same error on both distance estimates. From the context camera's
  // estimate and each registration's scale, the first move is off by x d / d_context, not by x.
  const double x = 0.12;
  double error[2];
  for (const bool use_context : {false, true}) {
    auto arm = makeArm();
    ASSERT_TRUE(arm);
    const Pose target_pose = SimulatedArm::downLooking(0.05, -0.1, 0.4, 0.2);
    ASSERT_TRUE(arm->setToolPose(SimulatedArm::downLooking(-0.1, 0.05, 0.7, 0.0)));
    ServoTarget t = targetAt(*arm, target_pose, 0.7 + x);
    if (use_context) {
      t.context_distance_m = arm->contextPose().translation().z() + x;
      t.context_fx_px = arm->contextCamera().fx();
    }
    ServoController c;
    ASSERT_TRUE(c.start(t).ok());
    const ServoStep first = c.update(exactRegistration(*arm));
    ASSERT_EQ(first.state, ServoState::kInitial) << first.reason;
    if (use_context) {
      EXPECT_NEAR(first.distance_m, 0.7 * (1.5 + x) / 1.5, 1e-6);
    }
    arm->move(first.delta);
    error[use_context] = positionError(arm->toolPose(), target_pose);
  }
  // With the context's distance every estimate is (1 + x / d_context) times the truth: so is the
  // move. Without it, the distances are off by x, the lateral move by x / d.
  const double move = (Eigen::Vector3d(0.05, -0.1, 0.4) - Eigen::Vector3d(-0.1, 0.05, 0.7)).norm();
  EXPECT_NEAR(error[1], x / 1.5 * move, 1e-3);
  EXPECT_GT(error[0], 1.5 * error[1]);
  ServoTarget bad = syntheticTarget();
  bad.context_distance_m = 1.5;  // without its focal length
  EXPECT_FALSE(ServoController().start(bad).ok());
}

TEST(Servo, PidStepsFollowTheGainsAndTheErrorsDecrease) {
  auto arm = makeArm();
  ASSERT_TRUE(arm);
  const Pose target_pose = SimulatedArm::downLooking(0.0, 0.0, 0.4, 0.0);
  // 10 % too far, 3 cm aside, 6 degrees rolled: PID alone (no initial estimate).
  ASSERT_TRUE(arm->setToolPose(SimulatedArm::downLooking(0.03, -0.02, 0.44, 6 * kDeg)));
  ServoOptions o;
  o.initial_estimate = false;
  ServoController c(o);
  ASSERT_TRUE(c.start(targetAt(*arm, target_pose, 0.44)).ok());
  EXPECT_EQ(c.state(), ServoState::kServoing);
  ServoErrors previous;
  bool have_previous = false;
  int steps = 0;
  while (c.state() == ServoState::kServoing) {
    const ServoStep step = c.update(exactRegistration(*arm));
    if (step.state != ServoState::kServoing) break;
    const ServoErrors& e = step.errors;
    const double du = have_previous ? e.translation_u_px - previous.translation_u_px : 0;
    const double dv = have_previous ? e.translation_v_px - previous.translation_v_px : 0;
    // Table 5: kp 0.05 m per unit of scale, 0.5 rad/rad, 5e-5 m/px with kd 1e-5 m/px (the
    // derivative per registration, from the second PID step); no integral terms.
    ASSERT_NEAR(step.delta.translation().x(), 5e-5 * e.translation_u_px + 1e-5 * du, 1e-12);
    ASSERT_NEAR(step.delta.translation().y(), 5e-5 * e.translation_v_px + 1e-5 * dv, 1e-12);
    ASSERT_NEAR(step.delta.translation().z(), 0.05 * e.scale, 1e-12);
    ASSERT_NEAR(std::atan2(step.delta.linear()(1, 0), step.delta.linear()(0, 0)), -0.5 * e.rotation_rad, 1e-12);
    if (have_previous) {
      // Each error shrinks by about its loop gain per step (0.5 rotation, ~0.12 scale, ~0.1 translation).
      EXPECT_LT(std::abs(e.scale), std::abs(previous.scale));
      EXPECT_LT(std::abs(e.rotation_rad), 0.55 * std::abs(previous.rotation_rad) + 1e-9);
      EXPECT_LT(e.translationPx(), previous.translationPx());
    }
    previous = e;
    have_previous = true;
    ++steps;
    arm->move(step.delta);
  }
  EXPECT_EQ(c.state(), ServoState::kSucceeded) << c.last().reason;
  EXPECT_GT(steps, 10);  // the gains are small: a step response, not a jump
  EXPECT_LT(std::abs(c.last().errors.scale), 0.01);
  EXPECT_LT(c.last().errors.translationPx(), 5);
}

TEST(Servo, StepsAreClippedToTheLimits) {
  ServoOptions o;
  o.initial_estimate = false;
  ServoController c(o);
  const ServoTarget t = syntheticTarget();
  ASSERT_TRUE(c.start(t).ok());
  // 3000 px x 2000 px would command 0.15 m x 0.1 m; 0.8 rad would command 0.4 rad.
  const ServoStep step = c.update(syntheticRegistration(t, 1.05, 0.8, 3000, -2000));
  ASSERT_EQ(step.state, ServoState::kServoing) << step.reason;
  EXPECT_TRUE(step.clipped);
  EXPECT_NE(step.reason.find("translation clipped"), std::string::npos) << step.reason;
  EXPECT_NE(step.reason.find("rotation clipped"), std::string::npos) << step.reason;
  EXPECT_NEAR(step.delta.translation().norm(), o.max_step_m, 1e-12);
  const Eigen::Vector3d unclipped(5e-5 * 3000, 5e-5 * -2000, 0.05 * 0.05);
  EXPECT_NEAR(step.delta.translation().normalized().dot(unclipped.normalized()), 1.0, 1e-12);  // same direction
  EXPECT_NEAR(std::atan2(step.delta.linear()(1, 0), step.delta.linear()(0, 0)), -o.max_step_rad, 1e-12);
  // A small error is not clipped.
  const ServoStep small = c.update(syntheticRegistration(t, 1.02, 0.05, 40, 10));
  EXPECT_FALSE(small.clipped) << small.reason;
}

TEST(Servo, HaltsOnAFailedRegistration) {
  ServoController c;
  const ServoTarget t = syntheticTarget();
  ASSERT_TRUE(c.start(t).ok());
  const ServoStep step = c.update(registrationWith(RegistrationStatus::kNoConsensus, "12 inliers of 300"));
  EXPECT_EQ(step.state, ServoState::kFailed);
  EXPECT_EQ(c.state(), ServoState::kFailed);
  EXPECT_TRUE(step.delta.isApprox(Pose::Identity()));
  EXPECT_NE(step.reason.find("registration failed"), std::string::npos) << step.reason;
  EXPECT_NE(step.reason.find("12 inliers of 300"), std::string::npos) << step.reason;
  // Once failed, nothing moves.
  EXPECT_TRUE(c.update(syntheticRegistration(t, 1.1, 0, 50, 0)).delta.isApprox(Pose::Identity()));
  EXPECT_EQ(c.state(), ServoState::kFailed);

  // Tolerating one failure: hold still, then go on; two in a row halt.
  ServoOptions o;
  o.max_failed_registrations = 2;
  ServoController tolerant(o);
  ASSERT_TRUE(tolerant.start(t).ok());
  const ServoStep held = tolerant.update(registrationWith(RegistrationStatus::kCriteriaFailed, "scale"));
  EXPECT_EQ(held.state, ServoState::kInitial) << held.reason;
  EXPECT_TRUE(held.delta.isApprox(Pose::Identity()));
  EXPECT_EQ(tolerant.update(syntheticRegistration(t, 1.2, 0, 50, 0)).state, ServoState::kInitial);
  EXPECT_EQ(tolerant.update(registrationWith(RegistrationStatus::kCriteriaFailed, "a")).state, ServoState::kServoing);
  EXPECT_EQ(tolerant.update(registrationWith(RegistrationStatus::kCriteriaFailed, "b")).state, ServoState::kFailed);

  // halt() from outside.
  ServoController preempted;
  ASSERT_TRUE(preempted.start(t).ok());
  preempted.halt("preempted");
  EXPECT_EQ(preempted.state(), ServoState::kFailed);
  EXPECT_NE(preempted.last().reason.find("preempted"), std::string::npos);
}

TEST(Servo, HaltsOnAnImplausibleRegistration) {
  const ServoTarget t = syntheticTarget();  // distance 0.5 m
  {
    // The registration puts the target 0.5 / 20 = 2.5 cm from the surface: nearer than 5 cm.
    ServoController c;
    ASSERT_TRUE(c.start(t).ok());
    const ServoStep step = c.update(syntheticRegistration(t, 20.0, 0, 0, 0));
    EXPECT_EQ(step.state, ServoState::kFailed);
    EXPECT_TRUE(step.delta.isApprox(Pose::Identity()));
    EXPECT_NE(step.reason.find("implausible"), std::string::npos) << step.reason;
    EXPECT_NE(step.reason.find("min_distance_m"), std::string::npos) << step.reason;
  }
  {
    // A large scale error is fine before the first move, not after it.
    ServoController c;
    ASSERT_TRUE(c.start(t).ok());
    EXPECT_EQ(c.update(syntheticRegistration(t, 1.8, 0, 100, 0)).state, ServoState::kInitial);
    const ServoStep step = c.update(syntheticRegistration(t, 1.7, 0, 0, 0));
    EXPECT_EQ(step.state, ServoState::kFailed);
    EXPECT_NE(step.reason.find("max_scale_jump"), std::string::npos) << step.reason;
  }
}

TEST(Servo, FailsAfterMaxIterations) {
  ServoOptions o;
  o.max_iterations = 4;
  ServoController c(o);
  const ServoTarget t = syntheticTarget();
  ASSERT_TRUE(c.start(t).ok());
  // A camera that never moves: the same error again and again.
  for (int i = 0; i < 3; ++i) {
    const ServoStep step = c.update(syntheticRegistration(t, 1.1, 0.1, 40, 30));
    ASSERT_NE(step.state, ServoState::kFailed) << step.reason;
    EXPECT_FALSE(step.delta.isApprox(Pose::Identity()));
  }
  const ServoStep last = c.update(syntheticRegistration(t, 1.1, 0.1, 40, 30));
  EXPECT_EQ(last.state, ServoState::kFailed);
  EXPECT_EQ(c.iterations(), 4);
  EXPECT_TRUE(last.delta.isApprox(Pose::Identity()));
  EXPECT_NE(last.reason.find("no convergence in 4"), std::string::npos) << last.reason;
}

TEST(Servo, NextPriorIsTheTargetsUntilARegistrationSucceeds) {
  ServoTarget t = syntheticTarget();
  t.prior.query_to_reference = Similarity{0.47, 0.1, 30, 40};
  ServoController c;
  ASSERT_TRUE(c.start(t).ok());
  EXPECT_FALSE(c.nextPrior().translation_known);
  EXPECT_DOUBLE_EQ(c.nextPrior().query_to_reference.scale, 0.47);
  // Predicted: the registration followed by the commanded move (scale 1 / s, as the move fixes it).
  const Registration r = syntheticRegistration(t, 1.25, 0.2, 60, -30);
  c.update(r);
  const RegistrationPrior p = c.nextPrior();
  EXPECT_TRUE(p.translation_known);
  EXPECT_NEAR(p.query_to_reference.scale, r.query_to_reference.scale / 1.25, 1e-9);
  EXPECT_LT(cornerError(p.query_to_reference.matrix(), t.desired.matrix(), t.width, t.height), 1e-6);
}

namespace {

// A registration of the arm's current view with its scale off by `factor` about the view centre.
Registration scaledRegistration(const SimulatedArm& arm, double factor) {
  Registration r = exactRegistration(arm);
  const Similarity e = r.query_to_reference;
  const cv::Point2d c(0.5 * (arm.toolCamera().width() - 1), 0.5 * (arm.toolCamera().height() - 1));
  r.query_to_reference = e.about(c, e.scale * factor, e.rotation_rad);
  return r;
}

struct MeasuredServo {
  std::unique_ptr<SimulatedArm> arm = makeArm();
  Pose target_pose = SimulatedArm::downLooking(0.05, -0.1, 0.4, 0.2);
  ServoController controller;

  // Both distance estimates 0.15 m short (the paper's protocol: one error for both).
  explicit MeasuredServo(ServoOptions options) : controller(options) {
    EXPECT_TRUE(arm->setToolPose(SimulatedArm::downLooking(-0.1, 0.05, 0.6, 0.0)));
    ServoTarget t = targetAt(*arm, target_pose, 0.6 - 0.15);
    t.context_distance_m = arm->contextPose().translation().z() - 0.15;
    t.context_fx_px = arm->contextCamera().fx();
    EXPECT_TRUE(controller.start(t).ok());
  }
  double height() const { return arm->toolPose().translation().z(); }
};

ServoOptions measuring() {
  ServoOptions o;
  o.distance_from_motion.enabled = true;
  o.distance_from_motion.probe_m = 0.15;
  return o;
}

}  // namespace

TEST(Servo, TheDistanceProbeMeasuresTheDistanceAndARegistrationThatDisagreesIsMadeAgain) {
  MeasuredServo s(measuring());
  ASSERT_TRUE(s.arm);
  // The first view's registration (failed here) is not used: the camera backs off 0.15 m.
  const ServoStep probe = s.controller.update(registrationWith(RegistrationStatus::kNoConsensus, "given"));
  ASSERT_TRUE(probe.probe) << probe.reason;
  EXPECT_EQ(probe.state, ServoState::kInitial);
  EXPECT_NEAR(probe.delta.translation().z(), -0.15, 1e-12);
  const double before = s.height();
  ASSERT_TRUE(s.arm->move(probe.delta));
  const double view_scale = s.height() / before;  // this view onto the probed one: d_new / d_old

  // A registration 20 % off in scale (a look-alike place under another light): registered again,
  // under the scale the measured distances give; the arm does not move.
  const ServoStep again = s.controller.update(scaledRegistration(*s.arm, 0.8), view_scale);
  ASSERT_TRUE(again.reregister) << again.reason;
  EXPECT_NE(again.reason.find("disagrees by -20.0 %"), std::string::npos) << again.reason;
  EXPECT_TRUE(again.delta.isApprox(Pose::Identity()));
  EXPECT_NEAR(again.distance_m, 0.75, 1e-9);  // the truth, not 0.75 - 0.15
  EXPECT_NEAR(s.controller.nextPrior().query_to_reference.scale, toolToContext(*s.arm).scale, 1e-6);

  // One 5 % off: within the tolerance, followed with the measured scale, so the first move lands
  // on the target (the estimates' 0.15 m would have put it 4 cm off).
  const ServoStep first = s.controller.update(scaledRegistration(*s.arm, 1.05));
  ASSERT_EQ(first.state, ServoState::kInitial) << first.reason;
  EXPECT_FALSE(first.probe || first.reregister);
  EXPECT_NEAR(first.distance_m, 0.75, 1e-9);
  ASSERT_TRUE(s.arm->move(first.delta));
  EXPECT_LT(positionError(s.arm->toolPose(), s.target_pose), 1e-3);
}

TEST(Servo, ARegistrationThatDisagreesWithTheMeasuredDistanceTwiceHalts) {
  MeasuredServo s(measuring());
  ASSERT_TRUE(s.arm);
  const ServoStep probe = s.controller.update(exactRegistration(*s.arm));
  const double before = s.height();
  ASSERT_TRUE(s.arm->move(probe.delta));
  EXPECT_TRUE(s.controller.update(scaledRegistration(*s.arm, 1.3), s.height() / before).reregister);
  const ServoStep refused = s.controller.update(scaledRegistration(*s.arm, 1.3));
  EXPECT_EQ(refused.state, ServoState::kFailed);
  EXPECT_NE(refused.reason.find("implausible registration: its scale disagrees by +30.0 %"), std::string::npos)
      << refused.reason;
}

TEST(Servo, WithoutTheMeasurementTheDistanceIsTheEstimates) {
  // Off (the paper), or a view scale too near 1 to measure by: the estimates, as before.
  ServoOptions short_moves = measuring();
  short_moves.distance_from_motion.probe_m = 0;
  for (const ServoOptions& o : {ServoOptions{}, short_moves}) {
    MeasuredServo s(o);
    ASSERT_TRUE(s.arm);
    const ServoStep first = s.controller.update(scaledRegistration(*s.arm, 1.0), 1.02);
    ASSERT_EQ(first.state, ServoState::kInitial) << first.reason;
    EXPECT_FALSE(first.probe);
    EXPECT_NEAR(first.distance_m, 0.6 * (1.5 - 0.15) / 1.5, 1e-6);
  }
  ServoOptions bad = measuring();
  bad.distance_from_motion.min_scale_change = 1.0;
  EXPECT_NE(bad.problem().find("distance_from_motion.min_scale_change"), std::string::npos);
  bad = measuring();
  bad.distance_from_motion.probe_m = -0.1;
  EXPECT_NE(bad.problem().find("distance_from_motion.probe_m"), std::string::npos);
}

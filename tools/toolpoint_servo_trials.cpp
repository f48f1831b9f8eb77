// toolpoint_servo_trials: closed-loop toolpoint servo trials on the simulated arm, drawn as in the
// toolpoint-registration paper's Experimental Process 1 (its section 4.5 and Tables 4-6, 8, 9):
// a mast ("context") camera about 1.5 m above a rock surface, a target region of interest chosen
// in its image, the toolpoint camera placed at random about 0.7 m up, distance estimates off by
// N(0, 0.1) m, then registration + servo until the controller stops. The truth comes from the
// arm's geometry, never from the registration.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "planetary_perception/common/cli.h"
#include "planetary_perception/toolpoint_servoing/registration.h"
#include "planetary_perception/toolpoint_servoing/servo.h"
#include "planetary_perception/toolpoint_servoing/servo_geometry.h"
#include "planetary_perception/toolpoint_servoing/toolpoint_servo_config.h"
#include "planetary_perception/world/noise.h"
#include "planetary_perception/world/simulated_arm.h"

namespace pp = planetary_perception;
namespace tp = planetary_perception::toolpoint;
namespace world = planetary_perception::world;

namespace {

constexpr double kDeg = M_PI / 180.0;

struct Settings {
  int width = 960, height = 720;
  double hfov_deg = 54.0;
  bool changed_light = false;
  world::Modality modality = world::Modality::kVisible;
  double target_distance_min_m = 0.3, target_distance_max_m = 0.5;
  double roll_sigma_deg = 10.0;
  double distance_sigma_m = 0.1;
  double min_sensor_height_m = 0.35;
  double success_fraction = 0.10;  ///< of the image width: the paper's success bar
  tp::RegistrationOptions registration;
  int first_max_dimension_px = 400;  ///< of the first registration (the query's side), onto the whole context image
  tp::ServoOptions servo;
  bool context_distance = true;  ///< give the controller the context camera's distance estimate
  /// The first registration's prior knows the translation, as the node's prior_translation_from_tf:
  /// where the toolpoint camera's principal ray meets the surface, from the arm's kinematics and the
  /// (erroneous) context distance estimate (servo_geometry.h's viewGeometry, the node's function).
  bool first_translation_known = false;
  tp::ViewChainOptions view_chain;  ///< as the node's config (view_chain)
  bool verbose = false;
  std::string views_dir;  ///< non-empty: each trial's context image and registered views are written here
};

struct Trial {
  int index = 0;
  std::uint64_t seed = 0;
  double distance_error_m = 0;
  double start_height_m = 0, target_distance_m = 0;
  int iterations = 0;
  tp::ServoState state = tp::ServoState::kIdle;
  bool success = false;
  double centre_px = 0, corner_px = 0;  ///< true final errors: ROI centre, mean of its 4 corners
  double scale_error = 0, rotation_deg = 0;
  double registration_s = 0, render_s = 0;
  std::string reason;
};

double seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

// The true similarity of the arm's current toolpoint view onto the context image (both look
// straight down at the plane, so three points fix it).
tp::Similarity trueToolToContext(const world::SimulatedArm& arm) {
  const Eigen::Vector2d ctx[3] = {
      {0, 0}, {arm.contextCamera().width() - 1.0, 0}, {0, arm.contextCamera().height() - 1.0}};
  Eigen::Vector2d tool[3];
  for (int i = 0; i < 3; ++i) tool[i] = arm.contextToTool(ctx[i]);
  // Solve p_ctx = [a -b; b a] p_tool + t from the first two points, check nothing (exact).
  const Eigen::Vector2d dt = tool[1] - tool[0], dc = ctx[1] - ctx[0];
  const double scale = dc.norm() / dt.norm();
  const double rotation = std::atan2(dc.y(), dc.x()) - std::atan2(dt.y(), dt.x());
  tp::Similarity s{scale, std::remainder(rotation, 2 * M_PI), 0, 0};
  const cv::Point2d r = s.apply({tool[0].x(), tool[0].y()});
  s.tx = ctx[0].x() - r.x;
  s.ty = ctx[0].y() - r.y;
  return s;
}

Trial runTrial(int index, std::uint64_t seed, const Settings& st, const std::string& method_name) {
  Trial trial;
  trial.index = index;
  trial.seed = seed;
  world::Rng rng(world::mix64(seed));

  // Experimental Process 1, in arm_base (the surface's centre at the origin where the paper's
  // rock field was at y = -0.6 m of the UR5's base).
  world::SimulatedArmConfig cfg;
  cfg.seed = seed;  // the rock field is rearranged for each trial
  cfg.context_x_m = 0.05 * rng.normal();
  cfg.context_y_m = 0.05 * rng.normal();
  cfg.context_height_m = 1.5 + 0.05 * rng.normal();
  cfg.context_hfov_deg = cfg.tool_hfov_deg = st.hfov_deg;
  cfg.context_width = cfg.tool_width = st.width;
  cfg.context_height = cfg.tool_height = st.height;
  cfg.noise_seed = world::mix64(seed + 7);
  if (st.changed_light) {
    // Another sun: from the other side (+-60 deg) and another elevation, as the paper's lamps
    // moved from left to right or top to bottom. Its own stream: a seed gives the same geometry
    // in both lights.
    world::Rng light(world::mix64(seed ^ 0x5a1ULL));
    cfg.tool_sun_azimuth_deg = cfg.context_sun_azimuth_deg + 180 + light.uniform(-60.0, 60.0);
    cfg.tool_sun_elevation_deg = light.uniform(25.0, 70.0);
  }
  cfg.tool_modality = st.modality;
  const double sensor_x = 0.1 * rng.normal(), sensor_y = 0.05 * rng.normal();
  const double sensor_z = std::clamp(0.7 + 0.15 * rng.normal(), std::max(st.min_sensor_height_m, cfg.workspace_min.z()),
                                     cfg.workspace_max.z());
  const double sensor_roll = st.roll_sigma_deg * kDeg * rng.normal();
  const double x = st.distance_sigma_m * rng.normal();  // the same error on both distance estimates
  trial.distance_error_m = x;
  trial.start_height_m = sensor_z;

  auto created = world::SimulatedArm::create(cfg);
  if (!created) {
    trial.state = tp::ServoState::kFailed;
    trial.reason = created.error();
    return trial;
  }
  world::SimulatedArm& arm = *created.value();
  arm.setToolPose(world::SimulatedArm::downLooking(sensor_x, sensor_y, sensor_z, sensor_roll));
  const double context_distance_est = cfg.context_height_m + x;
  const double sensor_distance_est = sensor_z + x;

  // The operator's region of interest: a pixel near the context image's centre, and a size that
  // the toolpoint camera fills from target_distance (d_ROI = d_ref w_ROI / w_ref in the paper).
  const double target_distance = rng.uniform(st.target_distance_min_m, st.target_distance_max_m);
  const double k = target_distance / cfg.context_height_m;  // context px per target-view px (same camera)
  const double half_w = 0.5 * k * (st.width - 1), half_h = 0.5 * k * (st.height - 1);
  const Eigen::Vector2d roi_centre(
      std::clamp(0.5 * (st.width - 1) + 0.08 * st.width * rng.normal(), half_w, st.width - 1 - half_w),
      std::clamp(0.5 * (st.height - 1) + 0.08 * st.height * rng.normal(), half_h, st.height - 1 - half_h));
  trial.target_distance_m = target_distance;
  const cv::Point2d tool_centre(0.5 * (st.width - 1), 0.5 * (st.height - 1));
  tp::ServoTarget target;
  target.desired = tp::Similarity{k, 0.0, roi_centre.x() - k * tool_centre.x, roi_centre.y() - k * tool_centre.y};
  target.width = st.width;
  target.height = st.height;
  target.hfov_rad = st.hfov_deg * kDeg;
  target.distance_m = sensor_distance_est;
  if (st.context_distance) {
    target.context_distance_m = context_distance_est;
    target.context_fx_px = arm.contextCamera().fx();
  }
  // The first registration's prior: the scale from the distance estimates (same focal lengths),
  // the roll from the arm's kinematics; where the toolpoint camera looks is not known.
  if (st.first_translation_known) {
    // As the node: tf's context camera -> toolpoint camera and the context distance estimate.
    const auto view = tp::viewGeometry(arm.contextPose().inverse() * arm.toolPose(), arm.contextCamera(),
                                       context_distance_est, arm.toolCamera());
    if (!view) {
      trial.state = tp::ServoState::kFailed;
      trial.reason = view.error();
      return trial;
    }
    target.prior.query_to_reference = view->tool_to_context;
    target.prior.translation_known = true;
  } else {
    const double relative_roll = trueToolToContext(arm).rotation_rad;
    target.prior.query_to_reference =
        tp::Similarity{}.about(tool_centre, sensor_distance_est / context_distance_est, relative_roll);
  }

  std::string error;
  tp::RegistrationOptions first_options = st.registration;
  first_options.max_dimension_px = st.first_max_dimension_px;
  const auto first_registrar = tp::makeRegistrar(first_options, &error);
  const auto registrar = tp::makeRegistrar(st.registration, &error);
  if (!registrar || !first_registrar) {
    trial.state = tp::ServoState::kFailed;
    trial.reason = "registration options: " + error;
    return trial;
  }
  const auto chain = tp::ViewChain::make(st.view_chain, &error);
  if (!chain) {
    trial.state = tp::ServoState::kFailed;
    trial.reason = "view_chain options: " + error;
    return trial;
  }
  tp::ServoController controller(st.servo);
  if (const pp::Status s = controller.start(target); !s.ok()) {
    trial.state = tp::ServoState::kFailed;
    trial.reason = s.error();
    return trial;
  }
  auto t0 = std::chrono::steady_clock::now();
  const cv::Mat context = arm.renderContext();
  trial.render_s += seconds(t0);
  while (controller.state() == tp::ServoState::kInitial || controller.state() == tp::ServoState::kServoing) {
    t0 = std::chrono::steady_clock::now();
    const cv::Mat view = arm.renderTool();
    trial.render_s += seconds(t0);
    t0 = std::chrono::steady_clock::now();
    const tp::RegistrationPrior prior = controller.nextPrior();
    if (!st.views_dir.empty()) {
      const std::string stem = st.views_dir + "/trial" + std::to_string(index);
      if (controller.iterations() == 0) cv::imwrite(stem + "_context.png", context);
      cv::imwrite(stem + "_view" + std::to_string(controller.iterations() + 1) + ".png", view);
    }
    const tp::Registration reg = chain->registerView(view, prior, [&](const tp::RegistrationPrior& p) {
      return (p.translation_known ? registrar : first_registrar)->registerImages(view, context, p);
    });
    trial.registration_s += seconds(t0);
    const auto link = chain->lastLink();
    const double true_distance = arm.toolPose().translation().z();  // above the plane z = 0, looking down
    const tp::ServoStep step = controller.update(reg, link ? std::optional<double>(link->scale) : std::nullopt);
    if (step.reregister) chain->reset();
    if (step.probe) chain->measureFrom(view, prior.query_to_reference);
    if (st.verbose) {
      // The view's scale onto the context: the prior's and the registration's against the truth.
      const double truth = trueToolToContext(arm).scale;
      std::fprintf(stderr,
                   "  trial %d it %d [%s %s, %d/%d inliers, %.2f s; scale / truth: prior %.3f, registered %.3f; "
                   "distance %.3f m, true %.3f m; view onto the previous: %s] %s%s\n",
                   index, controller.iterations(), method_name.c_str(), tp::toString(reg.status), reg.inliers,
                   reg.correspondences, reg.seconds, prior.query_to_reference.scale / truth,
                   reg.query_to_reference.scale / truth, step.distance_m, true_distance,
                   link ? ("scale " + std::to_string(link->scale)).c_str() : "none", step.reason.c_str(),
                   reg.ok() && !reg.message.empty() ? (" (" + reg.message + ")").c_str() : "");
    }
    if (!arm.move(step.delta)) controller.halt("the move would leave the arm's workspace");
  }
  trial.iterations = controller.iterations();
  trial.state = controller.state();
  trial.reason = controller.last().reason;

  // Truth: where the ROI's centre and corners are in the final view, against where they should be.
  const Eigen::Vector2d centre_now = arm.contextToTool(roi_centre);
  trial.centre_px = (centre_now - Eigen::Vector2d(tool_centre.x, tool_centre.y)).norm();
  double corners = 0;
  for (const cv::Point2d p : {cv::Point2d(0, 0), cv::Point2d(st.width - 1, 0), cv::Point2d(0, st.height - 1),
                              cv::Point2d(st.width - 1, st.height - 1)}) {
    const cv::Point2d roi_corner = target.desired.apply(p);
    corners += (arm.contextToTool({roi_corner.x, roi_corner.y}) - Eigen::Vector2d(p.x, p.y)).norm();
  }
  trial.corner_px = corners / 4;
  const tp::Similarity E = target.desired.inverse().compose(trueToolToContext(arm));
  trial.scale_error = E.scale - 1;
  trial.rotation_deg = std::remainder(E.rotation_rad, 2 * M_PI) / kDeg;
  trial.success = trial.state == tp::ServoState::kSucceeded && trial.corner_px < st.success_fraction * st.width;
  return trial;
}

}  // namespace

int main(int argc, char** argv) {
  std::string out, light = "ideal", modality = "visible", method = "seqslam", control = "auto";
  int trials = 20, seed = 1, jobs = 1, max_iterations = 100, width = 960, height = 720;
  double target_min = 0.3, target_max = 0.5, roll_sigma = 10.0, distance_sigma = 0.1;
  // SeqSLAM's trajectories (s + z = 141 working pixels) need a query of some 300 px after
  // pre-scaling. With --first-prior scale-rotation the first registration searches the whole
  // context image, which the larger working image spans: the toolpoint view, a fraction of it,
  // would get under 200 of the default 400 px, so it gets its own, larger size. Once the prior knows where the view is,
  // the context is cropped to twice its footprint and the query gets max_dimension_px.
  // The registration as a servo node's: config/toolpoint_servo.yaml's (ToolpointServoConfig's
  // defaults), or --config's file over them (as toolpoint_servo.launch loads a config), then the
  // options given here.
  tp::RegistrationOptions registration = tp::ToolpointServoConfig{}.registration;
  tp::ViewChainOptions view_chain = tp::ToolpointServoConfig{}.view_chain;
  tp::ServoOptions::DistanceFromMotion distance_from_motion = tp::ToolpointServoConfig{}.servo.distance_from_motion;
  std::string config_file;
  double crop_factor = registration.reference_crop_factor;
  int max_dimension = registration.max_dimension_px, first_max_dimension = 400, passes = registration.passes;
  bool verbose = false, no_context_distance = false;
  pp::CommandLine cli(
      "toolpoint_servo_trials",
      "Closed-loop toolpoint servo trials on the simulated arm, drawn as in the toolpoint-registration\n"
      "paper's Experimental Process 1: context camera N(1.5, 0.05) m above the rock, toolpoint camera at\n"
      "x N(0, 0.1), y N(0, 0.05), height N(0.7, 0.15) m, both distance estimates off by the same N(0, 0.1)\n"
      "m, a region of interest near the context image's centre; registration and servo until the\n"
      "controller stops. Success: the controller succeeded and the ROI's 4 corners are on average within\n"
      "10 % of the image width of the final view's corners (the paper's Tables 8 and 9), from the arm's\n"
      "geometry. Writes trials.csv into --out and prints a table and a summary line.");
  cli.option("out", out, "output folder", true);
  cli.option("config", config_file,
             "a toolpoint servo node config whose registration settings the trials use, over "
             "config/toolpoint_servo.yaml's (e.g. config/toolpoint_servo_changed_light.yaml); the registration "
             "options below override it");
  cli.option("trials", trials, "number of trials");
  cli.option("seed", seed, "first trial's seed (trial i uses seed + i)");
  cli.option(
      "light", light,
      "ideal (the context's sun, Table 6 criteria 1 %, 1 deg, 5 px) or changed (another sun; 3 %, 3 deg, 15 px)");
  cli.option("modality", modality, "toolpoint camera: visible or albedo (material, no shading: a PIXL stand-in)");
  cli.option("method", method, "registration: seqslam, sift, orb or akaze");
  cli.option("max-dimension", max_dimension, "registration's max_dimension_px (with a crop: the query's side)");
  cli.option("first-max-dimension", first_max_dimension,
             "max_dimension_px of the first registration with --first-prior scale-rotation (onto the whole context "
             "image; the query's side)");
  cli.option("crop-factor", crop_factor,
             "registration's reference_crop_factor (0: the whole context image; 2 as config/toolpoint_servo*.yaml)");
  cli.option("passes", passes, "registration passes");
  int scale_steps = registration.scale_steps;
  cli.option("scale-steps", scale_steps,
             "registration's scale_steps (first pass tries the prior's scale x scale_step^k)");
  double scale_step = registration.scale_step;
  cli.option("scale-step", scale_step, "registration's scale_step");
  std::string scale_search = registration.scale_search_on_failure ? "on-failure" : "always";
  cli.option("scale-search", scale_search,
             "always (every scale hypothesis, the most inliers kept) or on-failure (the others only when the prior's "
             "scale gives no accepted registration)");
  std::string scale_criterion = registration.criteria.scale_about_hypothesis ? "hypothesis" : "prior";
  cli.option("scale-criterion", scale_criterion,
             "the match criterion's scale judged against the prior's scale (prior, the paper) or the scale hypothesis "
             "pre-scaled by (hypothesis)");
  std::string first_prior = "tf";
  cli.option("first-prior", first_prior,
             "the first registration's prior: scale-rotation (where the camera looks unknown: the whole context "
             "image) or tf (also the translation, as the node's prior_translation_from_tf: the context cropped)");
  std::string representation = registration.seqslam.representation;
  cli.option("representation", representation, "seqslam.representation: intensity, gradient or mind");
  bool contrast_invariant = registration.seqslam.contrast_invariant;
  cli.flag("contrast-invariant", contrast_invariant, "seqslam.contrast_invariant: also contrast-reversed trajectories");
  cli.option("control", control,
             "auto (PID in ideal light, open loop in changed light, as the paper), pid or open-loop");
  cli.option("max-iterations", max_iterations, "registrations per trial before it fails");
  cli.option("width", width, "image width of both cameras [px] (Table 4: 960)");
  cli.option("height", height, "image height of both cameras [px] (Table 4: 720)");
  cli.option("target-min-m", target_min, "nearest target (ROI) distance [m]");
  cli.option("target-max-m", target_max, "farthest target (ROI) distance [m]");
  cli.option("roll-sigma-deg", roll_sigma, "toolpoint camera's roll about its axis at the start, sigma [deg]");
  cli.option("distance-sigma-m", distance_sigma,
             "sigma of the error added to both distance estimates [m] (the paper's N(0, 0.1); the errors of its "
             "Tables 8 and 9 have standard deviations of 0.046 and 0.085 m)");
  cli.option("jobs", jobs, "trials run in parallel");
  cli.flag("no-context-distance", no_context_distance,
           "distances from the toolpoint's estimate and the commanded moves only, not from the context camera's "
           "estimate and each registration's scale");
  std::string chain_mode = "config";
  cli.option("view-chain", chain_mode,
             "config (the config's view_chain.enabled), on or off: each view also registered onto the previous "
             "accepted one, the direct registration replaced when it fails or disagrees (the node's view_chain)");
  cli.flag("verbose", verbose,
           "print every servo step on stderr, with the prior's and the registration's scale over the true one");
  std::string motion_mode = "config";
  cli.option("distance-from-motion", motion_mode,
             "config (the config's servo.distance_from_motion.enabled), on or off: the distance measured by each "
             "move along the axis and the view chain, a registration whose scale disagrees with it made again");
  bool save_views = false;
  cli.flag("save-views", save_views,
           "write each trial's context image and every toolpoint view it registered into --out "
           "(trialN_context.png, trialN_viewK.png), to see what a failed registration saw");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  if (trials < 1 || seed < 0 || jobs < 1 || max_iterations < 1 || width < 64 || height < 48)
    return cli.fail(
        "need --trials >= 1, --seed >= 0, --jobs >= 1, --max-iterations >= 1, --width >= 64, --height >= 48", 2);
  if (light != "ideal" && light != "changed") return cli.fail("--light must be ideal or changed", 2);
  if (modality != "visible" && modality != "albedo") return cli.fail("--modality must be visible or albedo", 2);
  if (control != "auto" && control != "pid" && control != "open-loop")
    return cli.fail("--control must be auto, pid or open-loop", 2);
  if (!(target_min > 0.1 && target_max >= target_min && target_max < 1.4))
    return cli.fail("need 0.1 < --target-min-m <= --target-max-m < 1.4", 2);
  if (!(distance_sigma >= 0 && distance_sigma < 0.5) || !(roll_sigma >= 0 && roll_sigma <= 90))
    return cli.fail("need 0 <= --distance-sigma-m < 0.5 and 0 <= --roll-sigma-deg <= 90", 2);

  Settings st;
  st.width = width;
  st.height = height;
  st.changed_light = light == "changed";
  st.modality = modality == "albedo" ? world::Modality::kAlbedo : world::Modality::kVisible;
  st.target_distance_min_m = target_min;
  st.target_distance_max_m = target_max;
  st.roll_sigma_deg = roll_sigma;
  st.distance_sigma_m = distance_sigma;
  st.verbose = verbose;
  if (save_views) st.views_dir = out;
  st.context_distance = !no_context_distance;
  try {
    if (!config_file.empty()) {
      pp::ConfigReader root = pp::ConfigReader::fromFile(config_file);
      const tp::ToolpointServoConfig config = tp::ToolpointServoConfig::fromConfig(root);
      registration = config.registration;
      view_chain = config.view_chain;
      distance_from_motion = config.servo.distance_from_motion;
    }
  } catch (const pp::ConfigError& e) {
    return cli.fail(e.what(), 2);
  }
  if (!(crop_factor >= 0)) return cli.fail("--crop-factor must not be negative", 2);
  if (scale_search != "always" && scale_search != "on-failure")
    return cli.fail("--scale-search must be always or on-failure", 2);
  if (scale_criterion != "prior" && scale_criterion != "hypothesis")
    return cli.fail("--scale-criterion must be prior or hypothesis", 2);
  st.registration = registration;
  if (cli.given("method")) st.registration.method = method;
  if (cli.given("max-dimension")) st.registration.max_dimension_px = max_dimension;
  if (cli.given("crop-factor")) st.registration.reference_crop_factor = crop_factor;
  if (cli.given("passes")) st.registration.passes = passes;
  if (cli.given("scale-steps")) st.registration.scale_steps = scale_steps;
  if (cli.given("scale-step")) st.registration.scale_step = scale_step;
  if (cli.given("scale-search")) st.registration.scale_search_on_failure = scale_search == "on-failure";
  if (cli.given("scale-criterion")) st.registration.criteria.scale_about_hypothesis = scale_criterion == "hypothesis";
  if (cli.given("representation")) st.registration.seqslam.representation = representation;
  if (cli.given("contrast-invariant")) st.registration.seqslam.contrast_invariant = contrast_invariant;
  if (chain_mode != "config" && chain_mode != "on" && chain_mode != "off")
    return cli.fail("--view-chain must be config, on or off", 2);
  st.view_chain = view_chain;
  if (chain_mode != "config") st.view_chain.enabled = chain_mode == "on";
  if (motion_mode != "config" && motion_mode != "on" && motion_mode != "off")
    return cli.fail("--distance-from-motion must be config, on or off", 2);
  st.servo.distance_from_motion = distance_from_motion;
  if (motion_mode != "config") st.servo.distance_from_motion.enabled = motion_mode == "on";
  st.first_max_dimension_px = first_max_dimension;
  if (first_prior != "scale-rotation" && first_prior != "tf")
    return cli.fail("--first-prior must be scale-rotation or tf", 2);
  st.first_translation_known = first_prior == "tf";
  if (const std::string p = st.registration.problem(); !p.empty()) return cli.fail("registration: " + p, 2);
  if (first_max_dimension < 64 || first_max_dimension > 4096)
    return cli.fail("--first-max-dimension must be in [64, 4096]", 2);
  st.servo.max_iterations = max_iterations;
  if (st.changed_light) st.servo.stop = tp::StoppingCriteria{0.03, 3.0, 15.0};
  st.servo.open_loop = control == "open-loop" || (control == "auto" && st.changed_light);
  if (const std::string p = st.servo.problem(); !p.empty()) return cli.fail("servo: " + p, 2);

  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) return cli.fail(out + ": " + ec.message(), 1);

  std::printf(
      "toolpoint servo trials: %d, %s light, %s toolpoint camera, %s, %s control, %dx%d, criteria %.0f %% / "
      "%.0f deg / %.0f px; first prior %s, crop factor %.2f, scale steps %d (%s, judged against the %s); view chain "
      "%s, distance from motion %s\n",
      trials, light.c_str(), modality.c_str(), st.registration.method.c_str(), st.servo.open_loop ? "open-loop" : "PID",
      width, height, 100 * st.servo.stop.scale, st.servo.stop.rotation_deg, st.servo.stop.translation_px,
      first_prior.c_str(), st.registration.reference_crop_factor, st.registration.scale_steps,
      st.registration.scale_search_on_failure ? "on-failure" : "always",
      st.registration.criteria.scale_about_hypothesis ? "hypothesis" : "prior", st.view_chain.enabled ? "on" : "off",
      st.servo.distance_from_motion.enabled ? "on" : "off");
  std::vector<Trial> results(static_cast<std::size_t>(trials));
  std::atomic<int> next{0}, done{0};
  std::mutex print_mutex;
  auto worker = [&] {
    for (int i; (i = next++) < trials;) {
      results[static_cast<std::size_t>(i)] =
          runTrial(i + 1, static_cast<std::uint64_t>(seed + i), st, st.registration.method);
      std::lock_guard<std::mutex> lock(print_mutex);
      std::fprintf(stderr, "\rtoolpoint_servo_trials: %d/%d", ++done, trials);
    }
  };
  std::vector<std::thread> pool;
  for (int j = 0; j < std::min(jobs, trials); ++j) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  std::fprintf(stderr, "\n");

  std::printf("%5s %9s %8s %8s %5s %7s %9s %9s %7s %7s %6s  %s\n", "trial", "dist_mm", "start_m", "target_m", "iter",
              "success", "corner_px", "centre_px", "scale%", "rot_deg", "reg_s", "reason");
  std::ofstream csv(out + "/trials.csv");
  csv << "trial,seed,distance_error_m,start_height_m,target_distance_m,iterations,state,success,corner_px,"
         "corner_fraction,centre_px,scale_error,rotation_deg,registration_s,render_s,reason\n";
  int successes = 0, converged = 0;
  double corner_sum = 0, iteration_sum = 0, reg_s = 0, render_s = 0;
  int renders = 0;
  std::vector<double> corner_success;
  for (const Trial& t : results) {
    std::printf("%5d %+9.1f %8.3f %8.3f %5d %7s %9.1f %9.1f %+7.2f %+7.2f %6.1f  %s\n", t.index,
                1000 * t.distance_error_m, t.start_height_m, t.target_distance_m, t.iterations,
                t.success ? "yes" : "no", t.corner_px, t.centre_px, 100 * t.scale_error, t.rotation_deg,
                t.registration_s, t.reason.c_str());
    std::string reason = t.reason;
    std::replace(reason.begin(), reason.end(), '"', '\'');
    csv << t.index << ',' << t.seed << ',' << t.distance_error_m << ',' << t.start_height_m << ','
        << t.target_distance_m << ',' << t.iterations << ',' << tp::toString(t.state) << ',' << (t.success ? 1 : 0)
        << ',' << t.corner_px << ',' << t.corner_px / width << ',' << t.centre_px << ',' << t.scale_error << ','
        << t.rotation_deg << ',' << t.registration_s << ',' << t.render_s << ",\"" << reason << "\"\n";
    successes += t.success;
    converged += t.state == tp::ServoState::kSucceeded;
    corner_sum += t.corner_px;
    iteration_sum += t.iterations;
    reg_s += t.registration_s;
    render_s += t.render_s;
    renders += t.iterations + 1;
    if (t.success) corner_success.push_back(t.corner_px);
  }
  if (!csv.flush()) return cli.fail("cannot write " + out + "/trials.csv", 1);
  std::sort(corner_success.begin(), corner_success.end());
  const double median_success = corner_success.empty() ? 0.0 : corner_success[corner_success.size() / 2];
  std::printf(
      "summary: %d/%d successes (%.0f %%), %d converged; mean corner error %.1f px (%.2f %% of %d), median "
      "over successes %.1f px; %.1f registrations per trial, %.2f s per registration, %.2f s per render\n",
      successes, trials, 100.0 * successes / trials, converged, corner_sum / trials,
      100.0 * corner_sum / trials / width, width, median_success, iteration_sum / trials,
      iteration_sum > 0 ? reg_s / iteration_sum : 0.0, renders > 0 ? render_s / renders : 0.0);
  return 0;
}

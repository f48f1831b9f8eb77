// Toolpoint servo controller (the toolpoint-registration paper's Experimental Process 1): from
// registrations of the toolpoint camera's view onto the target view, move the camera until the
// view matches the target within the stopping criteria (its Table 6), by a first pose estimate
// from the registration's scale and translation and the camera's field of view, then PID on the
// scale, rotation and translation errors (its Table 5 gains). ROS-free; the node turns the camera
// moves into toolpoint commands.
//
// Geometry. The target view is the image the toolpoint camera should see: `desired` maps its
// pixels into the context image (an ROI of the context image, at the toolpoint camera's size).
// A registration gives current -> context; the error is E = desired^-1 o registration, which maps
// current pixels to target-view pixels and is the identity when the camera is where it must be.
// Moves are expressed in the toolpoint camera's optical frame (z forward, x right, y down).
// Over a plane seen straight down from distance d, a move delta = [Rz(phi) | t] maps new-view
// pixels to old-view pixels by the similarity (scale (d - t_z) / d, rotation phi, translation
// f t_xy / d about the image centre): the first move is the one whose similarity is E^-1.
//
// Not thread-safe: one controller per servo loop.
#pragma once

#include <cmath>
#include <optional>
#include <string>

#include <Eigen/Geometry>

#include "planetary_perception/common/result.h"
#include "planetary_perception/common/se3.h"
#include "planetary_perception/toolpoint_servoing/registration.h"

namespace planetary_perception::toolpoint {

struct PidGains {
  double kp = 0, ki = 0, kd = 0;
};

struct StoppingCriteria {
  double scale = 0.01;          ///< |s - 1| under this
  double rotation_deg = 1.0;    ///< |theta| under this
  double translation_px = 5.0;  ///< of ServoErrors::translationPx() (current-view pixels)
};

struct ServoOptions {
  /// Table 5: scale [m per unit of scale error], rotation [rad per rad], translation [m per px].
  PidGains scale{0.05, 0, 0}, rotation{0.5, 0, 0}, translation{0.00005, 0, 0.00001};
  StoppingCriteria stop;         ///< Table 6, ideal light (changed light: 0.03, 3, 15)
  bool initial_estimate = true;  ///< first move from the registration and the field of view
  /// Every move as the first one (no PID): the paper's changed-light experiments.
  bool open_loop = false;
  double max_step_m = 0.05;   ///< a larger commanded translation is clipped to this
  double max_step_rad = 0.2;  ///< likewise for the rotation about the optical axis
  /// The same for the first move (and every open-loop move), which goes all the way at once.
  double max_initial_step_m = 1.0, max_initial_step_rad = M_PI;
  /// Implausible registration: one that puts the target view nearer to the surface than this,
  double min_distance_m = 0.05;
  double max_distance_m = 3.0;  ///< or farther than this; also the bounds of ServoTarget::distance_m
  double max_scale_jump = 0.5;  ///< implausible too: |s - 1| above this once the camera has moved
  int max_iterations = 100;
  int max_failed_registrations = 1;  ///< consecutive failed registrations that halt (1: the first)
  /// The distance measured by the arm's motion (off: the paper). After a move of t_z along the
  /// optical axis, the new view maps onto the previous one with scale d_new / d_old (a registration
  /// of the same camera under the same light: ViewChain::lastLink()), so d_old = t_z / (1 - scale)
  /// without the distance estimates. Their common error (where the surface is; the two cameras
  /// look down at it about along their axes) is then known, and the context distance corrected.
  /// A registration onto the context whose scale disagrees with the measured distance is made
  /// again, under a prior of the measured scale (ServoStep::reregister); if that disagrees too, it
  /// is refused (once per view).
  /// The measuring move can be the first one: probe_m > 0 backs the camera off that far along its
  /// axis after the first view (whose registration is then not used: ServoStep::probe), so that
  /// the first registration that is used has the measured scale to be judged against. A move
  /// without a view scale after it (no view chain, or a prior that does not know the translation,
  /// which the chain needs) measures nothing: until one does, the estimates are used, as when off.
  struct DistanceFromMotion {
    bool enabled = false;
    double probe_m = 0;                   ///< > 0: the first move backs off this far [m]; 0: no probe
    double min_scale_change = 0.1;        ///< |1 - view scale| at least this to measure (a short move measures badly)
    double max_scale_disagreement = 0.1;  ///< |s_registration / s_measured - 1| above this: disagrees
  } distance_from_motion;

  std::string problem() const;  ///< empty when usable, else what is wrong (naming the field)
};

/// Where the controller is. Idle -> Initial -> Servoing -> Succeeded; any state -> Failed.
enum class ServoState { kIdle, kInitial, kServoing, kSucceeded, kFailed };
const char* toString(ServoState state);

struct ServoErrors {
  double scale = 0;         ///< s - 1
  double rotation_rad = 0;  ///< theta
  /// Where the target-view centre is in the current view, minus the image centre [px].
  double translation_u_px = 0, translation_v_px = 0;
  double translationPx() const { return std::hypot(translation_u_px, translation_v_px); }
};

struct ServoStep {
  /// What produced delta: kInitial (the first move), kServoing (a PID or open-loop move, or
  /// holding still after a tolerated failed registration); kSucceeded / kFailed: final, no move.
  ServoState state = ServoState::kIdle;
  ServoErrors errors;
  /// The camera move to command, in the current camera optical frame: p_old = delta * p_new.
  Pose delta = Pose::Identity();
  double distance_m = 0;  ///< camera-to-surface distance estimate before the move
  bool clipped = false;   ///< delta was clipped to the step limits
  /// Hold still and register the same view again under nextPrior(), without the views before it
  /// (ViewChain::reset()): the registration disagreed with the distance measured by the motion.
  bool reregister = false;
  /// delta is the distance probe (ServoOptions::distance_from_motion): the view just registered is
  /// the one the next view is measured against (ViewChain::measureFrom(), with nextPrior() as it was
  /// before this update), whatever its registration onto the context gave.
  bool probe = false;
  std::string reason;  ///< why the state is what it is (failure, success, clipping)
};

struct ServoTarget {
  Similarity desired;         ///< target-view pixels -> context pixels
  int width = 0, height = 0;  ///< of the toolpoint camera image (= target view)
  double hfov_rad = 0;        ///< of the toolpoint camera
  double distance_m = 0;      ///< first estimate of the toolpoint camera's distance to the surface
  /// The context camera's distance estimate and focal length (0: unknown). When known, every
  /// registration's scale gives the toolpoint camera's distance, d = f_tool s d_context / f_context,
  /// whose error is that of d_context times d / d_context (the paper's use of the scale to refine
  /// the distance); else distance_m follows the commanded moves.
  double context_distance_m = 0, context_fx_px = 0;
  /// For the first registration (current -> context), e.g. its scale from the focal lengths and
  /// distances; nextPrior() returns it until a registration succeeds.
  RegistrationPrior prior;
};

class ServoController {
 public:
  explicit ServoController(ServoOptions options = {});

  /// Begins servoing to a target; fails (state stays as it was) when the target is unusable.
  Status start(const ServoTarget& target);
  /// One registration of the current toolpoint view onto the context image -> the next move.
  /// A failed or implausible registration halts (state Failed, delta identity). view_scale: the
  /// scale of this view onto the previous successfully registered one, when they were registered
  /// (ServoOptions::distance_from_motion).
  ServoStep update(const Registration& registration, std::optional<double> view_scale = std::nullopt);
  /// Stops and fails with a reason (preemption, workspace, timeout from outside); no-op unless
  /// servoing (Initial or Servoing).
  void halt(const std::string& reason);

  /// last().state, except kIdle before start().
  ServoState state() const { return state_; }
  /// Registrations fed to update() since start(), failed ones included.
  int iterations() const { return iterations_; }
  const ServoStep& last() const { return last_; }
  /// The prior for the next registration: current -> context, from the last successful one and the
  /// moves commanded since (translation_known); target.prior before any.
  RegistrationPrior nextPrior() const { return prior_; }

 private:
  ServoStep fail(ServoStep step, const std::string& reason);

  ServoOptions options_;
  ServoTarget target_;
  ServoState state_ = ServoState::kIdle;
  int iterations_ = 0, failures_ = 0;
  bool initial_done_ = false, moved_ = false, have_previous_ = false;
  double distance_m_ = 0;  // current camera-to-surface estimate, following the commanded moves
  // distance_from_motion: the distance to the estimated surface (target.distance_m and the moves),
  // the axial move commanded since the last successful registration, and the estimate's measured
  // error (estimate - truth) once a move has measured it.
  double plane_distance_m_ = 0, axial_since_success_m_ = 0;
  std::optional<double> surface_error_m_;
  bool reregistered_ = false, probed_ = false;
  ServoStep last_;
  ServoErrors integral_, previous_;
  RegistrationPrior prior_;
};

/// Pixel-to-metric factor of the paper: A = 2 d tan(FOV / 2) / w [m per px].
double metresPerPixel(double distance_m, double hfov_rad, int width_px);

}  // namespace planetary_perception::toolpoint

#include "planetary_perception/toolpoint_servoing/servo.h"

#include <algorithm>
#include <cstdio>

namespace planetary_perception::toolpoint {

namespace {

constexpr double kDeg = M_PI / 180.0;

bool finiteSimilarity(const Similarity& s) {
  return std::isfinite(s.scale) && std::isfinite(s.rotation_rad) && std::isfinite(s.tx) && std::isfinite(s.ty);
}

double wrapAngle(double a) { return std::atan2(std::sin(a), std::cos(a)); }

std::string format(const char* fmt, double a, double b = 0, double c = 0, double d = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, fmt, a, b, c, d);
  return buf;
}

std::string describe(const ServoErrors& e) {
  return format("scale %+.2f %%, rotation %+.2f deg, translation %.1f px", 100 * e.scale, e.rotation_rad / kDeg,
                e.translationPx());
}

// The image motion of a move (see the header): new-view pixels -> old-view pixels.
Similarity imageMotion(const Pose& delta, double distance_m, double focal_px, const cv::Point2d& centre) {
  const double d_new = distance_m - delta.translation().z();
  const double phi = std::atan2(delta.linear()(1, 0), delta.linear()(0, 0));
  Similarity m;
  m.scale = d_new / distance_m;
  m.rotation_rad = phi;
  m.tx = m.ty = 0;
  const cv::Point2d rotated = m.apply(centre);  // k R c, as the translation is still 0
  m.tx = centre.x - rotated.x + focal_px * delta.translation().x() / distance_m;
  m.ty = centre.y - rotated.y + focal_px * delta.translation().y() / distance_m;
  return m;
}

Pose makeMove(double phi_rad, const Eigen::Vector3d& t) {
  Pose delta = Pose::Identity();
  delta.linear() = Eigen::AngleAxisd(phi_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  delta.translation() = t;
  return delta;
}

}  // namespace

const char* toString(ServoState state) {
  switch (state) {
    case ServoState::kIdle:
      return "idle";
    case ServoState::kInitial:
      return "initial";
    case ServoState::kServoing:
      return "servoing";
    case ServoState::kSucceeded:
      return "succeeded";
    case ServoState::kFailed:
      return "failed";
  }
  return "unknown";
}

double metresPerPixel(double distance_m, double hfov_rad, int width_px) {
  return 2.0 * distance_m * std::tan(0.5 * hfov_rad) / width_px;
}

std::string ServoOptions::problem() const {
  for (const auto& [name, g] : {std::pair<const char*, const PidGains*>{"scale", &scale},
                                {"rotation", &rotation},
                                {"translation", &translation}})
    if (!(g->kp >= 0 && g->ki >= 0 && g->kd >= 0 && std::isfinite(g->kp + g->ki + g->kd)))
      return std::string(name) + " gains must be finite and >= 0";
  if (!(stop.scale > 0 && stop.rotation_deg > 0 && stop.translation_px > 0))
    return "stop.scale, stop.rotation_deg and stop.translation_px must be > 0";
  if (!(max_step_m > 0 && max_step_rad > 0 && max_initial_step_m > 0 && max_initial_step_rad > 0))
    return "max_step_m, max_step_rad, max_initial_step_m and max_initial_step_rad must be > 0";
  if (!(min_distance_m > 0 && max_distance_m > min_distance_m)) return "need 0 < min_distance_m < max_distance_m";
  if (!(max_scale_jump > 0)) return "max_scale_jump must be > 0";
  if (max_iterations < 1) return "max_iterations must be >= 1";
  if (max_failed_registrations < 1) return "max_failed_registrations must be >= 1";
  if (!(distance_from_motion.min_scale_change > 0 && distance_from_motion.min_scale_change < 1))
    return "distance_from_motion.min_scale_change must be in (0, 1)";
  if (!(distance_from_motion.max_scale_disagreement > 0))
    return "distance_from_motion.max_scale_disagreement must be > 0";
  if (!(distance_from_motion.probe_m >= 0 && distance_from_motion.probe_m < max_distance_m))
    return "distance_from_motion.probe_m must be in [0, max_distance_m)";
  return "";
}

ServoController::ServoController(ServoOptions options) : options_(std::move(options)) {}

Status ServoController::start(const ServoTarget& target) {
  if (const std::string p = options_.problem(); !p.empty()) return Status::failure("servo options: " + p);
  if (target.width < 2 || target.height < 2) return Status::failure("servo target: width and height must be >= 2");
  if (!(target.hfov_rad > 0 && target.hfov_rad < M_PI))
    return Status::failure("servo target: hfov_rad must be in (0, pi)");
  if (!finiteSimilarity(target.desired) || !(target.desired.scale > 0))
    return Status::failure("servo target: the desired similarity must be finite with a positive scale");
  if (!(target.distance_m >= options_.min_distance_m && target.distance_m <= options_.max_distance_m))
    return Status::failure(
        format("servo target: distance_m %.3f is outside [min_distance_m, max_distance_m] = "
               "[%.3f, %.3f]",
               target.distance_m, options_.min_distance_m, options_.max_distance_m));
  if (!(target.context_distance_m >= 0 && target.context_fx_px >= 0) ||
      (target.context_distance_m > 0) != (target.context_fx_px > 0))
    return Status::failure("servo target: context_distance_m and context_fx_px must both be > 0 or both 0 (unknown)");
  target_ = target;
  state_ = options_.initial_estimate ? ServoState::kInitial : ServoState::kServoing;
  iterations_ = failures_ = 0;
  initial_done_ = moved_ = have_previous_ = false;
  distance_m_ = plane_distance_m_ = target.distance_m;
  axial_since_success_m_ = 0;
  surface_error_m_.reset();
  reregistered_ = probed_ = false;
  integral_ = previous_ = ServoErrors{};
  prior_ = target.prior;
  last_ = ServoStep{};
  last_.state = state_;
  last_.distance_m = distance_m_;
  last_.reason = "started";
  return okStatus();
}

ServoStep ServoController::fail(ServoStep step, const std::string& reason) {
  step.state = state_ = ServoState::kFailed;
  step.delta = Pose::Identity();
  step.clipped = false;
  step.reason = reason;
  return last_ = step;
}

void ServoController::halt(const std::string& reason) {
  if (state_ != ServoState::kInitial && state_ != ServoState::kServoing) return;
  ServoStep step = last_;
  fail(step, "halted: " + reason);
}

ServoStep ServoController::update(const Registration& registration, std::optional<double> view_scale) {
  ServoStep step;
  step.distance_m = distance_m_;
  if (state_ != ServoState::kInitial && state_ != ServoState::kServoing) {
    step.state = state_;
    step.reason = std::string("not servoing (") + toString(state_) + "): start() first";
    return step;
  }
  ++iterations_;
  const ServoState phase = options_.initial_estimate && !initial_done_ ? ServoState::kInitial : ServoState::kServoing;
  const double focal_px = 0.5 * target_.width / std::tan(0.5 * target_.hfov_rad);
  const cv::Point2d centre(0.5 * (target_.width - 1), 0.5 * (target_.height - 1));
  const ServoOptions::DistanceFromMotion& motion = options_.distance_from_motion;
  if (motion.enabled && motion.probe_m > 0 && !probed_) {
    // Back off along the axis; the next view is predicted from the first prior and the move.
    probed_ = true;
    step.delta = makeMove(0, Eigen::Vector3d(0, 0, -motion.probe_m));
    step.state = state_ = phase;
    step.probe = true;
    step.reason = format("probing the distance: backing off %.3f m (this view's registration, ", motion.probe_m) +
                  (registration.ok() ? "successful" : toString(registration.status)) + ", is not used)";
    prior_.query_to_reference =
        prior_.query_to_reference.compose(imageMotion(step.delta, distance_m_, focal_px, centre));
    distance_m_ += motion.probe_m;
    plane_distance_m_ += motion.probe_m;
    axial_since_success_m_ = -motion.probe_m;
    return last_ = step;
  }

  if (!registration.ok()) {
    const std::string why = std::string("registration failed (") + toString(registration.status) +
                            (registration.message.empty() ? ")" : "): " + registration.message);
    if (++failures_ >= options_.max_failed_registrations) return fail(step, why);
    // Tolerated: hold still and try again from the same view.
    step.state = state_ = phase;
    step.errors = last_.errors;
    step.reason =
        why + format(" (%.0f of %.0f tolerated; holding still)", failures_, options_.max_failed_registrations);
    return last_ = step;
  }
  if (!finiteSimilarity(registration.query_to_reference) || !(registration.query_to_reference.scale > 0))
    return fail(step, "implausible registration: not a finite similarity with a positive scale");

  Similarity current = registration.query_to_reference;  // what the step follows
  const double t_axial = axial_since_success_m_;
  if (motion.enabled && view_scale && std::isfinite(*view_scale) &&
      std::abs(1 - *view_scale) >= motion.min_scale_change) {
    // d_new / d_old = view scale and d_old - d_new = t_axial.
    const double d_old = t_axial / (1 - *view_scale);
    if (d_old >= options_.min_distance_m && d_old <= options_.max_distance_m)
      surface_error_m_ = plane_distance_m_ + t_axial - d_old;
  }
  const double measured_m = plane_distance_m_ - surface_error_m_.value_or(0);
  if (!(target_.context_distance_m > 0) && surface_error_m_) distance_m_ = step.distance_m = measured_m;
  if (target_.context_distance_m > 0) {
    const double context_m = target_.context_distance_m - surface_error_m_.value_or(0);
    if (surface_error_m_) {
      // The scale the measured distances give this view onto the context.
      const double s_measured = measured_m * target_.context_fx_px / (focal_px * context_m);
      const double disagreement = registration.query_to_reference.scale / s_measured - 1;
      if (std::abs(disagreement) > motion.max_scale_disagreement) {
        const std::string why = format(
            "its scale disagrees by %+.1f %% with the distance the motion measured (%.3f m; surface %+.3f m from "
            "the estimate)",
            100 * disagreement, measured_m, -*surface_error_m_);
        if (reregistered_) return fail(step, "implausible registration: " + why);
        // Once per view: the same view again, under the measured scale about where this one put its centre.
        reregistered_ = true;
        prior_ = RegistrationPrior{
            registration.query_to_reference.about(centre, s_measured, registration.query_to_reference.rotation_rad),
            true};
        axial_since_success_m_ = 0;
        step.state = state_ = phase;
        step.errors = last_.errors;
        step.distance_m = distance_m_ = measured_m;
        step.reregister = true;
        step.reason = "registering again: " + why;
        return last_ = step;
      }
      // Within the tolerance the measured scale is the better one: the registration's, made under
      // another light, can be some per cent off.
      current = current.about(centre, s_measured, current.rotation_rad);
    }
    const double d = focal_px * current.scale * context_m / target_.context_fx_px;
    if (!(d >= options_.min_distance_m && d <= options_.max_distance_m))
      return fail(step, format("implausible registration: its scale puts the camera %.3f m from the surface, outside "
                               "[min_distance_m, max_distance_m] = [%.3f, %.3f]",
                               d, options_.min_distance_m, options_.max_distance_m));
    distance_m_ = step.distance_m = d;
  }

  // E: current pixels -> target-view pixels; the target-view centre's place in the current view.
  const Similarity E = target_.desired.inverse().compose(current);
  const cv::Point2d q = E.inverse().apply(centre);
  step.errors.scale = E.scale - 1;
  step.errors.rotation_rad = wrapAngle(E.rotation_rad);
  step.errors.translation_u_px = q.x - centre.x;
  step.errors.translation_v_px = q.y - centre.y;
  const ServoErrors& e = step.errors;

  // A registration the geometry cannot explain is a wrong one: never move on it.
  const double target_distance = distance_m_ / E.scale;
  if (!(target_distance >= options_.min_distance_m && target_distance <= options_.max_distance_m))
    return fail(step, format("implausible registration: it puts the target view %.3f m from the surface, outside "
                             "[min_distance_m, max_distance_m] = [%.3f, %.3f] (scale error %+.1f %%)",
                             target_distance, options_.min_distance_m, options_.max_distance_m, 100 * e.scale));
  if (moved_ && std::abs(e.scale) > options_.max_scale_jump)
    return fail(step, format("implausible registration: scale error %+.1f %% after a move (max_scale_jump %.0f %%)",
                             100 * e.scale, 100 * options_.max_scale_jump));
  failures_ = 0;
  prior_.query_to_reference = current;
  prior_.translation_known = true;

  if (std::abs(e.scale) < options_.stop.scale && std::abs(e.rotation_rad) < options_.stop.rotation_deg * kDeg &&
      e.translationPx() < options_.stop.translation_px) {
    step.state = state_ = ServoState::kSucceeded;
    step.reason = "stopping criteria met after " + std::to_string(iterations_) + " registrations: " + describe(e);
    return last_ = step;
  }
  if (iterations_ >= options_.max_iterations)
    return fail(step, "no convergence in " + std::to_string(iterations_) + " registrations: " + describe(e));

  double phi;
  Eigen::Vector3d t;
  const bool geometric = phase == ServoState::kInitial || options_.open_loop;
  if (geometric) {
    // The move whose image motion is E^-1 (Experimental Process 1): the target distance is
    // d / s, the lateral move the target centre's offset times A = d / f.
    const double A = metresPerPixel(distance_m_, target_.hfov_rad, target_.width);
    t = Eigen::Vector3d(A * e.translation_u_px, A * e.translation_v_px, distance_m_ - target_distance);
    phi = -e.rotation_rad;
  } else {
    // PID on the errors (Table 5 units: m per unit of scale, rad per rad, m per pixel); the
    // derivative is per registration and starts at the first PID step.
    const ServoErrors d =
        have_previous_ ? ServoErrors{e.scale - previous_.scale, wrapAngle(e.rotation_rad - previous_.rotation_rad),
                                     e.translation_u_px - previous_.translation_u_px,
                                     e.translation_v_px - previous_.translation_v_px}
                       : ServoErrors{};
    integral_.scale += e.scale;
    integral_.rotation_rad += e.rotation_rad;
    integral_.translation_u_px += e.translation_u_px;
    integral_.translation_v_px += e.translation_v_px;
    auto pid = [](const PidGains& g, double p, double i, double dd) { return g.kp * p + g.ki * i + g.kd * dd; };
    const PidGains &gs = options_.scale, &gr = options_.rotation, &gt = options_.translation;
    t = Eigen::Vector3d(pid(gt, e.translation_u_px, integral_.translation_u_px, d.translation_u_px),
                        pid(gt, e.translation_v_px, integral_.translation_v_px, d.translation_v_px),
                        pid(gs, e.scale, integral_.scale, d.scale));
    phi = -pid(gr, e.rotation_rad, integral_.rotation_rad, d.rotation_rad);
    previous_ = e;
    have_previous_ = true;
  }

  std::string clip;
  const double max_t = geometric ? options_.max_initial_step_m : options_.max_step_m;
  const double max_r = geometric ? options_.max_initial_step_rad : options_.max_step_rad;
  if (t.norm() > max_t) {
    clip = format("translation clipped from %.4f m to %.4f m", t.norm(), max_t);
    t *= max_t / t.norm();
  }
  if (std::abs(phi) > max_r) {
    clip += (clip.empty() ? "" : ", ") +
            format("rotation clipped from %.2f deg to %.2f deg", std::abs(phi) / kDeg, max_r / kDeg);
    phi = std::clamp(phi, -max_r, max_r);
  }
  step.delta = makeMove(phi, t);
  step.clipped = !clip.empty();
  step.state = state_ = phase;
  step.reason = std::string(phase == ServoState::kInitial ? "initial estimate"
                            : geometric                   ? "open-loop move"
                                                          : "PID") +
                ": " + describe(e) + (clip.empty() ? "" : "; " + clip);

  // The next view is predicted from this one and the move: the next registration's prior.
  prior_.query_to_reference = prior_.query_to_reference.compose(imageMotion(step.delta, distance_m_, focal_px, centre));
  distance_m_ -= t.z();
  plane_distance_m_ -= t.z();
  axial_since_success_m_ = t.z();
  reregistered_ = false;  // a new view may be registered again once
  initial_done_ = initial_done_ || phase == ServoState::kInitial;
  moved_ = true;
  return last_ = step;
}

}  // namespace planetary_perception::toolpoint

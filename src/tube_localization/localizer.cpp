#include "planetary_perception/tube_localization/localizer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace planetary_perception::tube_localization {

namespace {

Pose fromParameters(const Vector6d& p) {
  Pose T = Pose::Identity();
  T.linear() = expSO3(p.head<3>());
  T.translation() = p.tail<3>();
  return T;
}

/// (rotation vector, translation) of a tube pose relative to a reference estimate, in the frame
/// both are expressed in: the perturbation of TubePose::covariance.
Vector6d perturbation(const Pose& T, const Pose& T_hat) {
  Vector6d d;
  d.head<3>() = logSO3(T.linear() * T_hat.linear().transpose());
  d.tail<3>() = T.translation() - T_hat.translation();
  return d;
}

std::string describe(const MotionResult& m) {
  char text[128];
  std::snprintf(text, sizeof text, "%d inliers of %d matches, rms %.2f px%s", m.inliers, m.matches, m.rms_px,
                m.light_channel ? " (light channel)" : "");
  return text;
}

}  // namespace

TubePose tubeInCamera(const MotionResult& motion, const Pose& T_map_reference, const DepotTube& tube) {
  const Pose T_ref_tube = T_map_reference.inverse() * tube.T_map_tube;
  const auto tubeFor = [&](const Pose& T_ref_cam) { return T_ref_cam.inverse() * T_ref_tube; };  // Eq. 5
  TubePose out{tube.id, tubeFor(motion.T_i_j), Matrix6d::Zero()};
  // First-order propagation: Ceres' covariance is of (rotation vector, translation) of T_i_j
  // itself, so differentiate the tube pose numerically in those six parameters.
  Vector6d p;
  p.head<3>() = logSO3(motion.T_i_j.linear());
  p.tail<3>() = motion.T_i_j.translation();
  Matrix6d J;
  constexpr double h = 1e-6;
  for (int k = 0; k < 6; ++k) {
    Vector6d plus = p, minus = p;
    plus(k) += h, minus(k) -= h;
    J.col(k) = (perturbation(tubeFor(fromParameters(plus)), out.T_cam_tube) -
                perturbation(tubeFor(fromParameters(minus)), out.T_cam_tube)) /
               (2 * h);
  }
  out.covariance = J * motion.covariance * J.transpose();
  return out;
}

std::string LocalizerOptions::problem() const {
  if (features.max_features < 0) return "features.max_features must not be negative";
  if (!(features.contrast_threshold > 0)) return "features.contrast_threshold must be positive";
  if (features.mask_erode_px < 0) return "features.mask_erode_px must not be negative";
  if (features.preprocess != "none" && features.preprocess != "clahe" && features.preprocess != "local_contrast" &&
      features.preprocess != "log_highpass")
    return "features.preprocess must be none, clahe, local_contrast or log_highpass";
  if (!(features.local_sigma_px > 0)) return "features.local_sigma_px must be positive";
  if (light_channel.preprocess != "clahe" && light_channel.preprocess != "local_contrast" &&
      light_channel.preprocess != "log_highpass")
    return "light_channel.preprocess must be clahe, local_contrast or log_highpass";
  if (!(light_channel.local_sigma_px > 0)) return "light_channel.local_sigma_px must be positive";
  if (light_channel.below_inliers < 0) return "light_channel.below_inliers must not be negative";
  if (light_channel.min_inliers < motion.min_matches)
    return "light_channel.min_inliers must be at least motion.min_matches";
  if (!(matching.ratio > 0 && matching.ratio <= 1)) return "matching.ratio must be in (0, 1]";
  if (!(matching.max_row_diff_px >= 0)) return "matching.max_row_diff_px must not be negative";
  if (!(matching.min_disparity_px >= 0)) return "matching.min_disparity_px must not be negative";
  if (motion.ransac_iterations < 1) return "motion.ransac_iterations must be at least 1";
  if (!(motion.confidence > 0 && motion.confidence < 1)) return "motion.confidence must be in (0, 1)";
  if (!(motion.inlier_px > 0)) return "motion.inlier_px must be positive";
  if (motion.min_matches < 3) return "motion.min_matches must be at least 3 (a minimal set)";
  if (!(motion.huber_px >= 0)) return "motion.huber_px must not be negative";
  for (const double r : motion.guided_radii_px)
    if (!(r > 0 && std::isfinite(r))) return "motion.guided_radii_px must be positive";
  if (motion.seeded_min_inliers != 0 && motion.seeded_min_inliers < motion.min_matches)
    return "motion.seeded_min_inliers must be 0 or at least motion.min_matches";
  if (!(view_angle_weight_m_per_rad >= 0)) return "view_angle_weight_m_per_rad must not be negative";
  return {};
}

Result<Localizer> Localizer::create(DepotMap map, const LocalizerOptions& options, std::vector<std::string>* notes) {
  using R = Result<Localizer>;
  if (const std::string p = options.problem(); !p.empty()) return R::failure(p);
  Localizer l;
  l.options_ = options;
  for (const DepotReference& ref : map.references) {
    auto camera = StereoCamera::fromCameraInfo(ref.info_left, ref.info_right);
    if (!camera) return R::failure("reference " + ref.id + ": " + camera.error());
    l.cameras_.push_back(*camera);
    for (const bool light : {false, true}) {
      if (light && !options.light_channel.enabled) break;
      auto f = tube_localization::referenceFeatures(
          map, ref, light ? options.light_channel.features(options.features) : options.features);
      const std::string what = "reference " + ref.id + (light ? " (light channel): " : ": ");
      if (!f) return R::failure(what + f.error());
      if (notes && !f->note.empty()) notes->push_back(what + f->note);
      (light ? l.light_features_ : l.features_).push_back(std::move(f.value().features));
    }
  }
  l.map_ = std::move(map);
  return R::success(std::move(l));
}

std::size_t Localizer::nearestReference(const Pose& T_map_cam) const {
  std::size_t best = 0;
  double best_cost = INFINITY;
  for (std::size_t k = 0; k < map_.references.size(); ++k) {
    const Pose& T = map_.references[k].T_map_cam;
    const double axes = std::acos(std::clamp(T.linear().col(2).dot(T_map_cam.linear().col(2)), -1.0, 1.0));
    const double cost =
        (T.translation() - T_map_cam.translation()).norm() + options_.view_angle_weight_m_per_rad * axes;
    if (cost < best_cost) best = k, best_cost = cost;
  }
  return best;
}

struct Localizer::FetchFeatures {
  const StereoObservation& observation;
  StereoFeatures plain;
  std::optional<StereoFeatures> light;
};

std::optional<Localization> Localizer::attempt(std::size_t k, const StereoCamera& camera, FetchFeatures& f,
                                               std::vector<Attempt>& attempts) const {
  std::vector<CircularMatch> matches;
  const auto light = [&] {
    const StereoObservation& o = f.observation;
    if (!f.light)
      f.light = detectStereoFeatures(o.left, o.right, o.mask_left, o.mask_right,
                                     options_.light_channel.features(options_.features));
    return std::pair<const StereoFeatures*, const StereoFeatures*>{&light_features_[k], &*f.light};
  };
  auto m = matchAndEstimateMotion(cameras_[k], features_[k], camera, f.plain, options_.light_channel, light,
                                  options_.matching, options_.motion, &matches);
  const DepotReference& ref = map_.references[k];
  attempts.push_back({ref.id, m.ok(), m ? describe(*m) : m.error()});
  if (!m) return std::nullopt;
  Localization loc;
  loc.reference = k;
  loc.matches = matches;
  loc.motion = *m;
  loc.T_map_cam = ref.T_map_cam * m->T_i_j;
  for (const DepotTube& tube : map_.tubes) loc.tubes.push_back(tubeInCamera(*m, ref.T_map_cam, tube));
  return loc;
}

std::string Localizer::problemWith(const StereoCamera& camera, const StereoObservation& obs) const {
  if (obs.left.empty() || obs.right.empty()) return "empty image";
  if (obs.left.size() != obs.right.size())
    return ("left and right images differ in size (" + std::to_string(obs.left.cols) + "x" +
            std::to_string(obs.left.rows) + " and " + std::to_string(obs.right.cols) + "x" +
            std::to_string(obs.right.rows) + ")");
  if (obs.left.cols != camera.left().width() || obs.left.rows != camera.left().height())
    return ("the images are " + std::to_string(obs.left.cols) + "x" + std::to_string(obs.left.rows) +
            " but the camera is " + std::to_string(camera.left().width()) + "x" +
            std::to_string(camera.left().height()));
  for (const cv::Mat* m : {&obs.mask_left, &obs.mask_right})
    if (!m->empty() && (m->size() != obs.left.size() || m->type() != CV_8UC1))
      return "a rock mask is not a mono8 image of the images' size";
  return {};
}

Result<Localization> Localizer::localize(const StereoCamera& camera, const StereoObservation& obs,
                                         const std::optional<Pose>& prior,
                                         const std::optional<std::size_t>& reference) const {
  using R = Result<Localization>;
  if (reference && *reference >= map_.references.size())
    return R::failure("reference " + std::to_string(*reference) + " does not exist (the map has " +
                      std::to_string(map_.references.size()) + ")");
  if (const std::string p = problemWith(camera, obs); !p.empty()) return R::failure(p);
  FetchFeatures f{obs, detectStereoFeatures(obs.left, obs.right, obs.mask_left, obs.mask_right, options_.features),
                  std::nullopt};

  std::vector<Attempt> attempts;
  std::optional<Localization> best;
  if (reference) {
    best = attempt(*reference, camera, f, attempts);
  } else if (prior) {
    best = attempt(nearestReference(*prior), camera, f, attempts);
  } else {
    for (std::size_t k = 0; k < map_.references.size(); ++k) {
      auto loc = attempt(k, camera, f, attempts);
      if (loc && (!best || loc->motion.inliers > best->motion.inliers ||
                  (loc->motion.inliers == best->motion.inliers && loc->motion.rms_px < best->motion.rms_px)))
        best = std::move(loc);
    }
  }
  // Iterative mode: the reference nearest to the estimate, when it is another one, gives the
  // shorter baseline and the better estimate; keep the first when it fails.
  if (best && options_.iterative && !reference) {
    const std::size_t nearest = nearestReference(best->T_map_cam);
    const bool tried = std::any_of(attempts.begin(), attempts.end(),
                                   [&](const Attempt& a) { return a.reference == map_.references[nearest].id; });
    if (!tried)
      if (auto again = attempt(nearest, camera, f, attempts)) best = std::move(again);
  }
  if (!best) {
    std::string why = "no reference pair gives a motion:";
    for (const Attempt& a : attempts) why += " [" + a.reference + ": " + a.outcome + "]";
    return R::failure(why);
  }
  best->attempts = std::move(attempts);
  best->fetch_features = best->motion.light_channel ? *f.light : f.plain;
  return R::success(std::move(*best));
}

}  // namespace planetary_perception::tube_localization

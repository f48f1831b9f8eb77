// Localizing the Fetch camera, and every tube, against a depot map (the tube-localization paper,
// Eq. 5):
//
//     T_Cfetch_T = T_Cfetch_Cm2020 * T_Cm2020_O * T_O_T
//
// T_Cm2020_Cfetch comes from circular matching and motion estimation against one reference pair
// (its inverse is the first factor), T_O_Cm2020 and T_O_T from the map. The reference is the one
// nearest to a prior pose of the Fetch camera when there is one, else the one that gives the most
// inliers. Iterative mode: once localized, the reference nearest to the estimate is tried too (the
// paper's advice when a first estimate is cm-scale: localize, get closer, localize again).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "planetary_perception/tube_localization/depot_map.h"
#include "planetary_perception/tube_localization/stereo_motion.h"

namespace planetary_perception::tube_localization {

/// A tube in the Fetch camera's left optical frame. The covariance is of a small rotation vector d
/// and translation e in that frame (R = exp([d]x) R_hat, t = t_hat + e), order (d, e) [rad, m],
/// propagated to first order from the motion's covariance (the map's poses taken as exact).
struct TubePose {
  std::string id;
  Pose T_cam_tube;
  Matrix6d covariance;
};

/// Eq. 5 for one tube: motion.T_i_j is T_Cm2020_Cfetch (pair i the reference, j the Fetch pair).
TubePose tubeInCamera(const MotionResult& motion, const Pose& T_map_reference, const DepotTube& tube);

struct LocalizerOptions {
  FeatureOptions features;
  MatchOptions matching;
  MotionOptions motion;
  LightChannelOptions light_channel;  ///< beyond the paper: features against a change of light
  bool iterative = true;              ///< also try the reference nearest to the first estimate
  /// Reference distance: camera centres [m] plus this times the angle of the optical axes [rad].
  double view_angle_weight_m_per_rad = 1.0;

  /// Empty when usable, else what is wrong (naming the option).
  std::string problem() const;
};

struct Attempt {
  std::string reference;
  bool ok = false;
  std::string outcome;  ///< "N inliers of M matches, rms X px" or the failure
};

struct Localization {
  std::size_t reference = 0;  ///< index into the map's references
  MotionResult motion;        ///< T_i_j = T_Cm2020_Cfetch
  Pose T_map_cam;             ///< the Fetch left optical frame in the map
  std::vector<TubePose> tubes;
  std::vector<Attempt> attempts;  ///< every reference tried, in order
  StereoFeatures fetch_features;  ///< for display: matches index these and the reference's features
                                  ///< (of the light channel when motion.light_channel)
  std::vector<CircularMatch> matches;
};

/// A Fetch stereo pair's images and rock masks (mono8 non-zero = rock; empty: every pixel).
struct StereoObservation {
  cv::Mat left, right, mask_left, mask_right;
};

class Localizer {
 public:
  /// Loads (or computes and caches) the features of every reference; fails naming the reference.
  /// notes receives what happened to the caches (may be null).
  static Result<Localizer> create(DepotMap map, const LocalizerOptions& options,
                                  std::vector<std::string>* notes = nullptr);

  const DepotMap& map() const { return map_; }
  const LocalizerOptions& options() const { return options_; }

  /// Index of the reference nearest to a Fetch camera pose (T_map_cam).
  std::size_t nearestReference(const Pose& T_map_cam) const;

  /// Empty when an observation fits the camera (images of its size, masks mono8 of the same size),
  /// else what is wrong.
  std::string problemWith(const StereoCamera& camera, const StereoObservation& observation) const;

  /// Against `reference` when given, else the reference nearest to the prior, else the best of all.
  /// Fails with every attempt's reason when no reference gives a motion.
  Result<Localization> localize(const StereoCamera& camera, const StereoObservation& observation,
                                const std::optional<Pose>& prior_T_map_cam = std::nullopt,
                                const std::optional<std::size_t>& reference = std::nullopt) const;

  const StereoFeatures& referenceFeatures(std::size_t reference, bool light_channel = false) const {
    return (light_channel ? light_features_ : features_).at(reference);
  }

 private:
  /// The Fetch pair's features of both channels, the light channel's computed when first needed.
  struct FetchFeatures;

  Localizer() = default;
  std::optional<Localization> attempt(std::size_t reference, const StereoCamera& camera, FetchFeatures& features,
                                      std::vector<Attempt>& attempts) const;

  DepotMap map_;
  LocalizerOptions options_;
  std::vector<StereoCamera> cameras_;  ///< of each reference
  std::vector<StereoFeatures> features_;
  std::vector<StereoFeatures> light_features_;  ///< empty when the light channel is off
};

}  // namespace planetary_perception::tube_localization

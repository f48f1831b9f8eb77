// The relative pose of two rectified stereo pairs from their circular matches (the
// tube-localization paper, Section 6): each match triangulated in both pairs; RANSAC over minimal
// sets of three matches (a rigid fit of the two triangulations), scored by reprojecting pair i's
// points into pair j's two images and pair j's into pair i's (libviso2 scores one direction); then
// Ceres on the reprojection error of all inliers in the four images, with a 6-DoF covariance.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "planetary_perception/common/camera_model.h"
#include "planetary_perception/common/result.h"
#include "planetary_perception/common/se3.h"
#include "planetary_perception/tube_localization/stereo_matching.h"

namespace planetary_perception::tube_localization {

struct MotionOptions {
  int ransac_iterations = 20000;  ///< the paper's; the loop stops early once `confidence` is reached
  double confidence = 0.9999;     ///< probability of having drawn one all-inlier minimal set
  double inlier_px = 2.0;         ///< reprojection error of an inlier in every image it is projected into
  int min_matches = 6;            ///< the paper's: fewer circular matches is a failure
  double huber_px = 1.0;          ///< robust loss of the refinement (0: plain least squares)
  std::uint64_t seed = 1;         ///< RANSAC's sampling (results are deterministic given it)
  /// Beyond the paper (matchAndEstimateMotion): guided passes after the motion of the circular
  /// matches, one per radius, each estimating the motion again from the matches the last motion
  /// predicts within that radius (guidedMatches), kept when it has more inliers. Empty: off.
  /// The wide pass catches a motion a degree off; the narrow one keeps what fits well.
  std::vector<double> guided_radii_px{9.0, 3.0};
  /// With guided passes, circular matches too few for a consensus of min_matches still seed them
  /// (from three matches up); such a motion is kept only with at least this many guided inliers.
  /// 0: no seeding.
  int seeded_min_inliers = 10;
};

struct MotionResult {
  Pose T_i_j;  ///< pair j's left optical frame in pair i's (maps points from j into i)
  Matrix6d
      covariance;  ///< of (rotation vector, translation) of T_i_j, from Ceres, scaled by the residual variance [rad, m]
  int matches = 0;  ///< circular matches
  int inliers = 0;
  double rms_px = 0;                ///< reprojection RMS of the inliers after refinement
  int iterations = 0;               ///< RANSAC iterations run
  std::vector<int> inlier_matches;  ///< indices of the inliers in the matches it was estimated from
  bool guided = false;              ///< from the guided matches (matchAndEstimateMotion)
  int circular_matches = 0;         ///< the circular matches (matchAndEstimateMotion; = matches unless guided)
  bool light_channel = false;       ///< from the light channel's features (LightChannelOptions)
};

/// What kind of failure an error of estimateMotion is (for a message naming several, as the
/// localizer's does, the furthest stage reached: refinement, then consensus, then matching).
enum class MotionFailure { kTooFewMatches, kNoConsensus, kNotConverged };
MotionFailure motionFailureOf(const std::string& error);

/// Fails with the reason: too few matches, too few that triangulate, no consensus, or a
/// refinement that did not converge.
Result<MotionResult> estimateMotion(const StereoCamera& camera_i, const StereoFeatures& features_i,
                                    const StereoCamera& camera_j, const StereoFeatures& features_j,
                                    const std::vector<CircularMatch>& matches, const MotionOptions& options = {});

/// The whole of a pair: circular matching, estimateMotion, then the guided passes of
/// `motion.guided_radii_px` (seeded by too few circular matches, see `seeded_min_inliers`).
/// matches (optional) receives the matches the result was estimated from; a failure is the
/// circular matches' failure.
Result<MotionResult> matchAndEstimateMotion(const StereoCamera& camera_i, const StereoFeatures& features_i,
                                            const StereoCamera& camera_j, const StereoFeatures& features_j,
                                            const MatchOptions& matching = {}, const MotionOptions& motion = {},
                                            std::vector<CircularMatch>* matches = nullptr);

/// Beyond the paper: a second channel of features against a change of light. SIFT on the log of
/// the image minus its blur (FeatureOptions::preprocess "log_highpass") keeps a rock's albedo
/// speckles and drops its shading and cast shadows, so that a rock lit from the other side still
/// matches; but it keeps the finest scale only and fails across a change of distance. So it is
/// matched only when the plain channel's motion is weak, and the motion with more inliers kept.
struct LightChannelOptions {
  bool enabled = true;
  std::string preprocess = "log_highpass";
  double local_sigma_px = 2.0;
  int below_inliers = 30;  ///< tried when the first channel's motion has fewer inliers (or none)
  /// Its motion is kept only with this many inliers: with fewer, its fits are more often wrong
  /// than the plain ones (the README's all-pairs run over view angles and lights).
  int min_inliers = 15;

  /// The channel's feature options: base (the first channel's) with this preprocessing.
  FeatureOptions features(FeatureOptions base) const;
  bool wanted(const Result<MotionResult>& first) const { return enabled && (!first || first->inliers < below_inliers); }
  /// The light channel's motion (marked light_channel) when it has min_inliers and more inliers
  /// than the first channel's, else the first's; neither: the first's reason, then the second's.
  Result<MotionResult> prefer(Result<MotionResult> first, Result<MotionResult> light) const;
};

/// The light channel's features of pairs i and j, asked for only when that channel is matched.
using LightFeatures = std::function<std::pair<const StereoFeatures*, const StereoFeatures*>()>;

/// matchAndEstimateMotion on the plain features, then, when light.wanted() it, on the light
/// channel's, light.prefer() keeping one; matches (optional) are those of the motion kept.
Result<MotionResult> matchAndEstimateMotion(const StereoCamera& camera_i, const StereoFeatures& features_i,
                                            const StereoCamera& camera_j, const StereoFeatures& features_j,
                                            const LightChannelOptions& light, const LightFeatures& light_features,
                                            const MatchOptions& matching = {}, const MotionOptions& motion = {},
                                            std::vector<CircularMatch>* matches = nullptr);

}  // namespace planetary_perception::tube_localization

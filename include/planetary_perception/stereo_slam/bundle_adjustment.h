// Bundle adjustment with Ceres on the stereo reprojection error (left u, v and, where the feature
// has a stereo match, right u): the local window of S-PTAM / ORB-SLAM (the newest keyframes
// optimised, the keyframes that also see their points held fixed), and motion-only refinement of
// one frame's pose against fixed map points (the tracking step), with the pose's covariance.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "planetary_perception/common/camera_model.h"
#include "planetary_perception/common/result.h"
#include "planetary_perception/common/se3.h"
#include "planetary_perception/stereo_slam/map.h"

namespace planetary_perception::stereo_slam {

struct BundleAdjustmentOptions {
  int window = 10;  ///< newest keyframes optimised (with the points they see)
  int max_iterations = 10;
  double huber_px = 2.45;   ///< robust loss scale (sqrt of chi2(3 dof, 95 %) would be 2.8)
  double outlier_px = 4.0;  ///< after optimising, observations with a larger error are removed
  // Both compare an observation's error norm divided by its sigma (1.2^octave): pixels at octave 0.
  std::string problem() const;
};

struct BundleAdjustmentStats {
  int keyframes = 0;  ///< optimised
  int fixed_keyframes = 0;
  int points = 0;
  int observations = 0;
  int outliers_removed = 0;
  double initial_rms_px = 0, final_rms_px = 0;  ///< per residual component; final: kept observations
};

/// Optimises the window of keyframes ending at `newest` and the points they observe, in place.
/// Keyframe 0 is always held fixed (the map's gauge); when nothing outside the window sees its
/// points, the window's oldest keyframe is fixed instead. Afterwards, observations over outlier_px
/// (or behind the camera) are removed from both the point and the keyframe, and points left with
/// none are marked bad. Deterministic (one thread).
Result<BundleAdjustmentStats> localBundleAdjustment(SlamMap& map, int newest, const StereoCamera& camera,
                                                    const BundleAdjustmentOptions& options = {});

/// One measurement of a fixed 3-D point in the frame being tracked.
struct PoseObservation {
  Eigen::Vector3d point_map;
  Eigen::Vector2d left_px;
  double u_right = -1;    ///< < 0: no right measurement
  double sigma_px = 1.0;  ///< measurement standard deviation (e.g. 1.2^octave)
};

struct PoseRefinement {
  Pose T_map_cam;
  Matrix6d covariance;  ///< of (rotation vector, translation) in the camera frame [rad, m], scaled by residual variance
  std::vector<bool> inlier;  ///< per observation: error under outlier_px after refinement
  int inliers = 0;
  double rms_px = 0;
};

/// Motion-only refinement (Huber), from an initial guess, then once more on the observations under
/// outlier_px; fails when it does not converge or fewer than 10 observations (inliers) remain.
/// The covariance is that of the correction (w, v) in T_map_cam_true = T_map_cam * [exp(w) | v].
Result<PoseRefinement> refinePose(const std::vector<PoseObservation>& observations, const Pose& T_map_cam_guess,
                                  const StereoCamera& camera, double huber_px = 2.45, double outlier_px = 4.0);

}  // namespace planetary_perception::stereo_slam

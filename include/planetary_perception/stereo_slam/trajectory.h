// Trajectory evaluation as the SLAM literature does it: absolute trajectory error (ATE, RMSE of
// positions after aligning the estimate to the ground truth with SE(3), or Sim(3) for reference:
// Umeyama / Horn), relative pose error (RPE, KITTI-style: translation in percent and rotation in
// degrees per metre over sub-sequences of given lengths), TUM-format files and a plot.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "planetary_perception/common/result.h"
#include "planetary_perception/common/se3.h"

namespace planetary_perception::stereo_slam {

struct StampedPose {
  std::int64_t stamp_ns;
  Pose pose;
};
using Trajectory = std::vector<StampedPose>;

/// TUM format: "timestamp[s] tx ty tz qx qy qz qw" per line, '#' comments. Fails naming the file and line.
Result<Trajectory> readTum(const std::string& path);
Status writeTum(const std::string& path, const Trajectory& trajectory);

/// Pairs of poses with the same stamp within max_dt_ns (nearest ground-truth stamp per estimate).
struct Associated {
  std::vector<Pose> estimate, truth;
  std::vector<std::int64_t> stamps_ns;
};
Associated associate(const Trajectory& estimate, const Trajectory& truth, std::int64_t max_dt_ns = 5'000'000);

struct Alignment {
  Pose T_truth_estimate;  ///< rotation and translation
  double scale = 1.0;     ///< 1 for SE(3)
};
/// Least-squares alignment of estimate positions onto truth positions (Umeyama); fails with fewer than 3 pairs
/// or degenerate positions.
Result<Alignment> alignTrajectories(const std::vector<Pose>& estimate, const std::vector<Pose>& truth, bool with_scale);

struct AteResult {
  double rmse_m = 0, mean_m = 0, median_m = 0, max_m = 0;
  int poses = 0;
  Alignment alignment;
  std::vector<double> errors_m;  ///< per associated pose
};
Result<AteResult> absoluteTrajectoryError(const Associated& pairs, bool with_scale = false);

struct RpeResult {
  double translation_percent = 0;  ///< mean over segments, of the segment length
  double rotation_deg_per_m = 0;
  int segments = 0;
};
/// KITTI-style: for every start pose and every length (m, along the ground truth's path), the
/// error of the relative pose over that length; fails when the path is shorter than every length.
Result<RpeResult> relativePoseError(const Associated& pairs, const std::vector<double>& lengths_m);

/// The path length of a trajectory [m].
double pathLength(const std::vector<Pose>& poses);

/// A top-view plot (x right, y up in the plot for the x-y plane of the truth's frame, or x-z when
/// top_axes = "xz") of the aligned estimate and the truth, with a legend and scale bar; PNG.
Status plotTrajectories(const std::string& png_path, const std::vector<Pose>& truth,
                        const std::vector<Pose>& aligned_estimate, const std::string& title,
                        const std::string& top_axes = "xy");

}  // namespace planetary_perception::stereo_slam

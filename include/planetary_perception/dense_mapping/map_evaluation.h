// Accuracy of a dense map against a reference cloud (the world's ground-truth terrain, or a
// LiDAR scan), as the dense-mapping paper measures it (its Figs. 10 and 11): the map aligned to
// the reference by ICP (PCL), then per map point the distance to the nearest reference point,
// summarised as RMSE, quantiles and a histogram, and drawn as an error-coloured top view.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "planetary_perception/dense_mapping/cloud.h"

namespace planetary_perception::dense_mapping {

struct MapEvaluationOptions {
  bool icp = true;
  int icp_iterations = 50;
  double icp_max_correspondence_m = 0.5;
  double crop_margin_m = 1.0;  ///< the reference is cropped to the map's box grown by this
  double histogram_bin_m = 0.02;
  int histogram_bins = 25;   ///< the last bin also counts every larger error
  double threshold_m = 0.5;  ///< the fraction of errors below this is reported (the paper: 95 % under 0.5 m)
  std::string problem() const;
};

struct MapEvaluation {
  Eigen::Matrix4d alignment = Eigen::Matrix4d::Identity();  ///< reference <- map (identity without ICP)
  bool icp_converged = false;
  int points = 0;  ///< map points evaluated
  double rmse_m = 0, mean_m = 0, median_m = 0, p95_m = 0, max_m = 0;
  double below_threshold = 0;  ///< fraction of errors under options.threshold_m
  std::vector<int> histogram;  ///< counts per histogram_bin_m bin
  std::vector<float> errors;   ///< per point of `aligned`, metres
  Cloud aligned;               ///< the map after alignment
};

/// Fails when either cloud is empty or no map point lies over the reference.
Result<MapEvaluation> evaluateMap(const Cloud& map, const Cloud& reference, const MapEvaluationOptions& options);

/// Top view (x right, y up) of the aligned map, each cell coloured by the largest error in it,
/// blue 0 to red max_error_m (a colour bar with its scale at the right); BGR.
cv::Mat errorTopView(const MapEvaluation& evaluation, double cell_m, double max_error_m);

/// Plain-text histogram and summary, one line per bin, for the eval tool's report.
std::string formatReport(const MapEvaluation& evaluation, const MapEvaluationOptions& options);

}  // namespace planetary_perception::dense_mapping

#include "planetary_perception/dense_mapping/map_evaluation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <pcl/common/transforms.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/registration/gicp.h>
#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

namespace planetary_perception::dense_mapping {

namespace {

using Xyz = pcl::PointCloud<pcl::PointXYZ>;

bool finitePoint(const Point& p) { return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z); }

struct Box {
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
  Eigen::Vector3f hi = Eigen::Vector3f::Constant(std::numeric_limits<float>::lowest());
  void add(const Point& p) {
    lo = lo.cwiseMin(p.getVector3fMap());
    hi = hi.cwiseMax(p.getVector3fMap());
  }
  bool empty() const { return (lo.array() > hi.array()).any(); }
  bool contains(const Point& p, float margin) const {
    return ((p.getVector3fMap().array() >= lo.array() - margin) && (p.getVector3fMap().array() <= hi.array() + margin))
        .all();
  }
  bool containsXy(const Point& p) const { return p.x >= lo.x() && p.x <= hi.x() && p.y >= lo.y() && p.y <= hi.y(); }
};

// The q-quantile (0..1) of sorted values, interpolated between neighbours.
double quantile(const std::vector<float>& sorted, double q) {
  const double at = q * (sorted.size() - 1);
  const std::size_t i = static_cast<std::size_t>(std::floor(at));
  if (i + 1 >= sorted.size()) return sorted.back();
  return sorted[i] + (at - i) * (sorted[i + 1] - sorted[i]);
}

std::string format(const char* fmt, double a, double b = 0, double c = 0) {
  char buf[128];
  std::snprintf(buf, sizeof buf, fmt, a, b, c);
  return buf;
}

}  // namespace

std::string MapEvaluationOptions::problem() const {
  if (icp_iterations < 1) return "icp_iterations must be positive";
  if (!(icp_max_correspondence_m > 0)) return "icp_max_correspondence_m must be positive";
  if (!(crop_margin_m >= 0) || !std::isfinite(crop_margin_m)) return "crop_margin_m must be zero or positive";
  if (!(histogram_bin_m > 0) || !std::isfinite(histogram_bin_m)) return "histogram_bin_m must be positive";
  if (histogram_bins < 1) return "histogram_bins must be positive";
  if (!(threshold_m > 0)) return "threshold_m must be positive";
  return "";
}

Result<MapEvaluation> evaluateMap(const Cloud& map, const Cloud& reference, const MapEvaluationOptions& options) {
  using R = Result<MapEvaluation>;
  if (const std::string p = options.problem(); !p.empty()) return R::failure("map evaluation: " + p);
  Box map_box, reference_box;
  Cloud map_points;
  for (const Point& p : map)
    if (finitePoint(p)) map_points.push_back(p), map_box.add(p);
  for (const Point& p : reference)
    if (finitePoint(p)) reference_box.add(p);
  if (map_box.empty()) return R::failure("map evaluation: the map has no finite point");
  if (reference_box.empty()) return R::failure("map evaluation: the reference has no finite point");

  // Only the reference near the map: a map of a part of the site must not be pulled by, nor
  // search among, the rest of the ground truth.
  Xyz::Ptr target(new Xyz);
  for (const Point& p : reference)
    if (finitePoint(p) && map_box.contains(p, static_cast<float>(options.crop_margin_m)))
      target->push_back(pcl::PointXYZ(p.x, p.y, p.z));
  if (target->empty())
    return R::failure("map evaluation: no map point lies over the reference (no reference point within " +
                      format("%.2f", options.crop_margin_m) + " m of the map's bounding box)");

  MapEvaluation ev;
  // GICP fits each point's covariance to this many neighbours, and needs that many points.
  constexpr int kGicpNeighbours = 20;
  if (options.icp && map_points.size() >= kGicpNeighbours && target->size() >= kGicpNeighbours) {
    Xyz::Ptr source(new Xyz);
    source->reserve(map_points.size());
    for (const Point& p : map_points) source->push_back(pcl::PointXYZ(p.x, p.y, p.z));
    // Generalized ICP (PCL's plane-to-plane IterativeClosestPoint): plain point-to-point ICP
    // slides along smooth terrain only as fast as its curvature pulls, and stalls centimetres and
    // degrees short of a drifted map's true pose; on flat ground GICP's regularised covariances
    // keep it where point-to-point would stay.
    // In double: also spares GCC 12 a false -Warray-bounds in the float instantiation.
    pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ, double> icp;
    icp.setInputSource(source);
    icp.setInputTarget(target);
    icp.setMaximumIterations(options.icp_iterations);
    icp.setMaxCorrespondenceDistance(options.icp_max_correspondence_m);
    icp.setCorrespondenceRandomness(kGicpNeighbours);
    // Stop when a step changes the transform by under a micrometre / microradian.
    icp.setTransformationEpsilon(1e-6);
    icp.setRotationEpsilon(1e-6);
    Xyz moved;
    icp.align(moved);
    ev.icp_converged = icp.hasConverged();
    // Without convergence the transform is not trustworthy: evaluate the map as it is.
    if (ev.icp_converged) ev.alignment = icp.getFinalTransformation();
  }

  Cloud moved;
  pcl::transformPointCloud(map_points, moved, ev.alignment.cast<float>());
  // Points off the reference's extent have no ground truth under them, only a growing distance
  // to its edge: they are left out.
  for (const Point& p : moved)
    if (reference_box.containsXy(p)) ev.aligned.push_back(p);
  if (ev.aligned.empty()) return R::failure("map evaluation: no map point lies over the reference after alignment");

  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(target);
  std::vector<int> index(1);
  std::vector<float> squared(1);
  ev.errors.reserve(ev.aligned.size());
  double sum = 0, sum_squared = 0;
  int below = 0;
  ev.histogram.assign(options.histogram_bins, 0);
  for (const Point& p : ev.aligned) {
    tree.nearestKSearch(pcl::PointXYZ(p.x, p.y, p.z), 1, index, squared);
    const float e = std::sqrt(squared[0]);
    ev.errors.push_back(e);
    sum += e, sum_squared += double(e) * e;
    below += e < options.threshold_m;
    const double bin = std::floor(e / options.histogram_bin_m);
    ++ev.histogram[static_cast<std::size_t>(std::min<double>(bin, options.histogram_bins - 1))];
  }
  ev.points = static_cast<int>(ev.errors.size());
  std::vector<float> sorted = ev.errors;
  std::sort(sorted.begin(), sorted.end());
  ev.rmse_m = std::sqrt(sum_squared / ev.points);
  ev.mean_m = sum / ev.points;
  ev.median_m = quantile(sorted, 0.5);
  ev.p95_m = quantile(sorted, 0.95);
  ev.max_m = sorted.back();
  ev.below_threshold = static_cast<double>(below) / ev.points;
  return R::success(std::move(ev));
}

cv::Mat errorTopView(const MapEvaluation& evaluation, double cell_m, double max_error_m) {
  if (!(cell_m > 0)) throw std::invalid_argument("errorTopView: cell_m must be positive");
  const Cloud& cloud = evaluation.aligned;
  if (cloud.empty() || cloud.size() != evaluation.errors.size()) return cv::Mat();
  if (!(max_error_m > 0)) max_error_m = evaluation.max_m > 0 ? evaluation.max_m : 1.0;
  Box box;
  for (const Point& p : cloud) box.add(p);
  const int cols = static_cast<int>(std::floor((box.hi.x() - box.lo.x()) / cell_m)) + 1;
  const int rows = static_cast<int>(std::floor((box.hi.y() - box.lo.y()) / cell_m)) + 1;

  // Largest error per cell, -1 where no point fell.
  cv::Mat worst(rows, cols, CV_32FC1, cv::Scalar(-1));
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const int c = std::min(cols - 1, static_cast<int>((cloud[i].x - box.lo.x()) / cell_m));
    const int r = std::min(rows - 1, static_cast<int>((box.hi.y() - cloud[i].y) / cell_m));  // y up
    float& w = worst.at<float>(r, c);
    w = std::max(w, evaluation.errors[i]);
  }
  cv::Mat level;
  worst.convertTo(level, CV_8UC1, 255.0 / max_error_m);  // saturates above max_error_m
  cv::Mat map_bgr;
  cv::applyColorMap(level, map_bgr, cv::COLORMAP_JET);
  map_bgr.setTo(cv::Scalar::all(0), worst < 0);

  // Layout: the map at the top left, then a colour bar panel; tall enough for its labels.
  constexpr int kBarPanel = 90, kBarLeft = 10, kBarWidth = 16, kMargin = 10, kMinHeight = 160;
  const int height = std::max(rows, kMinHeight);
  cv::Mat view(height, cols + kBarPanel, CV_8UC3, cv::Scalar::all(0));
  map_bgr.copyTo(view(cv::Rect(0, 0, cols, rows)));
  const int bar_top = kMargin, bar_bottom = height - 1 - kMargin, x0 = cols + kBarLeft;
  cv::Mat ramp(bar_bottom - bar_top + 1, 1, CV_8UC1);
  for (int r = 0; r < ramp.rows; ++r)  // max error at the top
    ramp.at<uchar>(r) = cv::saturate_cast<uchar>(255.0 * (ramp.rows - 1 - r) / std::max(1, ramp.rows - 1));
  cv::Mat ramp_bgr;
  cv::applyColorMap(ramp, ramp_bgr, cv::COLORMAP_JET);
  cv::resize(ramp_bgr, ramp_bgr, cv::Size(kBarWidth, ramp.rows), 0, 0, cv::INTER_NEAREST);
  ramp_bgr.copyTo(view(cv::Rect(x0, bar_top, kBarWidth, ramp.rows)));
  const cv::Scalar white(255, 255, 255);
  for (int t = 0; t <= 4; ++t) {
    const int y = bar_bottom - static_cast<int>(std::lround(t * (bar_bottom - bar_top) / 4.0));
    cv::line(view, {x0 + kBarWidth, y}, {x0 + kBarWidth + 4, y}, white);
    cv::putText(view, format(t == 4 ? "%.3g m+" : "%.3g m", max_error_m * t / 4), {x0 + kBarWidth + 6, y + 4},
                cv::FONT_HERSHEY_SIMPLEX, 0.33, white, 1, cv::LINE_AA);
  }
  return view;
}

std::string formatReport(const MapEvaluation& evaluation, const MapEvaluationOptions& options) {
  const MapEvaluation& e = evaluation;
  std::ostringstream out;
  out << "points evaluated: " << e.points << "\n";
  if (!options.icp) {
    out << "alignment: none (ICP off)\n";
  } else {
    const Eigen::Vector3d t = e.alignment.block<3, 1>(0, 3);
    const double angle = Eigen::AngleAxisd(Eigen::Matrix3d(e.alignment.block<3, 3>(0, 0))).angle();
    out << "alignment: ICP " << (e.icp_converged ? "converged" : "did not converge (identity used)") << ", "
        << format("translation (%.4f, %.4f, %.4f) m", t.x(), t.y(), t.z())
        << format(", rotation %.3f deg\n", angle * 180 / M_PI);
  }
  out << format("RMSE %.4f m, mean %.4f m, median %.4f m\n", e.rmse_m, e.mean_m, e.median_m);
  out << format("p95 %.4f m, max %.4f m\n", e.p95_m, e.max_m);
  out << format("below %.3f m: %.2f %%\n", options.threshold_m, 100 * e.below_threshold);
  out << format("histogram (bins of %.3f m):\n", options.histogram_bin_m);
  const int most = e.histogram.empty() ? 0 : *std::max_element(e.histogram.begin(), e.histogram.end());
  constexpr int kBarChars = 50;
  for (std::size_t i = 0; i < e.histogram.size(); ++i) {
    const double lo = i * options.histogram_bin_m;
    // The last bin also holds every larger error: "lo+".
    const std::string range =
        i + 1 == e.histogram.size() ? format("%.3f+ m", lo) : format("%.3f-%.3f m", lo, lo + options.histogram_bin_m);
    const int n = e.histogram[i];
    // At least one '#' for a non-empty bin, so that rare large errors stay visible.
    const int bar = n > 0 ? std::max(1, static_cast<int>(std::lround(static_cast<double>(kBarChars) * n / most))) : 0;
    char line[160];
    std::snprintf(line, sizeof line, "  %-15s %9d %s\n", range.c_str(), n, std::string(bar, '#').c_str());
    out << line;
  }
  return out.str();
}

}  // namespace planetary_perception::dense_mapping

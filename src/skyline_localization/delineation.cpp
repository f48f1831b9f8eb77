#include "planetary_perception/skyline_localization/delineation.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <utility>

#include <opencv2/imgproc.hpp>

namespace planetary_perception::skyline {

std::string DelineationOptions::problem() const {
  if (!(dbscan_eps_px > 0)) return "dbscan_eps_px must be positive";
  if (dbscan_min_points < 1) return "dbscan_min_points must be at least 1";
  if (!(confidence_window_deg > 0)) return "confidence_window_deg must be positive";
  if (snap_px < 0) return "snap_px must be zero or positive";
  if (!(confidence_full_contrast > 0)) return "confidence_full_contrast must be positive";
  return "";
}

double Skyline::meanConfidence() const {
  if (points.empty()) return 0;
  double sum = 0;
  for (const auto& p : points) sum += p.confidence;
  return sum / points.size();
}

cv::Mat skyMask(const cv::Mat& labels_or_mask, int sky_label) {
  cv::Mat mask;
  if (sky_label < 0)
    cv::compare(labels_or_mask, 0, mask, cv::CMP_NE);
  else
    cv::compare(labels_or_mask, sky_label, mask, cv::CMP_EQ);
  return mask;
}

Eigen::Matrix3d levelledFromOptical(double pitch_rad, double roll_rad) {
  Eigen::Matrix3d R_link_optical;  // optical x right = -y, y down = -z, z forward = x of the link
  R_link_optical << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  // REP 103 pitch about y is + nose down: a camera pitched up turns by -pitch.
  const Eigen::Matrix3d R_levelled_link =
      (Eigen::AngleAxisd(-pitch_rad, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  return R_levelled_link * R_link_optical;
}

Eigen::Matrix3d levelledFromOptical(const Eigen::Matrix3d& R_world_optical, double* heading_rad) {
  const Eigen::Vector3d forward = R_world_optical.col(2);
  // Looking straight up or down, the heading is that of the image's top instead.
  const Eigen::Vector3d along = std::hypot(forward.x(), forward.y()) > 1e-6 ? forward : -R_world_optical.col(1);
  const double yaw = std::atan2(along.y(), along.x());
  if (heading_rad) *heading_rad = yaw;
  return Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * R_world_optical;
}

namespace {

/// DBSCAN's non-noise points: core points (min_points within eps, themselves included) and the
/// points within eps of one. Neighbours are found through a grid of eps-sized cells.
std::vector<bool> dbscanKeep(const std::vector<cv::Point>& pts, double eps, int min_points) {
  const double cell = eps;
  auto cellOf = [&](int x, int y) {
    return std::make_pair(static_cast<long long>(std::floor(x / cell)), static_cast<long long>(std::floor(y / cell)));
  };
  // Unsigned: a neighbour cell's index is -1 at the image's edge (shifting a negative is undefined).
  auto key = [](long long cx, long long cy) {
    return (static_cast<std::uint64_t>(cx) << 32) ^ static_cast<std::uint64_t>(cy + (1 << 30));
  };
  std::unordered_map<std::uint64_t, std::vector<int>> grid;
  for (int i = 0; i < static_cast<int>(pts.size()); ++i) {
    const auto [cx, cy] = cellOf(pts[i].x, pts[i].y);
    grid[key(cx, cy)].push_back(i);
  }
  auto neighbours = [&](int i, auto&& visit) {
    const auto [cx, cy] = cellOf(pts[i].x, pts[i].y);
    for (long long dx = -1; dx <= 1; ++dx)
      for (long long dy = -1; dy <= 1; ++dy) {
        const auto it = grid.find(key(cx + dx, cy + dy));
        if (it == grid.end()) continue;
        for (int j : it->second)
          if (std::hypot(pts[i].x - pts[j].x, pts[i].y - pts[j].y) <= eps) visit(j);
      }
  };
  std::vector<bool> core(pts.size(), false), keep(pts.size(), false);
  for (int i = 0; i < static_cast<int>(pts.size()); ++i) {
    int count = 0;
    neighbours(i, [&](int) { ++count; });
    core[i] = count >= min_points;
  }
  for (int i = 0; i < static_cast<int>(pts.size()); ++i)
    if (core[i]) neighbours(i, [&](int j) { keep[j] = true; });
  return keep;
}

/// The row (first terrain row) of the strongest step from sky-like to terrain-like intensity
/// within reach of the mask's edge at t, in t's column; t.y when the column shows no step.
int snapped(const cv::Mat& grey, const cv::Mat& sky_mask, cv::Point t, int reach) {
  // Which way the step goes: the column's sky (above the edge) against its terrain (below).
  double sky = 0, terrain = 0;
  int ns = 0, nt = 0;
  for (int v = std::max(0, t.y - 4 * reach); v < std::min(grey.rows, t.y + 4 * reach); ++v) {
    const bool is_sky = v < t.y && sky_mask.at<std::uint8_t>(v, t.x) != 0;
    const bool is_terrain = v >= t.y && sky_mask.at<std::uint8_t>(v, t.x) == 0;
    if (is_sky) sky += grey.at<std::uint8_t>(v, t.x), ++ns;
    if (is_terrain) terrain += grey.at<std::uint8_t>(v, t.x), ++nt;
  }
  if (ns == 0 || nt == 0) return t.y;
  const double sign = sky / ns >= terrain / nt ? 1.0 : -1.0;
  int best = t.y;
  double best_step = 3;  // at least 3 levels: not noise
  for (int v = std::max(1, t.y - reach); v <= std::min(grey.rows - 1, t.y + reach); ++v) {
    const double step = sign * (grey.at<std::uint8_t>(v - 1, t.x) - grey.at<std::uint8_t>(v, t.x));
    if (step > best_step) best_step = step, best = v;
  }
  return best;
}

}  // namespace

Result<Skyline> delineate(const cv::Mat& image, const cv::Mat& sky_mask, const PinholeCamera& camera,
                          const Eigen::Matrix3d& R_levelled_optical, const DelineationOptions& options) {
  using R = Result<Skyline>;
  if (const std::string why = options.problem(); !why.empty()) return R::failure("delineation options: " + why);
  if (image.empty()) return R::failure("the image is empty");
  if (sky_mask.size() != image.size())
    return R::failure("the sky mask is " + std::to_string(sky_mask.cols) + "x" + std::to_string(sky_mask.rows) +
                      " but the image is " + std::to_string(image.cols) + "x" + std::to_string(image.rows));
  if (sky_mask.type() != CV_8UC1) return R::failure("the sky mask must be 8-bit, one channel");
  if (image.cols != camera.width() || image.rows != camera.height())
    return R::failure("the image is " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                      " but its camera_info says " + std::to_string(camera.width()) + "x" +
                      std::to_string(camera.height()));
  cv::Mat grey;
  if (image.type() == CV_8UC1)
    grey = image;
  else if (image.type() == CV_8UC3)
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  else
    return R::failure("the image must be 8-bit mono or BGR");

  // Every sky-to-terrain transition: a terrain pixel directly below a sky pixel.
  Skyline out;
  std::vector<cv::Point> transitions;
  for (int u = 0; u < image.cols; ++u) {
    int sky = 0;
    for (int v = 0; v < image.rows; ++v) {
      const bool is_sky = sky_mask.at<std::uint8_t>(v, u) != 0;
      sky += is_sky;
      if (v > 0 && !is_sky && sky_mask.at<std::uint8_t>(v - 1, u) != 0) transitions.emplace_back(u, v);
    }
    if (sky == image.rows) ++out.columns_all_sky;
    if (sky == 0) ++out.columns_all_terrain;
  }
  std::vector<bool> keep(transitions.size(), true);
  if (options.dbscan) keep = dbscanKeep(transitions, options.dbscan_eps_px, options.dbscan_min_points);

  // Per column, the highest kept transition (transitions are ordered by column, then row).
  const int half =
      std::max(1, static_cast<int>(std::lround(camera.fy() * std::tan(options.confidence_window_deg * M_PI / 360))));
  int last_column = -1;
  for (std::size_t i = 0; i < transitions.size(); ++i) {
    if (!keep[i]) {
      ++out.removed_by_dbscan;
      continue;
    }
    cv::Point t = transitions[i];
    if (t.x == last_column) continue;
    last_column = t.x;
    if (options.snap_px > 0) t.y = snapped(grey, sky_mask, t, options.snap_px);
    SkylinePoint p;
    p.pixel = cv::Point2f(static_cast<float>(t.x), static_cast<float>(t.y - 0.5));  // the edge between the two
    std::uint8_t lo = 255, hi = 0;
    for (int v = std::max(0, t.y - half); v < std::min(grey.rows, t.y + half); ++v) {
      const std::uint8_t g = grey.at<std::uint8_t>(v, t.x);
      lo = std::min(lo, g), hi = std::max(hi, g);
    }
    p.confidence = std::min(1.0, std::max(0, hi - lo) / options.confidence_full_contrast);
    const Eigen::Vector3d ray = R_levelled_optical * camera.unproject(Eigen::Vector2d(p.pixel.x, p.pixel.y));
    p.yaw_offset_rad = std::atan2(ray.y(), ray.x());
    p.elevation_rad = std::atan2(ray.z(), std::hypot(ray.x(), ray.y()));
    out.points.push_back(p);
  }
  return R::success(std::move(out));
}

cv::Mat drawSkyline(const cv::Mat& image, const Skyline& skyline) {
  cv::Mat out;
  if (image.channels() == 1)
    cv::cvtColor(image, out, cv::COLOR_GRAY2BGR);
  else
    out = image.clone();
  const int r = std::max(1, out.cols / 400);
  for (const auto& p : skyline.points)
    cv::circle(out, cv::Point(cvRound(p.pixel.x), cvRound(p.pixel.y)), r,
               cv::Scalar(0, 255 * p.confidence, 255 * (1 - p.confidence)), cv::FILLED);
  return out;
}

}  // namespace planetary_perception::skyline

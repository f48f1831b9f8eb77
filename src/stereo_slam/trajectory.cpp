#include "planetary_perception/stereo_slam/trajectory.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numeric>
#include <sstream>

#include <Eigen/SVD>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace planetary_perception::stereo_slam {

namespace {

// A decimal stamp in seconds to integer nanoseconds without going through a double: EuRoC stamps
// (1.4e9 s) need 19 significant digits, a double keeps about 16.
bool parseStampNs(const std::string& s, std::int64_t* ns) {
  if (s.empty()) return false;
  if (s.find_first_of("eEnN") != std::string::npos) {  // exponent (or nan/inf): via double
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (*end != '\0' || !std::isfinite(v) || std::abs(v) > 9.2e9) return false;
    *ns = std::llround(v * 1e9);
    return true;
  }
  std::size_t i = 0;
  const bool negative = s[0] == '-';
  if (s[0] == '-' || s[0] == '+') i = 1;
  std::int64_t whole = 0, fraction = 0;
  int whole_digits = 0, fraction_digits = 0;
  for (; i < s.size() && std::isdigit(static_cast<unsigned char>(s[i])); ++i, ++whole_digits) {
    if (whole_digits >= 10) return false;  // beyond int64 nanoseconds
    whole = whole * 10 + (s[i] - '0');
  }
  bool round_up = false;
  if (i < s.size() && s[i] == '.') {
    for (++i; i < s.size() && std::isdigit(static_cast<unsigned char>(s[i])); ++i, ++fraction_digits) {
      if (fraction_digits < 9)
        fraction = fraction * 10 + (s[i] - '0');
      else if (fraction_digits == 9)
        round_up = s[i] >= '5';
    }
  }
  if (i != s.size() || whole_digits + fraction_digits == 0) return false;
  for (int d = fraction_digits; d < 9; ++d) fraction *= 10;
  const std::int64_t v = whole * 1'000'000'000 + fraction + (round_up ? 1 : 0);
  *ns = negative ? -v : v;
  return true;
}

std::string formatStamp(std::int64_t ns) {
  char buf[48];
  const std::int64_t a = ns < 0 ? -ns : ns;
  std::snprintf(buf, sizeof buf, "%s%lld.%09lld", ns < 0 ? "-" : "", static_cast<long long>(a / 1'000'000'000),
                static_cast<long long>(a % 1'000'000'000));
  return buf;
}

Eigen::Matrix3Xd positions(const std::vector<Pose>& poses) {
  Eigen::Matrix3Xd p(3, poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) p.col(static_cast<Eigen::Index>(i)) = poses[i].translation();
  return p;
}

// Fewer than two independent directions of spread leave a rotation about the line undetermined.
bool degenerate(const Eigen::Matrix3Xd& p) {
  const Eigen::Matrix3Xd c = p.colwise() - p.rowwise().mean();
  const Eigen::Vector3d sv = Eigen::JacobiSVD<Eigen::Matrix3d>(c * c.transpose()).singularValues();
  return !(sv(0) > 1e-18) || sv(1) < 1e-12 * sv(0);
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  const std::size_t n = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(n), v.end());
  if (v.size() % 2) return v[n];
  return 0.5 * (v[n] + *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(n)));
}

// 1, 2 or 5 times a power of ten, the largest not above x.
double niceLength(double x) {
  const double p = std::pow(10.0, std::floor(std::log10(x)));
  for (double m : {5.0, 2.0, 1.0})
    if (m * p <= x) return m * p;
  return p;
}

std::string formatMetres(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g m", v);
  return buf;
}

}  // namespace

Result<Trajectory> readTum(const std::string& path) {
  using R = Result<Trajectory>;
  std::ifstream in(path);
  if (!in) return R::failure(path + ": cannot open");
  Trajectory out;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const std::size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream fields(line);
    std::string stamp;
    double v[7];
    fields >> stamp;
    int n = 0;
    while (n < 7 && fields >> v[n]) ++n;
    std::string rest;
    const std::string where = path + ":" + std::to_string(number) + ": ";
    std::int64_t ns = 0;
    if (n != 7 || (fields >> rest) || !parseStampNs(stamp, &ns))
      return R::failure(where + "expected 'timestamp tx ty tz qx qy qz qw', got '" + line + "'");
    Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
    const double norm = q.norm();
    // A quaternion far from unit length is a wrong column order more likely than rounding.
    if (!std::isfinite(norm) || std::abs(norm - 1.0) > 0.1 || !std::isfinite(v[0] + v[1] + v[2]))
      return R::failure(where + "not a pose (quaternion norm " + std::to_string(norm) + "): '" + line + "'");
    out.push_back({ns, makePose(q.normalized(), Eigen::Vector3d(v[0], v[1], v[2]))});
  }
  if (in.bad()) return R::failure(path + ": read error");
  return R::success(std::move(out));
}

Status writeTum(const std::string& path, const Trajectory& trajectory) {
  std::ofstream out(path);
  if (!out) return Status::failure(path + ": cannot write");
  out << "# timestamp tx ty tz qx qy qz qw\n";
  for (const StampedPose& s : trajectory) {
    const Eigen::Quaterniond q(s.pose.linear());
    const Eigen::Vector3d& t = s.pose.translation();
    char buf[256];
    std::snprintf(buf, sizeof buf, " %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n", t.x(), t.y(), t.z(), q.x(), q.y(), q.z(),
                  q.w());
    out << formatStamp(s.stamp_ns) << buf;
  }
  if (!out.flush()) return Status::failure(path + ": cannot write");
  return okStatus();
}

Associated associate(const Trajectory& estimate, const Trajectory& truth, std::int64_t max_dt_ns) {
  Associated out;
  if (truth.empty()) return out;
  std::vector<std::size_t> order(truth.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return truth[a].stamp_ns < truth[b].stamp_ns; });
  Trajectory sorted_estimate = estimate;
  std::stable_sort(sorted_estimate.begin(), sorted_estimate.end(),
                   [](const StampedPose& a, const StampedPose& b) { return a.stamp_ns < b.stamp_ns; });
  for (const StampedPose& e : sorted_estimate) {
    const auto it = std::lower_bound(order.begin(), order.end(), e.stamp_ns,
                                     [&](std::size_t i, std::int64_t t) { return truth[i].stamp_ns < t; });
    std::size_t best = truth.size();
    std::int64_t best_dt = max_dt_ns + 1;
    for (auto c : {it, it == order.begin() ? order.end() : it - 1}) {
      if (c == order.end()) continue;
      const std::int64_t dt = std::abs(truth[*c].stamp_ns - e.stamp_ns);
      if (dt < best_dt) best_dt = dt, best = *c;
    }
    if (best == truth.size()) continue;
    out.estimate.push_back(e.pose);
    out.truth.push_back(truth[best].pose);
    out.stamps_ns.push_back(e.stamp_ns);
  }
  return out;
}

Result<Alignment> alignTrajectories(const std::vector<Pose>& estimate, const std::vector<Pose>& truth,
                                    bool with_scale) {
  using R = Result<Alignment>;
  if (estimate.size() != truth.size())
    return R::failure("alignment: " + std::to_string(estimate.size()) + " estimated and " +
                      std::to_string(truth.size()) + " true poses");
  if (estimate.size() < 3)
    return R::failure("alignment: " + std::to_string(estimate.size()) + " pose pairs, at least 3 are needed");
  const Eigen::Matrix3Xd src = positions(estimate), dst = positions(truth);
  if (degenerate(src) || degenerate(dst))
    return R::failure("alignment: the positions lie on a line or a point, the rotation is undetermined");
  const Eigen::Matrix4d T = Eigen::umeyama(src, dst, with_scale);
  Alignment a;
  a.scale = with_scale ? T.block<3, 1>(0, 0).norm() : 1.0;
  const Eigen::Matrix3d R_ = T.topLeftCorner<3, 3>() / a.scale;
  if (!std::isfinite(a.scale) || !(a.scale > 0) || !isRotation(R_, 1e-6))
    return R::failure("alignment: no valid transform (degenerate positions)");
  a.T_truth_estimate = makePose(R_, T.topRightCorner<3, 1>());
  return R::success(a);
}

Result<AteResult> absoluteTrajectoryError(const Associated& pairs, bool with_scale) {
  using R = Result<AteResult>;
  const auto alignment = alignTrajectories(pairs.estimate, pairs.truth, with_scale);
  if (!alignment) return R::failure("ATE: " + alignment.error());
  AteResult r;
  r.alignment = *alignment;
  r.poses = static_cast<int>(pairs.estimate.size());
  const Pose& T = r.alignment.T_truth_estimate;
  double sum_sq = 0, sum = 0;
  for (std::size_t i = 0; i < pairs.estimate.size(); ++i) {
    const Eigen::Vector3d p = T.linear() * (r.alignment.scale * pairs.estimate[i].translation()) + T.translation();
    const double e = (p - pairs.truth[i].translation()).norm();
    r.errors_m.push_back(e);
    sum_sq += e * e;
    sum += e;
    r.max_m = std::max(r.max_m, e);
  }
  r.rmse_m = std::sqrt(sum_sq / r.poses);
  r.mean_m = sum / r.poses;
  r.median_m = median(r.errors_m);
  return R::success(std::move(r));
}

Result<RpeResult> relativePoseError(const Associated& pairs, const std::vector<double>& lengths_m) {
  using R = Result<RpeResult>;
  const std::size_t n = std::min(pairs.estimate.size(), pairs.truth.size());
  std::vector<double> along(n, 0.0);  // distance travelled along the truth up to each pose
  for (std::size_t i = 1; i < n; ++i)
    along[i] = along[i - 1] + (pairs.truth[i].translation() - pairs.truth[i - 1].translation()).norm();
  RpeResult r;
  double t_sum = 0, r_sum = 0;
  for (std::size_t first = 0; first < n; ++first) {
    for (double length : lengths_m) {
      if (!(length > 0)) continue;
      // The first pose at least `length` further along (the KITTI devkit's lastFrameFromSegmentLength).
      const auto it =
          std::lower_bound(along.begin() + static_cast<std::ptrdiff_t>(first), along.end(), along[first] + length);
      if (it == along.end()) continue;
      const std::size_t last = static_cast<std::size_t>(it - along.begin());
      const Pose delta_truth = pairs.truth[first].inverse() * pairs.truth[last];
      const Pose delta_estimate = pairs.estimate[first].inverse() * pairs.estimate[last];
      const Pose error = delta_estimate.inverse() * delta_truth;
      t_sum += error.translation().norm() / length;
      r_sum += rotationAngle(error.linear()) * 180.0 / M_PI / length;
      ++r.segments;
    }
  }
  if (r.segments == 0) {
    std::ostringstream s;
    s << "RPE: the ground-truth path (" << (n ? along.back() : 0.0) << " m over " << n
      << " poses) is shorter than every segment length (";
    for (std::size_t i = 0; i < lengths_m.size(); ++i) s << (i ? ", " : "") << lengths_m[i];
    s << " m)";
    return R::failure(s.str());
  }
  r.translation_percent = 100.0 * t_sum / r.segments;
  r.rotation_deg_per_m = r_sum / r.segments;
  return R::success(r);
}

double pathLength(const std::vector<Pose>& poses) {
  double length = 0;
  for (std::size_t i = 1; i < poses.size(); ++i) length += (poses[i].translation() - poses[i - 1].translation()).norm();
  return length;
}

Status plotTrajectories(const std::string& png_path, const std::vector<Pose>& truth,
                        const std::vector<Pose>& aligned_estimate, const std::string& title,
                        const std::string& top_axes) {
  int a0 = 0, a1 = 1;
  if (top_axes == "xz")
    a1 = 2;
  else if (top_axes != "xy")
    return Status::failure("plot: top_axes must be xy or xz, not '" + top_axes + "'");
  if (truth.empty() && aligned_estimate.empty()) return Status::failure("plot: no poses to plot");

  double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
  for (const auto* poses : {&truth, &aligned_estimate})
    for (const Pose& T : *poses) {
      const double v[2] = {T.translation()(a0), T.translation()(a1)};
      if (!std::isfinite(v[0]) || !std::isfinite(v[1])) continue;
      for (int k = 0; k < 2; ++k) lo[k] = std::min(lo[k], v[k]), hi[k] = std::max(hi[k], v[k]);
    }
  if (!std::isfinite(lo[0])) return Status::failure("plot: no finite positions");

  const int width = 900, height = 800, left = 60, right = 30, top = 50, bottom = 80;
  const int area_w = width - left - right, area_h = height - top - bottom;
  const double span_x = std::max(hi[0] - lo[0], 1e-3), span_y = std::max(hi[1] - lo[1], 1e-3);
  const double px_per_m = 0.92 * std::min(area_w / span_x, area_h / span_y);  // equal aspect, a margin
  const double mid_x = 0.5 * (lo[0] + hi[0]), mid_y = 0.5 * (lo[1] + hi[1]);
  const auto pixel = [&](double x, double y) {
    return cv::Point2d(left + 0.5 * area_w + (x - mid_x) * px_per_m, top + 0.5 * area_h - (y - mid_y) * px_per_m);
  };
  const auto path = [&](const std::vector<Pose>& poses) {
    std::vector<cv::Point> points;
    for (const Pose& T : poses) {
      const cv::Point2d p = pixel(T.translation()(a0), T.translation()(a1));
      if (std::isfinite(p.x) && std::isfinite(p.y)) points.emplace_back(cvRound(p.x * 16), cvRound(p.y * 16));
    }
    return points;
  };

  cv::Mat img(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Rect area(left, top, area_w, area_h);
  // Grid at the scale bar's spacing, so the eye can read distances anywhere.
  const double step_m = niceLength(0.25 * area_w / px_per_m);
  const double x_first = std::ceil((mid_x - 0.5 * area_w / px_per_m) / step_m) * step_m;
  const double y_first = std::ceil((mid_y - 0.5 * area_h / px_per_m) / step_m) * step_m;
  for (double x = x_first; pixel(x, 0).x < left + area_w; x += step_m)
    cv::line(img, {cvRound(pixel(x, 0).x), top}, {cvRound(pixel(x, 0).x), top + area_h}, cv::Scalar(230, 230, 230));
  for (double y = y_first; pixel(0, y).y > top; y += step_m)
    cv::line(img, {left, cvRound(pixel(0, y).y)}, {left + area_w, cvRound(pixel(0, y).y)}, cv::Scalar(230, 230, 230));
  cv::rectangle(img, area, cv::Scalar(120, 120, 120));

  const cv::Scalar truth_colour(40, 40, 40), estimate_colour(0, 110, 240);
  const auto draw = [&](const std::vector<Pose>& poses, const cv::Scalar& colour) {
    const std::vector<cv::Point> points = path(poses);
    if (points.empty()) return;
    cv::polylines(img, points, false, colour, 2, cv::LINE_AA, 4);
    cv::circle(img, points.front(), 6 * 16, colour, cv::FILLED, cv::LINE_AA, 4);  // start
  };
  draw(truth, truth_colour);
  draw(aligned_estimate, estimate_colour);

  const int font = cv::FONT_HERSHEY_SIMPLEX;
  cv::putText(img, title, {left, 32}, font, 0.65, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  // Legend, top left inside the plot.
  const cv::Rect legend(left + 10, top + 10, 250, 60);
  cv::rectangle(img, legend, cv::Scalar(255, 255, 255), cv::FILLED);
  cv::rectangle(img, legend, cv::Scalar(160, 160, 160));
  const std::pair<const char*, cv::Scalar> entries[2] = {{"ground truth", truth_colour},
                                                         {"estimate (aligned)", estimate_colour}};
  for (int k = 0; k < 2; ++k) {
    const int y = legend.y + 20 + 25 * k;
    cv::line(img, {legend.x + 10, y}, {legend.x + 50, y}, entries[k].second, 2, cv::LINE_AA);
    cv::putText(img, entries[k].first, {legend.x + 60, y + 5}, font, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  // Scale bar below the plot, and the axes' names.
  const int bar_px = cvRound(step_m * px_per_m), bar_y = top + area_h + 35;
  cv::line(img, {left, bar_y}, {left + bar_px, bar_y}, cv::Scalar(0, 0, 0), 3);
  for (int x : {left, left + bar_px}) cv::line(img, {x, bar_y - 7}, {x, bar_y + 7}, cv::Scalar(0, 0, 0), 2);
  cv::putText(img, formatMetres(step_m) + " (grid spacing)", {left + bar_px + 12, bar_y + 6}, font, 0.5,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  const std::string axes = std::string("x right, ") + (a1 == 1 ? "y" : "z") + " up; start: dot";
  cv::putText(img, axes, {width - right - 260, bar_y + 6}, font, 0.5, cv::Scalar(80, 80, 80), 1, cv::LINE_AA);

  try {
    if (!cv::imwrite(png_path, img)) return Status::failure(png_path + ": cannot write");
  } catch (const cv::Exception& e) {
    return Status::failure(png_path + ": cannot write: " + e.what());
  }
  return okStatus();
}

}  // namespace planetary_perception::stereo_slam

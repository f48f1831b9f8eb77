#include "planetary_perception/skyline_localization/panorama.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace planetary_perception::skyline {

int PanoramaOptions::bins() const { return static_cast<int>(std::lround(360.0 / azimuth_step_deg)); }

std::string PanoramaOptions::problem() const {
  if (!(azimuth_step_deg > 0) || azimuth_step_deg > 10) return "azimuth_step_deg must be in (0, 10]";
  if (std::abs(bins() * azimuth_step_deg - 360.0) > 1e-9) return "azimuth_step_deg must divide 360";
  if (!(view_horizon_m > 0)) return "view_horizon_m must be positive";
  if (!(planet_radius_m > 0)) return "planet_radius_m must be positive";
  if (!(camera_height_m >= 0)) return "camera_height_m must be zero or positive";
  return "";
}

bool PanoramaOptions::operator==(const PanoramaOptions& o) const {
  return azimuth_step_deg == o.azimuth_step_deg && view_horizon_m == o.view_horizon_m && curvature == o.curvature &&
         (!curvature || planet_radius_m == o.planet_radius_m) && camera_height_m == o.camera_height_m;
}

PanoramaRenderer::PanoramaRenderer(const Dem& dem, const PanoramaOptions& options) : dem_(dem), options_(options) {
  // Level 0: the highest of each cell's four samples, which bounds the bilinear surface over it
  // (no data counts as -inf); level k + 1: the highest of 2 x 2 blocks of level k.
  const float kNone = -std::numeric_limits<float>::infinity();
  const int c0 = std::max(1, dem.cols() - 1), r0 = std::max(1, dem.rows() - 1);
  cv::Mat base(r0, c0, CV_32FC1);
  auto sample = [&](int r, int c) {
    const float z = dem.height.at<float>(std::min(r, dem.rows() - 1), std::min(c, dem.cols() - 1));
    return std::isfinite(z) ? z : kNone;
  };
  for (int r = 0; r < r0; ++r)
    for (int c = 0; c < c0; ++c)
      base.at<float>(r, c) = std::max({sample(r, c), sample(r, c + 1), sample(r + 1, c), sample(r + 1, c + 1)});
  pyramid_.push_back({base, 1.0});
  while (pyramid_.back().max.cols > 1 || pyramid_.back().max.rows > 1) {
    const cv::Mat& f = pyramid_.back().max;
    cv::Mat m((f.rows + 1) / 2, (f.cols + 1) / 2, CV_32FC1, cv::Scalar(kNone));
    for (int r = 0; r < f.rows; ++r)
      for (int c = 0; c < f.cols; ++c)
        m.at<float>(r / 2, c / 2) = std::max(m.at<float>(r / 2, c / 2), f.at<float>(r, c));
    pyramid_.push_back({m, pyramid_.back().cell_m * 2});
  }
}

Result<Panorama> PanoramaRenderer::render(double x_m, double y_m) const {
  const double ground = dem_.heightAt(x_m, y_m);
  if (!std::isfinite(ground))
    return Result<Panorama>::failure("no DEM height at (" + std::to_string(x_m) + ", " + std::to_string(y_m) + ")");
  return Result<Panorama>::success(renderFrom(x_m, y_m, ground + options_.camera_height_m));
}

Panorama PanoramaRenderer::renderFrom(double x_m, double y_m, double eye_z_m) const {
  return march(x_m, y_m, eye_z_m, true);
}

Panorama PanoramaRenderer::renderExhaustive(double x_m, double y_m, double eye_z_m) const {
  return march(x_m, y_m, eye_z_m, false);
}

Panorama PanoramaRenderer::march(double x_m, double y_m, double eye_z_m, bool skip) const {
  // Everything in grid units: u = column, v = row (south-going), distances and heights in cells.
  const double cell = dem_.cell_m;
  const double u0 = (x_m - dem_.x0_m) / cell, v0 = (dem_.y_max_m - y_m) / cell;
  const double u_max = dem_.cols() - 1, v_max = dem_.rows() - 1;
  const double horizon = options_.view_horizon_m / cell;
  const double drop = options_.curvature ? cell / (2 * options_.planet_radius_m) : 0.0;  // d^2 / 2R, in cells
  const double ez = eye_z_m / cell;
  const int top = skip ? static_cast<int>(pyramid_.size()) - 1 : 0;
  const int n = options_.bins();

  Panorama out;
  out.azimuth_step_rad = 2 * M_PI / n;
  out.elevation_rad.assign(n, static_cast<float>(-M_PI / 2));
  out.range_m.assign(n, 0.0f);
  for (int i = 0; i < n; ++i) {
    const double yaw = i * out.azimuth_step_rad;
    const double du = std::cos(yaw), dv = -std::sin(yaw);
    double best = -std::numeric_limits<double>::infinity(), best_d = 0;
    double d = 1e-3;
    int k = 0;
    while (d < horizon) {
      const double u = u0 + d * du, v = v0 + d * dv;
      if (u < 0 || v < 0 || u > u_max || v > v_max) break;  // the grid is convex: the ray has left
      const Level& level = pyramid_[k];
      const double size = static_cast<double>(1 << k);
      const int bu = std::min(static_cast<int>(u / size), level.max.cols - 1);
      const int bv = std::min(static_cast<int>(v / size), level.max.rows - 1);
      const double tu = du > 1e-12 ? ((bu + 1) * size - u) / du : du < -1e-12 ? (bu * size - u) / du : 1e30;
      const double tv = dv > 1e-12 ? ((bv + 1) * size - v) / dv : dv < -1e-12 ? (bv * size - v) / dv : 1e30;
      const double d_exit = std::min(horizon, d + std::max(0.0, std::min(tu, tv)));
      const double a = level.max.at<float>(bv, bu) / cell - ez;
      // The steepest this block could appear: its top at the nearest (a > 0) or farthest (a < 0) point.
      const double bound = (a > 0 ? a / d : a / d_exit) - drop * d;
      if (skip && bound <= best) {
        d = d_exit + 1e-9;
        k = std::min(k + 1, top);
        continue;
      }
      if (k > 0) {
        --k;
        continue;
      }
      // A DEM cell: along the ray the bilinear surface is a quadratic z(t) = al t^2 + be t + ga, so
      // the slope (z - ez) / t - drop t peaks at an end or at t* = sqrt((ga - ez) / (al - drop)).
      const float* row0 = dem_.height.ptr<float>(bv);
      const float* row1 = dem_.height.ptr<float>(std::min(bv + 1, dem_.rows() - 1));
      const int c1 = std::min(bu + 1, dem_.cols() - 1);
      const double z00 = row0[bu] / cell, z10 = row0[c1] / cell, z01 = row1[bu] / cell, z11 = row1[c1] / cell;
      if (std::isfinite(z00 + z10 + z01 + z11)) {
        const double p = z10 - z00, q = z01 - z00, s = z00 - z10 - z01 + z11;
        const double ax = u0 - bu, ay = v0 - bv;  // the cell's local coordinates are ax + du t, ay + dv t
        const double al = s * du * dv - drop, be = p * du + q * dv + s * (ax * dv + ay * du);
        const double ga = z00 + p * ax + q * ay + s * ax * ay - ez;
        auto slope = [&](double t) { return al * t + be + ga / t; };
        auto consider = [&](double t) {
          if (const double g = slope(t); g > best) best = g, best_d = t;
        };
        consider(d);
        consider(d_exit);
        if (al != 0 && ga / al > 0) {
          const double t = std::sqrt(ga / al);
          if (t > d && t < d_exit) consider(t);
        }
      }
      d = d_exit + 1e-9;
    }
    if (best_d > 0) {
      out.elevation_rad[i] = static_cast<float>(std::atan(best));
      out.range_m[i] = static_cast<float>(best_d * cell);
    }
  }
  return out;
}

cv::Mat terrainMask(const Panorama& panorama, int width, int rows, double min_elevation_deg, double max_elevation_deg) {
  cv::Mat mask(rows, width, CV_8UC1, cv::Scalar(0));
  const int n = panorama.bins();
  if (n == 0 || rows < 2) return mask;
  for (int c = 0; c < width; ++c) {
    const double yaw = M_PI / 2 - 2 * M_PI * c / width;  // compass azimuth c * 360 / width
    const int bin = ((static_cast<int>(std::lround(yaw / panorama.azimuth_step_rad)) % n) + n) % n;
    const double el = panorama.elevation_rad[bin] * 180 / M_PI;
    for (int r = 0; r < rows; ++r)
      if (max_elevation_deg - r * (max_elevation_deg - min_elevation_deg) / (rows - 1) <= el)
        mask.at<std::uint8_t>(r, c) = 255;
  }
  return mask;
}

}  // namespace planetary_perception::skyline

#include "planetary_perception/dense_mapping/dem.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace planetary_perception::dense_mapping {

namespace {

// Beyond this the resolution is surely a unit mistake (a 0.3 mm cell over a 30 m map).
constexpr double kMaxCells = 2e8;

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

bool finitePoint(const Point& p) { return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z); }

// The mean of the measured cells of `layer` within `radius` cells (Chebyshev) of each cell, by
// unnormalised box sums of values and of the measured mask; NaN where none is in reach.
cv::Mat neighbourMean(const cv::Mat& layer, const cv::Mat& measured, int radius) {
  cv::Mat values, weights;
  layer.convertTo(values, CV_64FC1);
  values.setTo(0, ~measured);  // only measured cells contribute, never NaN or filled ones
  measured.convertTo(weights, CV_64FC1, 1.0 / 255);
  const cv::Size window(2 * radius + 1, 2 * radius + 1);
  cv::Mat sums, counts;
  cv::boxFilter(values, sums, CV_64F, window, cv::Point(-1, -1), false, cv::BORDER_CONSTANT);
  cv::boxFilter(weights, counts, CV_64F, window, cv::Point(-1, -1), false, cv::BORDER_CONSTANT);
  cv::Mat mean(layer.size(), CV_32FC1, cv::Scalar(kNaN));
  for (int r = 0; r < mean.rows; ++r)
    for (int c = 0; c < mean.cols; ++c) {
      const double n = counts.at<double>(r, c);
      // Counts are whole numbers summed in double: above 0.5 means at least one cell.
      if (n > 0.5) mean.at<float>(r, c) = static_cast<float>(sums.at<double>(r, c) / n);
    }
  return mean;
}

}  // namespace

std::string DemOptions::problem() const {
  if (!(resolution_m > 0) || !std::isfinite(resolution_m)) return "resolution_m must be positive";
  if (fill_max_cells < 0) return "fill_max_cells must be zero or positive";
  if (!std::isfinite(sun_azimuth_deg)) return "sun_azimuth_deg must be finite";
  if (!(sun_elevation_deg > 0 && sun_elevation_deg <= 90)) return "sun_elevation_deg must be in (0, 90]";
  return "";
}

int DemLayers::cellsWithData() const {
  if (max.height.empty()) return 0;
  return cv::countNonZero(max.height == max.height);  // NaN is unequal to itself
}

Result<DemLayers> buildDem(const Cloud& points, const DemOptions& options) {
  if (const std::string p = options.problem(); !p.empty()) return Result<DemLayers>::failure("DEM: " + p);
  const double res = options.resolution_m;
  // Cell indices on the global grid of multiples of the resolution, so that maps of one site
  // built from different clouds share cell edges.
  long long ix_min = std::numeric_limits<long long>::max(), ix_max = std::numeric_limits<long long>::min();
  long long iy_min = ix_min, iy_max = ix_max;
  for (const Point& p : points) {
    if (!finitePoint(p)) continue;
    const auto ix = static_cast<long long>(std::floor(p.x / res)), iy = static_cast<long long>(std::floor(p.y / res));
    ix_min = std::min(ix_min, ix), ix_max = std::max(ix_max, ix);
    iy_min = std::min(iy_min, iy), iy_max = std::max(iy_max, iy);
  }
  if (ix_min > ix_max) return Result<DemLayers>::failure("DEM: the cloud has no finite point");
  const double cols_d = static_cast<double>(ix_max - ix_min + 1), rows_d = static_cast<double>(iy_max - iy_min + 1);
  if (cols_d * rows_d > kMaxCells)
    return Result<DemLayers>::failure("DEM: " + std::to_string(static_cast<long long>(cols_d)) + " x " +
                                      std::to_string(static_cast<long long>(rows_d)) + " cells of " +
                                      std::to_string(res) + " m is too many; is resolution_m right?");
  const int cols = static_cast<int>(cols_d), rows = static_cast<int>(rows_d);

  DemLayers out;
  for (Dem* d : {&out.max, &out.mean}) {
    d->cell_m = res;
    d->x0_m = (static_cast<double>(ix_min) + 0.5) * res;
    d->y_max_m = (static_cast<double>(iy_max) + 0.5) * res;
  }
  out.max.height = cv::Mat(rows, cols, CV_32FC1, cv::Scalar(-std::numeric_limits<float>::infinity()));
  cv::Mat sum(rows, cols, CV_64FC1, cv::Scalar(0));
  out.count = cv::Mat(rows, cols, CV_32SC1, cv::Scalar(0));
  for (const Point& p : points) {
    if (!finitePoint(p)) continue;
    // Row 0 is the north edge: rows count down from the highest y index.
    const int c = static_cast<int>(static_cast<long long>(std::floor(p.x / res)) - ix_min);
    const int r = static_cast<int>(iy_max - static_cast<long long>(std::floor(p.y / res)));
    float& top = out.max.height.at<float>(r, c);
    top = std::max(top, p.z);
    sum.at<double>(r, c) += p.z;
    ++out.count.at<int>(r, c);
  }
  out.mean.height = cv::Mat(rows, cols, CV_32FC1, cv::Scalar(kNaN));
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const int n = out.count.at<int>(r, c);
      if (n > 0)
        out.mean.height.at<float>(r, c) = static_cast<float>(sum.at<double>(r, c) / n);
      else
        out.max.height.at<float>(r, c) = kNaN;
    }

  out.filled = cv::Mat(rows, cols, CV_8UC1, cv::Scalar(0));
  if (options.fill_max_cells > 0) {
    const cv::Mat measured = out.count > 0;
    const cv::Mat max_fill = neighbourMean(out.max.height, measured, options.fill_max_cells);
    const cv::Mat mean_fill = neighbourMean(out.mean.height, measured, options.fill_max_cells);
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c) {
        if (measured.at<uchar>(r, c) || !std::isfinite(max_fill.at<float>(r, c))) continue;
        out.max.height.at<float>(r, c) = max_fill.at<float>(r, c);
        out.mean.height.at<float>(r, c) = mean_fill.at<float>(r, c);
        out.filled.at<uchar>(r, c) = 255;
      }
  }
  return Result<DemLayers>::success(out);
}

cv::Mat hillshade(const Dem& dem, double sun_azimuth_deg, double sun_elevation_deg) {
  const cv::Mat& z = dem.height;
  cv::Mat shade(z.size(), CV_8UC1, cv::Scalar(0));
  if (z.empty()) return shade;
  CV_Assert(z.type() == CV_32FC1);
  // Conventions: x is east (columns grow east), y is north, and row 0 is the north edge, so north
  // (+y) is up in the image and a row index grows southward. Azimuth is clockwise from north
  // (90 = east), aspect likewise: the compass direction the slope faces (its downhill direction).
  const double zenith = (90 - sun_elevation_deg) * M_PI / 180, azimuth = sun_azimuth_deg * M_PI / 180;
  const double cos_zenith = std::cos(zenith), sin_zenith = std::sin(zenith);
  const double eight_cells = 8 * dem.cell_m;
  // Cells on the border lack a neighbour and stay 0, as gdaldem does without -compute_edges.
  for (int r = 1; r + 1 < z.rows; ++r)
    for (int c = 1; c + 1 < z.cols; ++c) {
      // Horn's 3 x 3 window: a b c (north row) / d e f / g h i (south row).
      const float* n = z.ptr<float>(r - 1);
      const float* m = z.ptr<float>(r);
      const float* s = z.ptr<float>(r + 1);
      const float w[9] = {n[c - 1], n[c], n[c + 1], m[c - 1], m[c], m[c + 1], s[c - 1], s[c], s[c + 1]};
      if (!std::all_of(w, w + 9, [](float v) { return std::isfinite(v); })) continue;
      const double dz_dx = ((w[2] + 2 * w[5] + w[8]) - (w[0] + 2 * w[3] + w[6])) / eight_cells;  // eastward
      const double dz_dy = ((w[0] + 2 * w[1] + w[2]) - (w[6] + 2 * w[7] + w[8])) / eight_cells;  // northward
      const double slope = std::atan(std::hypot(dz_dx, dz_dy));
      // Downhill is -gradient = (-dz_dx east, -dz_dy north); its azimuth is atan2(east, north).
      const double aspect = std::atan2(-dz_dx, -dz_dy);
      const double lit = cos_zenith * std::cos(slope) + sin_zenith * std::sin(slope) * std::cos(azimuth - aspect);
      shade.at<uchar>(r, c) = static_cast<uchar>(std::lround(std::clamp(255 * lit, 1.0, 255.0)));
    }
  return shade;
}

Result<DemFiles> writeDem(const DemLayers& dem, const std::string& folder, double sun_azimuth_deg,
                          double sun_elevation_deg) {
  std::error_code ec;
  std::filesystem::create_directories(folder, ec);
  if (ec) return Result<DemFiles>::failure(folder + ": cannot create the folder: " + ec.message());
  DemFiles files{folder + "/dem.tif", folder + "/dem_mean.tif", folder + "/hillshade.png"};
  if (const Status s = writeDemGeoTiff(dem.max, files.dem_path, "planetary_perception dense map (max height per cell)");
      !s)
    return Result<DemFiles>::failure(s.error());
  if (const Status s =
          writeDemGeoTiff(dem.mean, files.mean_path, "planetary_perception dense map (mean height per cell)");
      !s)
    return Result<DemFiles>::failure(s.error());
  const cv::Mat shade = hillshade(dem.max, sun_azimuth_deg, sun_elevation_deg);
  bool written = false;
  std::string why = "OpenCV cannot write it";
  try {
    written = cv::imwrite(files.hillshade_path, shade);
  } catch (const cv::Exception& e) {
    why = e.what();
  }
  if (!written) return Result<DemFiles>::failure(files.hillshade_path + ": " + why);
  return Result<DemFiles>::success(files);
}

}  // namespace planetary_perception::dense_mapping

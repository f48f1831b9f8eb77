#include "planetary_perception/skyline_localization/matching.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <thread>

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

namespace planetary_perception::skyline {
namespace {

double wrapPi(double a) {
  a = std::remainder(a, 2 * M_PI);
  return a <= -M_PI ? a + 2 * M_PI : a;
}

int wrapIndex(long i, int n) { return static_cast<int>(((i % n) + n) % n); }

}  // namespace

std::string MatchOptions::problem() const {
  if (coarse_factor < 1) return "coarse_factor must be at least 1";
  if (coarse_minima < 1) return "coarse_minima must be at least 1";
  if (!(min_confidence >= 0 && min_confidence <= 1)) return "min_confidence must be in [0, 1]";
  if (min_points < 1) return "min_points must be at least 1";
  if (!(high_score >= 0 && high_score <= 1)) return "high_score must be in [0, 1]";
  if (!(ambiguity_radius_m >= 0) || !(max_spread_m >= 0)) return "ambiguity_radius_m and max_spread_m must be >= 0";
  if (!(max_ambiguity >= 0 && max_ambiguity <= 1)) return "max_ambiguity must be in [0, 1]";
  if (!(max_rmse_deg > 0)) return "max_rmse_deg must be positive";
  if (!(min_relief_deg >= 0)) return "min_relief_deg must be zero or positive";
  return "";
}

/// A skyline binned on the database's azimuth grid, fine and coarse: per bin the summed weights
/// (confidences), weighted elevations and weighted squared elevations.
struct SkylineMatcher::Query {
  int first = 0;                    // offset of fine[0], in fine bins counter-clockwise from the heading
  std::vector<float> w, wy;         // dense over the skyline's span of fine bins (zero where no point)
  cv::Mat spectrum_w, spectrum_wy;  // DFT (CCS) of the coarse W and W * y, 1 x coarse bins
  double sum_wy2 = 0;
  int points = 0;
  double mean_confidence = 0;
  double relief_rad = 0;  // highest minus lowest elevation of the points used
};

SkylineMatcher::SkylineMatcher(const SkylineDatabase& db, const MatchOptions& options) : db_(db), options_(options) {
  const int bins = db.render.bins();
  int f = std::max(1, options_.coarse_factor);
  while (bins % f != 0) --f;  // the coarse grid must tile the fine one
  options_.coarse_factor = f;
  coarse_bins_ = bins / f;
  const int n = db.grid.size();
  coarse_spectra_.assign(static_cast<std::size_t>(n) * 2 * coarse_bins_, 0.0f);
  cv::Mat r(1, coarse_bins_, CV_32F), r2(1, coarse_bins_, CV_32F), fr, fr2;
  for (int i = 0; i < n; ++i) {
    if (!db.valid[i]) continue;
    const std::int16_t* e = db.skyline(i);
    // Coarse bin J: the mean of the fine bins J*f - f/2 ... J*f + f/2 - 1 (centred on fine bin J*f).
    for (int J = 0; J < coarse_bins_; ++J) {
      double sum = 0, sum2 = 0;
      for (int t = -f / 2; t < f - f / 2; ++t) {
        const double y = e[wrapIndex(static_cast<long>(J) * f + t, bins)] * SkylineDatabase::kElevationUnitRad;
        sum += y, sum2 += y * y;
      }
      r.at<float>(J) = static_cast<float>(sum / f);
      r2.at<float>(J) = static_cast<float>(sum2 / f);
    }
    cv::dft(r, fr);
    cv::dft(r2, fr2);
    float* out = coarse_spectra_.data() + static_cast<std::size_t>(i) * 2 * coarse_bins_;
    std::copy(fr.ptr<float>(), fr.ptr<float>() + coarse_bins_, out);
    std::copy(fr2.ptr<float>(), fr2.ptr<float>() + coarse_bins_, out + coarse_bins_);
  }
}

SkylineMatcher::Query SkylineMatcher::prepare(const Skyline& skyline) const {
  Query q;
  const int bins = db_.render.bins(), f = options_.coarse_factor;
  const double step = 2 * M_PI / bins;
  cv::Mat w(1, coarse_bins_, CV_32F, cv::Scalar(0)), wy(1, coarse_bins_, CV_32F, cv::Scalar(0));
  double conf_sum = 0, lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const SkylinePoint& p : skyline.points) {
    if (p.confidence < options_.min_confidence || p.confidence <= 0) continue;
    const int k = static_cast<int>(std::lround(p.yaw_offset_rad / step));
    if (q.w.empty()) q.first = k;
    if (k < q.first) {  // widen the dense span downwards
      q.w.insert(q.w.begin(), q.first - k, 0.0f);
      q.wy.insert(q.wy.begin(), q.first - k, 0.0f);
      q.first = k;
    }
    if (k - q.first >= static_cast<int>(q.w.size()))
      q.w.resize(k - q.first + 1, 0.0f), q.wy.resize(k - q.first + 1, 0.0f);
    q.w[k - q.first] += static_cast<float>(p.confidence);
    q.wy[k - q.first] += static_cast<float>(p.confidence * p.elevation_rad);
    const int m = wrapIndex(std::lround(static_cast<double>(k) / f), coarse_bins_);
    w.at<float>(m) += static_cast<float>(p.confidence);
    wy.at<float>(m) += static_cast<float>(p.confidence * p.elevation_rad);
    q.sum_wy2 += p.confidence * p.elevation_rad * p.elevation_rad;
    conf_sum += p.confidence;
    lo = std::min(lo, p.elevation_rad), hi = std::max(hi, p.elevation_rad);
    ++q.points;
  }
  if (static_cast<int>(q.w.size()) > bins) q.points = 0;  // wider than 360 degrees: not a skyline
  cv::dft(w, q.spectrum_w);
  cv::dft(wy, q.spectrum_wy);
  q.mean_confidence = q.points ? conf_sum / q.points : 0;
  q.relief_rad = q.points ? hi - lo : 0;
  return q;
}

double SkylineMatcher::rmseAt(const Skyline& skyline, int candidate, double heading_rad) const {
  const int bins = db_.render.bins();
  const double step = 2 * M_PI / bins;
  const std::int16_t* e = db_.skyline(candidate);
  double sum = 0;
  int n = 0;
  for (const SkylinePoint& p : skyline.points) {
    if (p.confidence < options_.min_confidence || p.confidence <= 0) continue;
    const double j = (heading_rad + p.yaw_offset_rad) / step;
    const long j0 = static_cast<long>(std::floor(j));
    const double t = j - j0;
    const double r =
        (e[wrapIndex(j0, bins)] * (1 - t) + e[wrapIndex(j0 + 1, bins)] * t) * SkylineDatabase::kElevationUnitRad;
    sum += p.confidence * (p.elevation_rad - r) * (p.elevation_rad - r);
    ++n;
  }
  return n ? std::sqrt(sum / n) : std::numeric_limits<double>::infinity();
}

SkylineFix SkylineMatcher::match(const Skyline& skyline) const {
  SkylineFix fix;
  const CandidateGrid& grid = db_.grid;
  const int n = grid.size(), bins = db_.render.bins(), f = options_.coarse_factor;
  const double step = 2 * M_PI / bins;
  fix.candidates = n;
  fix.score_map = cv::Mat(grid.rows(), grid.cols(), CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  fix.headings_rad.assign(n, std::numeric_limits<float>::quiet_NaN());
  fix.rmses_rad.assign(n, std::numeric_limits<float>::infinity());
  const Query q = prepare(skyline);
  fix.points = q.points;
  fix.mean_confidence = q.mean_confidence;
  if (q.points < options_.min_points) {
    fix.message = "too few skyline points (" + std::to_string(q.points) +
                  " with confidence >= " + std::to_string(options_.min_confidence) + ", need " +
                  std::to_string(options_.min_points) + ")";
    return fix;
  }

  // Per candidate: coarse costs at all headings by one inverse DFT, then the best coarse minima
  // refined at every fine heading about them, and a parabola through the best fine cost.
  auto evaluate = [&](int i, std::vector<float>& r, std::vector<float>& r2, cv::Mat& a, cv::Mat& b, cv::Mat& cost) {
    const float* spectra = coarse_spectra_.data() + static_cast<std::size_t>(i) * 2 * coarse_bins_;
    const cv::Mat fr(1, coarse_bins_, CV_32F, const_cast<float*>(spectra));
    const cv::Mat fr2(1, coarse_bins_, CV_32F, const_cast<float*>(spectra + coarse_bins_));
    // sum_m W[m] R^2[S+m] - 2 WY[m] R[S+m]: correlations, i.e. DFT(R) times the conjugate of DFT(W).
    cv::mulSpectrums(fr2, q.spectrum_w, a, 0, true);
    cv::mulSpectrums(fr, q.spectrum_wy, b, 0, true);
    cv::scaleAdd(b, -2.0, a, a);
    cv::dft(a, cost, cv::DFT_INVERSE | cv::DFT_REAL_OUTPUT | cv::DFT_SCALE);
    const float* c = cost.ptr<float>();
    std::vector<int> minima;
    for (int S = 0; S < coarse_bins_; ++S)
      if (c[S] <= c[wrapIndex(S - 1, coarse_bins_)] && c[S] < c[wrapIndex(S + 1, coarse_bins_)]) minima.push_back(S);
    const int keep = std::min<int>(options_.coarse_minima, minima.size());
    std::partial_sort(minima.begin(), minima.begin() + keep, minima.end(), [&](int x, int y) { return c[x] < c[y]; });
    // The panorama twice over, so that any heading's window is one contiguous run.
    const std::int16_t* e = db_.skyline(i);
    for (int j = 0; j < 2 * bins; ++j) {
      r[j] = static_cast<float>(e[j < bins ? j : j - bins] * SkylineDatabase::kElevationUnitRad);
      r2[j] = r[j] * r[j];
    }
    const int span = static_cast<int>(q.w.size());
    auto fineCost = [&](long s) {
      const float* x = r.data() + wrapIndex(s + q.first, bins);
      const float* x2 = r2.data() + (x - r.data());
      float sum_w = 0, sum_wy = 0;
      for (int k = 0; k < span; ++k) sum_w += q.w[k] * x2[k], sum_wy += q.wy[k] * x[k];
      return std::max(0.0, q.sum_wy2 + sum_w - 2.0 * sum_wy);
    };
    double best = std::numeric_limits<double>::infinity();
    long best_s = 0;
    for (int k = 0; k < keep; ++k)
      for (long s = static_cast<long>(minima[k]) * f - f; s <= static_cast<long>(minima[k]) * f + f; ++s)
        if (const double v = fineCost(s); v < best) best = v, best_s = s;
    const double lo = fineCost(best_s - 1), hi = fineCost(best_s + 1), den = lo - 2 * best + hi;
    const double sub = den > 0 ? std::clamp(0.5 * (lo - hi) / den, -0.5, 0.5) : 0.0;
    fix.rmses_rad[i] = static_cast<float>(std::sqrt(best / q.points));
    fix.headings_rad[i] = static_cast<float>(wrapPi((best_s + sub) * step));
  };
  std::atomic<int> next{0};
  auto work = [&] {
    std::vector<float> r(2 * bins), r2(2 * bins);
    cv::Mat a, b, cost;
    for (int i; (i = next++) < n;)
      if (db_.valid[i]) evaluate(i, r, r2, a, b, cost);
  };
  const int threads = options_.threads > 0 ? options_.threads : std::max(1u, std::thread::hardware_concurrency());
  std::vector<std::thread> pool;
  for (int t = 1; t < std::min(threads, n); ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();

  // Best candidate, position scores, runner-up and spread.
  int best = -1;
  for (int i = 0; i < n; ++i)
    if (db_.valid[i] && (best < 0 || fix.rmses_rad[i] < fix.rmses_rad[best])) best = i;
  if (best < 0) {
    fix.message = "no valid candidate in the database";
    return fix;
  }
  fix.valid = true;
  fix.best_candidate = best;
  fix.rmse_rad = fix.rmses_rad[best];
  fix.heading_rad = fix.headings_rad[best];
  fix.cell_position = fix.position = grid.position(best);
  fix.ground_z_m = db_.ground_z_m[best];
  const double rmse_min = std::max(fix.rmse_rad, 1e-9);
  const double radius = options_.ambiguity_radius_m > 0 ? options_.ambiguity_radius_m : 1.5 * grid.spacing_m;
  fix.runner_up_rmse_rad = std::numeric_limits<double>::infinity();
  double w_sum = 0, spread2 = 0, heading2 = 0;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  Eigen::Matrix2d second = Eigen::Matrix2d::Zero();
  for (int i = 0; i < n; ++i) {
    if (!db_.valid[i]) continue;
    const double p = std::pow(rmse_min / std::max<double>(fix.rmses_rad[i], 1e-9), 2);
    fix.score_map.at<float>(i / grid.cols(), i % grid.cols()) =
        static_cast<float>(p / std::max(q.mean_confidence, 1e-9));
    const Eigen::Vector2d d = grid.position(i) - fix.cell_position;
    if (d.norm() > radius) fix.runner_up_rmse_rad = std::min<double>(fix.runner_up_rmse_rad, fix.rmses_rad[i]);
    if (p >= options_.high_score) {
      ++fix.good_candidates;
      w_sum += p;
      spread2 += p * d.squaredNorm();
      mean += p * d;
      second += p * d * d.transpose();
      heading2 += p * std::pow(wrapPi(fix.headings_rad[i] - fix.heading_rad), 2);
    }
  }
  fix.spread_m = std::sqrt(spread2 / w_sum);
  fix.ambiguity = std::isfinite(fix.runner_up_rmse_rad) ? fix.rmse_rad / std::max(fix.runner_up_rmse_rad, 1e-12) : 0;
  mean /= w_sum;
  const double quantum = grid.spacing_m * grid.spacing_m / 12;  // a uniform error over one cell
  fix.covariance.setZero();
  fix.covariance.topLeftCorner<2, 2>() =
      second / w_sum - mean * mean.transpose() + quantum * Eigen::Matrix2d::Identity();
  fix.covariance(2, 2) = heading2 / w_sum + step * step / 12;

  // Sub-grid: the stationary point of z = a + b x + c y + d x^2 + e x y + g y^2 fitted to the
  // scores of the best cell and its valid neighbours (grid units), when it is a maximum nearby.
  if (options_.subgrid) {
    const int bc = best % grid.cols(), br = best / grid.cols();
    Eigen::MatrixXd A(9, 6);
    Eigen::VectorXd z(9);
    int m = 0;
    for (int dr = -1; dr <= 1; ++dr)
      for (int dc = -1; dc <= 1; ++dc) {
        const int c = bc + dc, r = br + dr;
        if (c < 0 || r < 0 || c >= grid.cols() || r >= grid.rows()) continue;
        const float s = fix.score_map.at<float>(r, c);
        if (!std::isfinite(s)) continue;
        A.row(m) << 1, dc, dr, dc * dc, dc * dr, dr * dr;
        z(m++) = s;
      }
    if (m >= 6) {
      const Eigen::VectorXd k = A.topRows(m).colPivHouseholderQr().solve(z.head(m));
      Eigen::Matrix2d H;
      H << 2 * k(3), k(4), k(4), 2 * k(5);
      const Eigen::Vector2d g(k(1), k(2));
      if (H.determinant() > 0 && H(0, 0) < 0) {
        const Eigen::Vector2d offset = -H.inverse() * g;
        if (offset.cwiseAbs().maxCoeff() <= 1.0) fix.position = fix.cell_position + offset * grid.spacing_m;
      }
    }
  }

  // Acceptance.
  const double max_spread = options_.max_spread_m > 0 ? options_.max_spread_m : 1.5 * grid.spacing_m;
  char text[256];
  std::snprintf(text, sizeof text, "RMSE %.3f deg, runner-up beyond %.0f m %.3f deg (ambiguity %.2f), spread %.0f m",
                fix.rmse_rad * 180 / M_PI, radius, fix.runner_up_rmse_rad * 180 / M_PI, fix.ambiguity, fix.spread_m);
  fix.message = text;
  if (fix.rmse_rad * 180 / M_PI > options_.max_rmse_deg)
    fix.message = "rejected: the skyline fits nowhere (" + fix.message + ")";
  else if (fix.ambiguity > options_.max_ambiguity)
    fix.message = "rejected as ambiguous: a distant candidate fits nearly as well (" + fix.message + ")";
  else if (fix.spread_m > max_spread)
    fix.message = "rejected as ambiguous: the good candidates are spread out (" + fix.message + ")";
  else if (q.relief_rad * 180 / M_PI < options_.min_relief_deg)
    fix.message = "rejected as featureless: the skyline's relief is under " + std::to_string(options_.min_relief_deg) +
                  " deg (" + fix.message + ")";
  else
    fix.accepted = true;
  return fix;
}

std::string RefineOptions::problem() const {
  if (candidates < 1) return "candidates must be at least 1";
  if (levels < 0) return "levels must be zero or more";
  if (half < 1) return "half must be at least 1";
  if (!(reach > 0)) return "reach must be positive";
  return "";
}

SkylineFix refineFix(const SkylineFix& coarse, const Skyline& skyline, const SkylineDatabase& db, const Dem& dem,
                     const MatchOptions& match, const RefineOptions& options) {
  if (!coarse.valid || options.levels == 0) return coarse;
  // Seeds: the best local maxima of the grid's scores.
  const CandidateGrid& grid = db.grid;
  std::vector<int> seeds;
  for (int i = 0; i < grid.size(); ++i) {
    const float s = coarse.score_map.at<float>(i / grid.cols(), i % grid.cols());
    if (!std::isfinite(s)) continue;
    bool peak = true;
    for (int dr = -1; dr <= 1 && peak; ++dr)
      for (int dc = -1; dc <= 1 && peak; ++dc) {
        const int r = i / grid.cols() + dr, c = i % grid.cols() + dc;
        if ((dr || dc) && r >= 0 && c >= 0 && r < grid.rows() && c < grid.cols())
          peak = !(coarse.score_map.at<float>(r, c) > s);
      }
    if (peak) seeds.push_back(i);
  }
  std::sort(seeds.begin(), seeds.end(), [&](int a, int b) { return coarse.rmses_rad[a] < coarse.rmses_rad[b]; });
  seeds.resize(std::min<std::size_t>(seeds.size(), options.candidates));

  MatchOptions local = match;
  local.threads = 1;  // the grids are small: parallel over renders instead
  local.subgrid = true;
  BuildOptions build;
  build.threads = options.threads, build.progress = false;
  SkylineFix out = coarse;
  double best_rmse = std::numeric_limits<double>::infinity();
  std::vector<std::pair<Eigen::Vector2d, double>> refined;  // per seed: position, RMSE
  for (int seed : seeds) {
    Eigen::Vector2d centre = grid.position(seed);
    double spacing = grid.spacing_m, heading = coarse.headings_rad[seed], rmse = coarse.rmses_rad[seed];
    for (int level = 0; level < options.levels; ++level) {
      CandidateGrid g;
      g.centre_x_m = centre.x(), g.centre_y_m = centre.y();
      g.spacing_m = spacing * (level == 0 ? options.reach : 1.0) / options.half;
      g.span_x_m = g.span_y_m = 2 * options.half * g.spacing_m;
      const auto fine = buildDatabase(dem, g, db.render, build);
      if (!fine) break;
      const SkylineFix f = SkylineMatcher(*fine, local).match(skyline);
      if (!f.valid || f.rmse_rad > rmse) break;  // no better than the level before
      centre = f.position, heading = f.heading_rad, rmse = f.rmse_rad, spacing = g.spacing_m;
    }
    refined.emplace_back(centre, rmse);
    if (rmse < best_rmse) {
      best_rmse = rmse;
      out.position = centre, out.heading_rad = heading, out.rmse_rad = rmse;
      out.ground_z_m = dem.heightAt(centre.x(), centre.y());
      // The grid's quantisation replaced by the finest level's; the spread of good candidates stays.
      out.covariance.topLeftCorner<2, 2>() +=
          (spacing * spacing - grid.spacing_m * grid.spacing_m) / 12 * Eigen::Matrix2d::Identity();
      if (seed != coarse.best_candidate) {
        out.best_candidate = seed;
        out.cell_position = grid.position(seed);
      }
    }
  }
  // Ambiguity between refined seeds, when another lies beyond the radius.
  const double radius = match.ambiguity_radius_m > 0 ? match.ambiguity_radius_m : 1.5 * grid.spacing_m;
  for (const auto& [p, r] : refined)
    if ((p - out.position).norm() > radius) {
      out.runner_up_rmse_rad = std::min(r, coarse.runner_up_rmse_rad);
      out.ambiguity = out.rmse_rad / std::max(out.runner_up_rmse_rad, 1e-12);
    }
  if (out.runner_up_rmse_rad == coarse.runner_up_rmse_rad)
    out.ambiguity = out.rmse_rad / std::max(out.runner_up_rmse_rad, 1e-12);  // refined best, grid runner-up
  // How far the matched skyline is, seen from the fix.
  if (const auto pano = PanoramaRenderer(dem, db.render).render(out.position.x(), out.position.y()))
    out.median_range_m = skylineExtent(*pano, skyline, out.heading_rad).median_range_m;
  char text[200];
  std::snprintf(text, sizeof text,
                "; refined about %zu candidate(s): RMSE %.3f deg, ambiguity %.2f, skyline median range %.0f m",
                seeds.size(), out.rmse_rad * 180 / M_PI, out.ambiguity, out.median_range_m);
  out.message += text;
  if (out.accepted && out.ambiguity > match.max_ambiguity) {
    out.accepted = false;
    out.message = "rejected as ambiguous after refinement: " + out.message;  // an accepted fix's plain summary
  }
  if (out.accepted && options.min_skyline_range_m > 0 && out.median_range_m < options.min_skyline_range_m) {
    out.accepted = false;
    out.message = "rejected: the skyline is near terrain (median range " +
                  std::to_string(static_cast<int>(out.median_range_m)) +
                  " m), too sensitive to position: " + out.message;
  }
  return out;
}

SkylineExtent skylineExtent(const Panorama& panorama, const Skyline& skyline, double heading_rad) {
  SkylineExtent out;
  if (skyline.points.empty() || panorama.bins() == 0) return out;
  std::vector<float> ranges;
  float lo = std::numeric_limits<float>::infinity(), hi = -lo;
  for (const SkylinePoint& p : skyline.points) {
    const int bin =
        wrapIndex(std::lround((heading_rad + p.yaw_offset_rad) / panorama.azimuth_step_rad), panorama.bins());
    ranges.push_back(panorama.range_m[bin]);
    lo = std::min(lo, panorama.elevation_rad[bin]), hi = std::max(hi, panorama.elevation_rad[bin]);
  }
  std::nth_element(ranges.begin(), ranges.begin() + ranges.size() / 2, ranges.end());
  out.median_range_m = ranges[ranges.size() / 2];
  out.relief_rad = hi - lo;
  return out;
}

Panorama candidatePanorama(const SkylineDatabase& db, int candidate) {
  Panorama p;
  const int bins = db.render.bins();
  p.azimuth_step_rad = 2 * M_PI / bins;
  p.elevation_rad.resize(bins);
  p.range_m.assign(bins, 0.0f);
  const std::int16_t* e = db.skyline(candidate);
  for (int b = 0; b < bins; ++b) p.elevation_rad[b] = static_cast<float>(e[b] * SkylineDatabase::kElevationUnitRad);
  return p;
}

cv::Mat drawMatch(const SkylineDatabase& db, const SkylineFix& fix, const Skyline& skyline, int width, int rows) {
  cv::Mat out(rows, width, CV_8UC3, cv::Scalar(60, 30, 20));
  if (!fix.valid || skyline.points.empty()) return out;
  double lo = 1e9, hi = -1e9, left = -1e9, right = 1e9;
  for (const auto& p : skyline.points) {
    lo = std::min(lo, p.elevation_rad), hi = std::max(hi, p.elevation_rad);
    left = std::max(left, p.yaw_offset_rad), right = std::min(right, p.yaw_offset_rad);
  }
  const double span = std::max(20 * M_PI / 180, 1.3 * (left - right));
  const double centre = 0.5 * (left + right);
  const Panorama pano = candidatePanorama(db, fix.best_candidate);
  const int bins = pano.bins();
  auto yawAt = [&](int c) { return centre + span / 2 - span * c / (width - 1); };  // offsets from the heading
  for (int c = 0; c < width; ++c) {
    const double el =
        pano.elevation_rad[wrapIndex(std::lround((fix.heading_rad + yawAt(c)) / pano.azimuth_step_rad), bins)];
    lo = std::min(lo, el), hi = std::max(hi, el);
  }
  const double margin = std::max(0.5 * M_PI / 180, 0.15 * (hi - lo));
  lo -= margin, hi += margin;
  auto row = [&](double el) { return static_cast<int>(std::lround((hi - el) / (hi - lo) * (rows - 1))); };
  std::vector<cv::Point> line;
  for (int c = 0; c < width; ++c) {
    const double el =
        pano.elevation_rad[wrapIndex(std::lround((fix.heading_rad + yawAt(c)) / pano.azimuth_step_rad), bins)];
    cv::line(out, cv::Point(c, row(el)), cv::Point(c, rows - 1), cv::Scalar(110, 110, 110));
    line.emplace_back(c, row(el));
  }
  cv::polylines(out, line, false, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  for (const auto& p : skyline.points) {
    const int c = static_cast<int>(std::lround((centre + span / 2 - p.yaw_offset_rad) / span * (width - 1)));
    cv::circle(out, cv::Point(c, row(p.elevation_rad)), 2, cv::Scalar(0, 255 * p.confidence, 255 * (1 - p.confidence)),
               cv::FILLED);
  }
  return out;
}

}  // namespace planetary_perception::skyline

#include "planetary_perception/skyline_localization/matching.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>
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

/// A skyline on a panorama's azimuth bins, as offsets from the heading: per bin the summed
/// confidences and confidence-weighted elevations, dense over the skyline's span.
struct BinnedSkyline {
  int first = 0;             // offset of w[0], in bins counter-clockwise from the heading
  std::vector<float> w, wy;  // zero where no point
  double sum_wy2 = 0;
  int points = 0;
  double relief_rad = 0;  // highest minus lowest elevation
};

BinnedSkyline binSkyline(const Skyline& skyline, double step, double min_confidence) {
  BinnedSkyline q;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const SkylinePoint& p : skyline.points) {
    if (p.confidence < min_confidence || p.confidence <= 0) continue;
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
    q.sum_wy2 += p.confidence * p.elevation_rad * p.elevation_rad;
    lo = std::min(lo, p.elevation_rad), hi = std::max(hi, p.elevation_rad);
    ++q.points;
  }
  q.relief_rad = q.points ? hi - lo : 0;
  return q;
}

/// A panorama's elevations twice over, and their squares, so that any heading's window is one
/// contiguous run.
struct Unrolled {
  std::vector<float> e, e2;
  int bins = 0;
  template <typename T>
  void set(const T* elevation, int n, double unit = 1.0) {
    bins = n;
    e.resize(2 * n), e2.resize(2 * n);
    for (int j = 0; j < 2 * n; ++j) e[j] = static_cast<float>(elevation[j < n ? j : j - n] * unit), e2[j] = e[j] * e[j];
  }
  /// The confidence-weighted squared residual of the skyline with its heading at bin s.
  double cost(const BinnedSkyline& q, long s) const {
    const int at = wrapIndex(s + q.first, bins);
    using Map = Eigen::Map<const Eigen::VectorXf>;
    const Eigen::Index n = static_cast<Eigen::Index>(q.w.size());
    // Eigen's dot products are vectorised (a plain float loop is not, without -ffast-math).
    const float sum_w = Map(q.w.data(), n).dot(Map(e2.data() + at, n));
    const float sum_wy = Map(q.wy.data(), n).dot(Map(e.data() + at, n));
    return std::max(0.0, q.sum_wy2 + sum_w - 2.0 * sum_wy);
  }
  /// The lowest cost over headings [lo, hi] (bins) and its heading, refined by a parabola.
  std::pair<double, double> best(const BinnedSkyline& q, long lo, long hi) const {
    double c = std::numeric_limits<double>::infinity();
    long at = lo;
    for (long s = lo; s <= hi; ++s)
      if (const double v = cost(q, s); v < c) c = v, at = s;
    const double below = cost(q, at - 1), above = cost(q, at + 1), den = below - 2 * c + above;
    return {c, at + (den > 0 ? std::clamp(0.5 * (below - above) / den, -0.5, 0.5) : 0.0)};
  }
};

/// The offset (in steps, within +-1) of the minimum of a second-order surface fitted to a 3 x 3
/// patch of values (NaN where missing), when it is a minimum; needs 6 values.
std::optional<Eigen::Vector2d> quadraticMinimum(const double (&v)[3][3]) {
  Eigen::MatrixXd A(9, 6);
  Eigen::VectorXd z(9);
  int m = 0;
  for (int dr = -1; dr <= 1; ++dr)
    for (int dc = -1; dc <= 1; ++dc)
      if (std::isfinite(v[dr + 1][dc + 1])) {
        A.row(m) << 1, dc, dr, dc * dc, dc * dr, dr * dr;
        z(m++) = v[dr + 1][dc + 1];
      }
  if (m < 6) return std::nullopt;
  const Eigen::VectorXd k = A.topRows(m).colPivHouseholderQr().solve(z.head(m));
  Eigen::Matrix2d H;
  H << 2 * k(3), k(4), k(4), 2 * k(5);
  if (!(H.determinant() > 0 && H(0, 0) > 0)) return std::nullopt;
  const Eigen::Vector2d offset = -H.inverse() * Eigen::Vector2d(k(1), k(2));
  if (!(offset.cwiseAbs().maxCoeff() <= 1.0)) return std::nullopt;
  return offset;
}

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
  BinnedSkyline fine;
  cv::Mat spectrum_w, spectrum_wy;  // DFT (CCS) of the coarse W and W * y, 1 x coarse bins
  int points = 0;
  double mean_confidence = 0;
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
  double conf_sum = 0;
  q.fine = binSkyline(skyline, step, options_.min_confidence);
  for (const SkylinePoint& p : skyline.points) {
    if (p.confidence < options_.min_confidence || p.confidence <= 0) continue;
    const int m = wrapIndex(std::lround(std::lround(p.yaw_offset_rad / step) / static_cast<double>(f)), coarse_bins_);
    w.at<float>(m) += static_cast<float>(p.confidence);
    wy.at<float>(m) += static_cast<float>(p.confidence * p.elevation_rad);
    conf_sum += p.confidence;
  }
  q.points = q.fine.points;
  if (static_cast<int>(q.fine.w.size()) > bins) q.points = 0;  // wider than 360 degrees: not a skyline
  cv::dft(w, q.spectrum_w);
  cv::dft(wy, q.spectrum_wy);
  q.mean_confidence = q.points ? conf_sum / q.points : 0;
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
  auto evaluate = [&](int i, Unrolled& panorama, cv::Mat& a, cv::Mat& b, cv::Mat& cost) {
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
    panorama.set(db_.skyline(i), bins, SkylineDatabase::kElevationUnitRad);
    double best = std::numeric_limits<double>::infinity();
    double heading_bins = 0;
    for (int k = 0; k < keep; ++k) {
      const long centre = static_cast<long>(minima[k]) * f;
      if (const auto [fine_cost, at] = panorama.best(q.fine, centre - f, centre + f); fine_cost < best)
        best = fine_cost, heading_bins = at;
    }
    fix.rmses_rad[i] = static_cast<float>(std::sqrt(best / q.points));
    fix.headings_rad[i] = static_cast<float>(wrapPi(heading_bins * step));
  };
  std::atomic<int> next{0};
  auto work = [&] {
    Unrolled panorama;
    cv::Mat a, b, cost;
    for (int i; (i = next++) < n;)
      if (db_.valid[i]) evaluate(i, panorama, a, b, cost);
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
    double patch[3][3];
    for (int dr = -1; dr <= 1; ++dr)
      for (int dc = -1; dc <= 1; ++dc) {
        const int c = bc + dc, r = br + dr;
        const bool inside = c >= 0 && r >= 0 && c < grid.cols() && r < grid.rows();
        patch[dr + 1][dc + 1] = inside ? -fix.score_map.at<float>(r, c) : NAN;  // the scores' maximum
      }
    if (const auto offset = quadraticMinimum(patch)) fix.position = fix.cell_position + *offset * grid.spacing_m;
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
  else if (q.fine.relief_rad * 180 / M_PI < options_.min_relief_deg)
    fix.message = "rejected as featureless: the skyline's relief is under " + std::to_string(options_.min_relief_deg) +
                  " deg (" + fix.message + ")";
  else
    fix.accepted = true;
  return fix;
}

std::string RefineOptions::problem() const {
  if (method != "model" && method != "grid") return "method must be model or grid, not '" + method + "'";
  if (candidates < 1) return "candidates must be at least 1";
  if (finalists < 1) return "finalists must be at least 1";
  if (levels < 0) return "levels must be zero or more";
  if (half < 1) return "half must be at least 1";
  if (!(reach > 0)) return "reach must be positive";
  if (!(max_ambiguity >= 0 && max_ambiguity <= 1)) return "max_ambiguity must be in [0, 1]";
  return "";
}

namespace {

/// The horizon of a rendered panorama as the terrain points it lies on, over a span of azimuths. A
/// nearby position sees, to first order, the same crests: the upper envelope of the polyline
/// through them. Scoring a position on it projects those points instead of marching the DEM, so
/// the refinement can afford a dense search.
class CrestModel {
 public:
  CrestModel(const Panorama& panorama, const Eigen::Vector2d& xy, double eye_z, const PanoramaOptions& o, long from_bin,
             long to_bin)
      : bins_(panorama.bins()),
        step_(panorama.azimuth_step_rad),
        drop_(o.curvature ? 0.5 / o.planet_radius_m : 0.0),
        centre_((from_bin + to_bin) / 2) {
    for (long b = from_bin; b <= to_bin; ++b) {
      const int i = wrapIndex(b, bins_);
      const double r = panorama.range_m[i], yaw = i * step_;
      if (!(r > 0)) {
        if (!points_.empty()) points_.back().joined = false;
        continue;
      }
      // Neighbouring bins lie on one crest unless their ranges jump (one ridge ends before another).
      if (!points_.empty() && points_.back().joined)
        points_.back().joined = std::abs(points_.back().range - r) <= 0.05 * std::max(points_.back().range, r) + 10;
      points_.push_back({xy.x() + r * std::cos(yaw), xy.y() + r * std::sin(yaw),
                         eye_z + r * std::tan(panorama.elevation_rad[i]) + drop_ * r * r, r, static_cast<double>(b),
                         true});
    }
    if (!points_.empty()) points_.back().joined = false;
  }

  /// The elevations seen from (x, y, eye_z) on the panorama's bins, into out; -pi/2 where no
  /// crest falls, gaps between crests interpolated. Returns how far the crests turned in azimuth
  /// [bins]: their mean and standard deviation, which bound the heading search.
  std::pair<double, double> view(double x, double y, double eye_z, std::vector<float>& scratch, Unrolled& out) const {
    scratch.assign(bins_, static_cast<float>(-M_PI / 2));
    auto raise = [&](long j, double el) {
      float& e = scratch[wrapIndex(j, bins_)];
      e = std::max(e, static_cast<float>(el));
    };
    const double yaw_centre = wrapPi(centre_ * step_);
    long lo = std::numeric_limits<long>::max(), hi = std::numeric_limits<long>::min();
    double u0 = 0, el0 = 0, turn = 0, turn2 = 0;
    for (std::size_t k = 0; k < points_.size(); ++k) {
      const Point& p = points_[k];
      const double dx = p.x - x, dy = p.y - y, d = std::max(std::sqrt(dx * dx + dy * dy), 1e-3);
      double turn_rad = std::atan2(dy, dx) - yaw_centre;  // within +-pi of the span's centre
      turn_rad += turn_rad > M_PI ? -2 * M_PI : turn_rad < -M_PI ? 2 * M_PI : 0;
      const double u = centre_ + turn_rad / step_;
      const double el = std::atan((p.z - eye_z - drop_ * d * d) / d);
      raise(std::lround(u), el);
      if (k > 0 && points_[k - 1].joined && u != u0)
        for (long j = static_cast<long>(std::ceil(std::min(u, u0))); j <= std::floor(std::max(u, u0)); ++j)
          raise(j, el0 + (el - el0) * (j - u0) / (u - u0));
      lo = std::min(lo, std::lround(u)), hi = std::max(hi, std::lround(u));
      u0 = u, el0 = el;
      turn += u - p.bin, turn2 += (u - p.bin) * (u - p.bin);
    }
    long last = -1;  // the last bin a crest fell in, unwrapped
    for (long j = lo; j <= hi && hi - lo < bins_; ++j) {
      if (scratch[wrapIndex(j, bins_)] <= -M_PI / 2 + 1e-6) continue;
      if (last >= lo && j - last > 1) {
        const float a = scratch[wrapIndex(last, bins_)], b = scratch[wrapIndex(j, bins_)];
        for (long g = last + 1; g < j; ++g) scratch[wrapIndex(g, bins_)] = a + (b - a) * (g - last) / (j - last);
      }
      last = j;
    }
    out.set(scratch.data(), bins_);
    const double n = std::max<double>(points_.size(), 1), mean = turn / n;
    return {mean, std::sqrt(std::max(0.0, turn2 / n - mean * mean))};
  }

 private:
  struct Point {
    double x, y, z, range;
    double bin;   // where the panorama saw it (unwrapped)
    bool joined;  // on one crest with the next point
  };
  std::vector<Point> points_;
  int bins_;
  double step_, drop_;
  long centre_;
};

/// One seed's refined position, heading and RMSE, and the last level's spacing.
struct SeedResult {
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
  double heading_rad = 0, rmse_rad = std::numeric_limits<double>::infinity(), spacing_m = 0;
};

/// One seed's search: levels of (2 half + 1)^2 positions scored on the crest model of the best
/// panorama so far (the heading searched about the crests' turn), one panorama rendered at the
/// model's best and kept when it fits better; each level spans a third of the one before.
class ModelSearch {
 public:
  ModelSearch(const Eigen::Vector2d& seed, double seed_heading, const BinnedSkyline& q, const Dem& dem,
              const PanoramaRenderer& renderer, double grid_spacing, const RefineOptions& o)
      : q_(q),
        dem_(dem),
        renderer_(renderer),
        o_(o),
        position_(seed),
        span_(o.reach * grid_spacing),
        spacing_(grid_spacing) {
    auto first = renderer.render(seed.x(), seed.y());
    if (!first) return;
    panorama_ = std::move(*first);
    bins_ = panorama_.bins(), step_ = panorama_.azimuth_step_rad;
    near_check_ = std::lround(M_PI / 180 / step_);  // a rendered panorama's heading: within a degree
    rendered_.set(panorama_.elevation_rad.data(), bins_);
    const long b = std::lround(seed_heading / step_);
    std::tie(cost_, heading_bin_) = rendered_.best(q, b - near_check_, b + near_check_);
  }

  double cost() const { return cost_; }

  void level() {
    if (!std::isfinite(cost_)) return;
    const double spacing = span_ / o_.half;
    span_ /= 3;
    const long heading = std::lround(heading_bin_);
    const long margin = std::lround(10 * M_PI / 180 / step_);  // crests that may turn into view
    const CrestModel model(panorama_, position_, eyeAt(position_), renderer_.options(), heading + q_.first - margin,
                           heading + q_.first + static_cast<long>(q_.w.size()) + margin);
    // The heading is searched about the crests' mean turn, within twice their spread and a degree.
    auto score = [&](const Eigen::Vector2d& p) -> std::pair<double, double> {
      const double eye = eyeAt(p);
      if (!std::isfinite(eye)) return {std::numeric_limits<double>::infinity(), 0};
      const auto [turn, spread] = model.view(p.x(), p.y(), eye, scratch_, modelled_);
      const long centre = heading + std::lround(turn);
      const long window = std::min<long>(std::lround(M_PI / 180 / step_ + 2 * spread), bins_ / 8);
      return modelled_.best(q_, centre - window, centre + window);
    };
    const int side = 2 * o_.half + 1;
    std::vector<std::pair<double, double>> costs(side * side);
    int at = 0;
    for (int r = 0; r < side; ++r)
      for (int c = 0; c < side; ++c) {
        costs[r * side + c] = score(position_ + spacing * Eigen::Vector2d(c - o_.half, r - o_.half));
        if (costs[r * side + c].first < costs[at].first) at = r * side + c;
      }
    Eigen::Vector2d candidate = position_ + spacing * Eigen::Vector2d(at % side - o_.half, at / side - o_.half);
    double candidate_bin = costs[at].second;
    double patch[3][3];
    for (int dr = -1; dr <= 1; ++dr)
      for (int dc = -1; dc <= 1; ++dc) {
        const int r = at / side + dr, c = at % side + dc;
        patch[dr + 1][dc + 1] = r >= 0 && c >= 0 && r < side && c < side ? costs[r * side + c].first : NAN;
      }
    if (const auto offset = quadraticMinimum(patch)) {
      const Eigen::Vector2d p = candidate + spacing * *offset;
      if (const auto [cost, bin] = score(p); cost < costs[at].first) candidate = p, candidate_bin = bin;
    }
    // The model's best, rendered: kept only when the DEM agrees that it fits better.
    auto panorama = renderer_.render(candidate.x(), candidate.y());
    if (!panorama) return;
    rendered_.set(panorama->elevation_rad.data(), bins_);
    const long b = std::lround(candidate_bin);
    if (const auto [cost, bin] = rendered_.best(q_, b - near_check_, b + near_check_); cost < cost_) {
      cost_ = cost, heading_bin_ = bin, position_ = candidate, spacing_ = spacing;
      panorama_ = std::move(*panorama);
    }
  }

  SeedResult result() const {
    return {position_, wrapPi(heading_bin_ * step_), std::sqrt(cost_ / std::max(q_.points, 1)), spacing_};
  }

 private:
  double eyeAt(const Eigen::Vector2d& p) const {
    return dem_.heightAt(p.x(), p.y()) + renderer_.options().camera_height_m;
  }
  const BinnedSkyline& q_;
  const Dem& dem_;
  const PanoramaRenderer& renderer_;
  const RefineOptions& o_;
  Eigen::Vector2d position_;
  double span_, spacing_;  // the next level's half-span; the finest spacing kept
  Panorama panorama_;      // rendered at position_
  int bins_ = 0;
  double step_ = 0, heading_bin_ = 0, cost_ = std::numeric_limits<double>::infinity();
  long near_check_ = 0;
  Unrolled rendered_, modelled_;
  std::vector<float> scratch_;
};

/// fn(0 ... n - 1) over threads (0 = all cores).
template <typename F>
void parallelFor(std::size_t n, int threads, F fn) {
  std::atomic<std::size_t> next{0};
  auto work = [&] {
    for (std::size_t k; (k = next++) < n;) fn(k);
  };
  const std::size_t t = threads > 0 ? threads : std::max(1u, std::thread::hardware_concurrency());
  std::vector<std::thread> pool;
  for (std::size_t i = 1; i < std::min(t, n); ++i) pool.emplace_back(work);
  work();
  for (auto& p : pool) p.join();
}

/// The earlier refinement: every position of each level rendered as a database and matched.
SeedResult refineOnRenderedGrids(const Eigen::Vector2d& seed, double seed_heading, double seed_rmse,
                                 const Skyline& skyline, const SkylineDatabase& db, const Dem& dem,
                                 const MatchOptions& match, const RefineOptions& o) {
  MatchOptions local = match;
  local.threads = 1;  // the grids are small: parallel over renders instead
  local.subgrid = true;
  BuildOptions build;
  build.threads = o.threads, build.progress = false;
  SeedResult out{seed, seed_heading, seed_rmse, db.grid.spacing_m};
  for (int level = 0; level < o.levels; ++level) {
    CandidateGrid g;
    g.centre_x_m = out.position.x(), g.centre_y_m = out.position.y();
    g.spacing_m = out.spacing_m * (level == 0 ? o.reach : 1.0) / o.half;
    g.span_x_m = g.span_y_m = 2 * o.half * g.spacing_m;
    const auto fine = buildDatabase(dem, g, db.render, build);
    if (!fine) break;
    const SkylineFix f = SkylineMatcher(*fine, local).match(skyline);
    if (!f.valid || f.rmse_rad > out.rmse_rad) break;  // no better than the level before
    out = {f.position, f.heading_rad, f.rmse_rad, g.spacing_m};
  }
  return out;
}

}  // namespace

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

  const BinnedSkyline q = binSkyline(skyline, 2 * M_PI / db.render.bins(), match.min_confidence);
  const double radius = match.ambiguity_radius_m > 0 ? match.ambiguity_radius_m : 1.5 * grid.spacing_m;
  std::vector<SeedResult> results(seeds.size());
  if (options.method == "grid") {
    for (std::size_t k = 0; k < seeds.size(); ++k)
      results[k] = refineOnRenderedGrids(grid.position(seeds[k]), coarse.headings_rad[seeds[k]],
                                         coarse.rmses_rad[seeds[k]], skyline, db, dem, match, options);
  } else {
    // Every seed's first level, then the best finalists' other levels.
    const PanoramaRenderer renderer(dem, db.render);
    std::vector<std::optional<ModelSearch>> searches(seeds.size());
    parallelFor(seeds.size(), options.threads, [&](std::size_t k) {
      searches[k].emplace(grid.position(seeds[k]), coarse.headings_rad[seeds[k]], q, dem, renderer, grid.spacing_m,
                          options);
      searches[k]->level();
    });
    std::vector<std::size_t> order(seeds.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](auto a, auto b) { return searches[a]->cost() < searches[b]->cost(); });
    // The finalists, and the best seed beyond the ambiguity radius of the leader if none of them
    // is: the runner-up a fix is judged against must have been refined as far as the fix.
    const std::size_t n = std::min<std::size_t>(order.size(), options.finalists);
    auto farFromLeader = [&](std::size_t k) {
      return std::isfinite(searches[k]->cost()) &&
             (searches[k]->result().position - searches[order[0]]->result().position).norm() > radius;
    };
    std::vector<std::size_t> finalists(order.begin(), order.begin() + n);
    if (std::none_of(finalists.begin(), finalists.end(), farFromLeader))
      if (const auto far = std::find_if(order.begin() + n, order.end(), farFromLeader); far != order.end())
        finalists.push_back(*far);
    parallelFor(finalists.size(), options.threads, [&](std::size_t k) {
      for (int level = 1; level < options.levels; ++level) searches[finalists[k]]->level();
    });
    for (std::size_t k = 0; k < seeds.size(); ++k) results[k] = searches[k]->result();
  }

  SkylineFix out = coarse;
  double best_rmse = std::numeric_limits<double>::infinity();
  std::vector<std::pair<Eigen::Vector2d, double>> refined;  // per seed: position, RMSE
  for (std::size_t k = 0; k < seeds.size(); ++k) {
    const SeedResult& r = results[k];
    if (!std::isfinite(r.rmse_rad)) continue;
    refined.emplace_back(r.position, r.rmse_rad);
    if (r.rmse_rad < best_rmse) {
      best_rmse = r.rmse_rad;
      out.position = r.position, out.heading_rad = r.heading_rad, out.rmse_rad = r.rmse_rad;
      out.ground_z_m = dem.heightAt(r.position.x(), r.position.y());
      // The grid's quantisation replaced by the finest level's; the spread of good candidates stays.
      out.covariance.topLeftCorner<2, 2>() =
          coarse.covariance.topLeftCorner<2, 2>() +
          (r.spacing_m * r.spacing_m - grid.spacing_m * grid.spacing_m) / 12 * Eigen::Matrix2d::Identity();
      out.best_candidate = seeds[k];
      out.cell_position = grid.position(seeds[k]);
    }
  }
  // Ambiguity between refined seeds, when another lies beyond the radius.
  out.runner_up_rmse_rad = coarse.runner_up_rmse_rad;
  for (const auto& [p, r] : refined)
    if ((p - out.position).norm() > radius) out.runner_up_rmse_rad = std::min(out.runner_up_rmse_rad, r);
  out.ambiguity = out.rmse_rad / std::max(out.runner_up_rmse_rad, 1e-12);
  // How far the matched skyline is, seen from the fix.
  if (const auto pano = PanoramaRenderer(dem, db.render).render(out.position.x(), out.position.y()))
    out.median_range_m = skylineExtent(*pano, skyline, out.heading_rad).median_range_m;
  // Judged again on the refined fix: the grid's ambiguity and spread speak of its cells, which the
  // refinement has looked between; the runner-up is now the best refined seed beyond the radius.
  char text[240];
  std::snprintf(text, sizeof text,
                "refined about %zu candidate(s): RMSE %.3f deg, runner-up beyond %.0f m %.3f deg (ambiguity %.2f), "
                "skyline median range %.0f m",
                seeds.size(), out.rmse_rad * 180 / M_PI, radius, out.runner_up_rmse_rad * 180 / M_PI, out.ambiguity,
                out.median_range_m);
  out.message = text;
  out.accepted = false;
  if (out.rmse_rad * 180 / M_PI > match.max_rmse_deg)
    out.message = "rejected: the skyline fits nowhere (" + out.message + ")";
  else if (out.ambiguity > options.max_ambiguity)
    out.message =
        "rejected as ambiguous after refinement: a distant candidate fits nearly as well (" + out.message + ")";
  else if (q.relief_rad * 180 / M_PI < match.min_relief_deg)
    out.message = "rejected as featureless: the skyline's relief is under " + std::to_string(match.min_relief_deg) +
                  " deg (" + out.message + ")";
  else if (options.min_skyline_range_m > 0 && out.median_range_m < options.min_skyline_range_m)
    out.message = "rejected: the skyline is near terrain (median range " +
                  std::to_string(static_cast<int>(out.median_range_m)) + " m), too sensitive to position (" +
                  out.message + ")";
  else
    out.accepted = true;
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

// Matching a delineated skyline against a skyline database (the skyline paper's Section 3): for
// every candidate, the confidence-weighted RMSE at every heading, found with an FFT correlation on
// a coarse azimuth grid and refined at full resolution about the best coarse headings; position
// scores P = (RMSE_min / RMSE)^2 divided by the mean confidence; the best candidate refined by a
// second-order surface over its neighbours; and an ambiguity test that rejects fixes whose good
// candidates are spread out or whose runner-up far away is nearly as good.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "planetary_perception/skyline_localization/database.h"
#include "planetary_perception/skyline_localization/delineation.h"

namespace planetary_perception::skyline {

struct MatchOptions {
  int coarse_factor = 8;          ///< azimuth bins pooled for the coarse FFT search
  int coarse_minima = 3;          ///< best coarse headings refined per candidate
  double min_confidence = 0.0;    ///< skyline points below it are not used
  int min_points = 20;            ///< fewer usable points: no fix
  bool subgrid = true;            ///< second-order surface refinement of the best cell
  double high_score = 0.5;        ///< candidates with P (before the confidence division) above it are "good"
  double ambiguity_radius_m = 0;  ///< runner-up sought beyond this; 0 = 1.5 grid spacings
  // Acceptance.
  double max_ambiguity = 0.8;   ///< RMSE_best / RMSE_runner-up above it: rejected
  double max_spread_m = 0;      ///< spread of the good candidates above it: rejected; 0 = 1.5 grid spacings
  double max_rmse_deg = 1.0;    ///< best RMSE above it: rejected (the skyline does not fit anywhere)
  double min_relief_deg = 1.0;  ///< skyline flatter than this (highest minus lowest point): rejected as featureless
  int threads = 0;              ///< 0 = all cores
  std::string problem() const;
};

struct SkylineFix {
  bool valid = false;     ///< a best candidate exists (else message says why)
  bool accepted = false;  ///< and it passed the acceptance tests
  std::string message;
  int best_candidate = -1;
  Eigen::Vector2d cell_position = Eigen::Vector2d::Zero();  ///< the best candidate's position
  Eigen::Vector2d position = Eigen::Vector2d::Zero();       ///< sub-grid refined (dem frame)
  double ground_z_m = 0;
  double heading_rad = 0;  ///< yaw of the optical axis, REP 103, in (-pi, pi]
  double rmse_rad = 0, runner_up_rmse_rad = 0;
  double ambiguity = 1;  ///< rmse / runner-up rmse, (0, 1]
  double spread_m = 0;   ///< RMS distance of the good candidates from the best one
  double mean_confidence = 0;
  double median_range_m = 0;  ///< of the matched skyline seen from the fix (refined fixes only)
  int points = 0, candidates = 0, good_candidates = 0;
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();  ///< x, y [m^2], heading [rad^2]
  cv::Mat score_map;                ///< CV_32FC1, grid rows x cols (row 0 south), P per candidate, NaN invalid
  std::vector<float> headings_rad;  ///< best heading per candidate
  std::vector<float> rmses_rad;     ///< its RMSE
};

class SkylineMatcher {
 public:
  /// Precomputes coarse spectra of every candidate; keeps a reference to the database.
  explicit SkylineMatcher(const SkylineDatabase& db, const MatchOptions& options = {});

  SkylineFix match(const Skyline& skyline) const;

  /// The confidence-weighted RMSE of the skyline against one candidate at one heading.
  double rmseAt(const Skyline& skyline, int candidate, double heading_rad) const;

  const SkylineDatabase& database() const { return db_; }
  const MatchOptions& options() const { return options_; }

 private:
  struct Query;
  Query prepare(const Skyline& skyline) const;
  const SkylineDatabase& db_;
  MatchOptions options_;
  int coarse_bins_;
  std::vector<float> coarse_spectra_;  // per candidate: DFT (CCS) of R and of R^2, 2 * coarse_bins_ floats
};

/// Local refinement beyond the grid, since a skyline's features shift in azimuth by (offset /
/// range): 50 m off a grid point is a degree of heading on a ridge 3 km away. About each of the
/// best local maxima of the score map, levels of (2 half + 1)^2 positions over +-reach grid
/// spacings, then a third of the span before, each level about the best so far. `model` (the
/// default) scores those positions on a crest model: the terrain points on which a rendered
/// panorama's horizon lies, seen from each position (no DEM march, so the search can be dense),
/// and renders one panorama per level at the model's best to keep the true best; every seed gets
/// the first level, the best `finalists` the others. `grid` renders a panorama at every position
/// (each next level over +-1 spacing of the level before).
struct RefineOptions {
  std::string method = "model";  ///< model or grid
  int candidates = 24;           ///< best local maxima of the score map refined (the best refined one wins)
  int finalists = 4;             ///< model: the seeds best after the first level that go on to the others
  int levels = 4;                ///< 0 = no refinement
  int half = 9;                  ///< (2 half + 1)^2 positions per level
  double reach = 2.0;            ///< the first level spans +-reach grid spacings about its seed
  /// A refined fix is rejected when its RMSE over the best refined seed's beyond the ambiguity
  /// radius exceeds this (stricter than the grid's: refined, the true basin reaches its floor).
  double max_ambiguity = 0.6;
  /// Skylines whose median range (seen from the refined fix) is shorter are rejected: near terrain
  /// moves across the view with every metre, so it cannot place the camera (0: no test).
  double min_skyline_range_m = 1000;
  int threads = 0;
  std::string problem() const;
};

/// The coarse fix with position, heading and RMSE refined; ambiguity recomputed between refined
/// seeds farther apart than the ambiguity radius (else kept from the grid); rejected when the
/// skyline is near terrain. The DEM and render options must be the database's.
SkylineFix refineFix(const SkylineFix& coarse, const Skyline& skyline, const SkylineDatabase& db, const Dem& dem,
                     const MatchOptions& match, const RefineOptions& options = {});

/// How far and how distinctive the terrain is that a skyline's points look at from a panorama's
/// position with this heading: the median range and the relief (highest minus lowest elevation)
/// of the panorama over those azimuths; zeros for an empty skyline.
struct SkylineExtent {
  double median_range_m = 0, relief_rad = 0;
};
SkylineExtent skylineExtent(const Panorama& panorama, const Skyline& skyline, double heading_rad);

/// The panorama of a candidate as angles (radians), from the database.
Panorama candidatePanorama(const SkylineDatabase& db, int candidate);

/// The detected skyline (red to green by confidence) over the best candidate's rendered panorama
/// (white line on grey terrain), on an equirectangular strip about the fix's heading: what the
/// node publishes as its overlay.
cv::Mat drawMatch(const SkylineDatabase& db, const SkylineFix& fix, const Skyline& skyline, int width = 1200,
                  int rows = 300);

}  // namespace planetary_perception::skyline

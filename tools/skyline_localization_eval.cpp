// skyline_localization_eval: the whole skyline pipeline (sky segmentation, delineation, matching)
// on a query set, against the truth: position error (m and grid cells), heading error, acceptance,
// score-map PNGs. Queries are rendered on the DEM with the world's renderer (--render N) or read
// from a folder (skyline_render_queries, or real photographs with known pose and intrinsics). With
// --reference-horizon, real photographs are matched against a measured horizon profile instead of
// the DEM, for heading alone.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "planetary_perception/common/cli.h"
#include "planetary_perception/segmentation/segmenter.h"
#include "planetary_perception/skyline_localization/matching.h"
#include "skyline_query_rendering.h"

namespace pp = planetary_perception;
namespace sk = planetary_perception::skyline;
namespace fs = std::filesystem;

namespace {

constexpr double kDeg = M_PI / 180;

/// A one-candidate database from a horizon profile (CSV: yaw_deg,elevation_deg; REP 103 yaw);
/// azimuths it does not cover are left at -90 degrees.
pp::Result<sk::SkylineDatabase> horizonDatabase(const std::string& path, double step_deg) {
  std::ifstream in(path);
  if (!in) return pp::Result<sk::SkylineDatabase>::failure(path + ": cannot read the reference horizon");
  std::vector<std::pair<double, double>> profile;
  for (std::string line; std::getline(in, line);) {
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream s(line);
    double yaw, el;
    if (s >> yaw >> el) profile.emplace_back(yaw, el);
  }
  if (profile.size() < 2)
    return pp::Result<sk::SkylineDatabase>::failure(path + ": needs lines of yaw_deg,elevation_deg");
  sk::SkylineDatabase db;
  db.grid.span_x_m = db.grid.span_y_m = 0;
  db.render.azimuth_step_deg = step_deg;
  db.dem_identity = "horizon:" + path;
  const int bins = db.render.bins();
  db.valid = {1};
  db.ground_z_m = {0};
  db.elevation.assign(bins, static_cast<std::int16_t>(-M_PI / 2 / sk::SkylineDatabase::kElevationUnitRad));
  std::sort(profile.begin(), profile.end());
  for (std::size_t k = 0; k + 1 < profile.size(); ++k) {
    const auto [y0, e0] = profile[k];
    const auto [y1, e1] = profile[k + 1];
    if (y1 - y0 > 1.0) continue;  // a gap in the profile
    for (double yaw = y0; yaw <= y1; yaw += step_deg / 2) {
      const int bin = ((static_cast<int>(std::lround(yaw / step_deg)) % bins) + bins) % bins;
      const double el = e0 + (e1 - e0) * (yaw - y0) / std::max(1e-9, y1 - y0);
      db.elevation[bin] = static_cast<std::int16_t>(std::lround(el * kDeg / sk::SkylineDatabase::kElevationUnitRad));
    }
  }
  return pp::Result<sk::SkylineDatabase>::success(db);
}

cv::Mat scoreMapImage(const sk::SkylineFix& fix, int truth_col, int truth_row, int scale) {
  cv::Mat grey(fix.score_map.size(), CV_8UC1, cv::Scalar(0)), colour;
  double hi = 0;
  cv::minMaxLoc(fix.score_map, nullptr, &hi, nullptr, nullptr, fix.score_map == fix.score_map);
  for (int r = 0; r < grey.rows; ++r)
    for (int c = 0; c < grey.cols; ++c) {
      const float s = fix.score_map.at<float>(r, c);
      grey.at<std::uint8_t>(grey.rows - 1 - r, c) =
          std::isfinite(s) && hi > 0 ? cv::saturate_cast<std::uint8_t>(255 * s / hi) : 0;
    }
  cv::applyColorMap(grey, colour, cv::COLORMAP_VIRIDIS);
  cv::resize(colour, colour, colour.size() * scale, 0, 0, cv::INTER_NEAREST);
  const int bc = fix.best_candidate % fix.score_map.cols, br = fix.best_candidate / fix.score_map.cols;
  auto mark = [&](int c, int r, cv::Scalar col) {
    cv::rectangle(colour, cv::Rect(c * scale, (grey.rows - 1 - r) * scale, scale, scale), col, 2);
  };
  if (truth_col >= 0) mark(truth_col, truth_row, cv::Scalar(255, 255, 255));
  mark(bc, br, cv::Scalar(0, 0, 255));
  return colour;
}

}  // namespace

int main(int argc, char** argv) {
  std::string dem_path, queries_dir, database, out, mask = "truth", model, horizon;
  sk::DemLoadOptions load;
  sk::QueryRenderOptions qr;
  sk::CandidateGrid grid;
  sk::PanoramaOptions render;
  sk::MatchOptions mo;
  sk::DelineationOptions del;
  sk::RefineOptions refine;
  double span = 2000, distinctive_range = 1000, distinctive_relief = 1.0;
  int count = 0, seed = 1;
  bool curvature = false, quiet = false, on_grid = false;
  pp::CommandLine cli(
      "skyline_localization_eval",
      "Evaluates skyline localization on a DEM: queries rendered with --render N (positions in a square of\n"
      "--query-span-m about the grid centre, random headings, small pitch and roll) or read from --queries;\n"
      "sky masks from the renderer (--mask truth) or the segmentation model (--mask model); the database of\n"
      "--database (built there if missing) or built in memory. Writes report.csv and score maps to --out.\n"
      "With --reference-horizon (CSV yaw_deg,elevation_deg) and --queries of real photographs, only\n"
      "headings are estimated, against that horizon.");
  cli.option("dem", dem_path, "DEM file (any raster GDAL reads)");
  cli.option("queries", queries_dir, "query set folder (queries.yaml); with --render, where to write it");
  cli.option("render", count, "render this many queries on the DEM first (into --queries or --out/queries)");
  cli.option("seed", seed, "seed of the rendered queries");
  cli.option("query-span-m", qr.span_m, "rendered queries: side of their square [m]");
  cli.flag("on-grid", on_grid, "rendered queries: at candidate grid points (else anywhere in their square)");
  cli.option("width", qr.width, "rendered queries: image width [px]");
  cli.option("height", qr.height, "rendered queries: image height [px]");
  cli.option("hfov-deg", qr.hfov_deg, "rendered queries: horizontal field of view [deg]");
  cli.option("database", database, "skyline database file (built and saved there when missing)");
  cli.option("out", out, "report folder", true);
  cli.option("mask", mask, "sky masks: truth (the query set's) or model (segmentation)");
  cli.option("model", model, "sky / terrain ONNX model for --mask model");
  cli.option("snap-px", del.snap_px, "move skyline points to the strongest intensity step within this many rows");
  cli.option("reference-horizon", horizon, "heading-only mode: a horizon profile CSV (yaw_deg,elevation_deg)");
  cli.option("distinctive-range-m", distinctive_range,
             "distinctive skyline: its median range from the true position [m]");
  cli.option("distinctive-relief-deg", distinctive_relief, "distinctive skyline: its elevation relief in view [deg]");
  cli.option("span-m", span, "candidate grid side [m]");
  cli.option("spacing-m", grid.spacing_m, "candidate spacing [m]");
  cli.option("azimuth-step-deg", render.azimuth_step_deg, "panorama azimuth step [deg]");
  cli.option("view-horizon-m", render.view_horizon_m, "farthest terrain rendered [m]");
  cli.option("camera-height-m", render.camera_height_m, "camera above the ground [m] (queries and database)");
  cli.flag("curvature", curvature, "lower far terrain by the planet's curvature");
  cli.option("refine-method", refine.method, "local refinement: model (crest models) or grid (rendered grids)");
  cli.option("refine-levels", refine.levels, "local refinement levels beyond the grid (0: none)");
  cli.option("refine-candidates", refine.candidates, "best grid candidates refined");
  cli.option("refine-finalists", refine.finalists, "model refinement: seeds refined beyond the first level");
  cli.option("refine-half", refine.half, "refinement: (2 half + 1)^2 positions per level");
  cli.option("refine-reach", refine.reach, "first refinement level's half-span [grid spacings]");
  cli.option("refine-max-ambiguity", refine.max_ambiguity,
             "acceptance of a refined fix: largest RMSE / refined runner-up RMSE");
  cli.option("max-ambiguity", mo.max_ambiguity, "acceptance: largest RMSE / runner-up RMSE");
  cli.option("max-rmse-deg", mo.max_rmse_deg, "acceptance: largest RMSE [deg]");
  cli.option("source-crs", load.source_crs, "CRS of a DEM that carries none: auto, metric or e.g. EPSG:4326");
  cli.flag("quiet", quiet, "no progress bars");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  render.curvature = curvature;
  if (mask != "truth" && mask != "model") return cli.fail("--mask must be truth or model", 2);
  if (mask == "model" && model.empty()) return cli.fail("--mask model needs --model", 2);
  if (horizon.empty() && dem_path.empty()) return cli.fail("give --dem (or --reference-horizon)", 2);
  if (count > 0 && dem_path.empty()) return cli.fail("--render needs --dem", 2);
  if (count == 0 && queries_dir.empty()) return cli.fail("give --queries or --render N", 2);
  if (const std::string why = render.problem(); !why.empty()) return cli.fail(why, 2);
  if (const std::string why = refine.problem(); !why.empty()) return cli.fail("--refine-" + why, 2);
  fs::create_directories(out + "/score_maps");

  pp::Result<sk::Dem> dem = pp::Result<sk::Dem>::failure("no DEM");
  if (!dem_path.empty()) {
    dem = sk::loadDem(dem_path, load);
    if (!dem) return cli.fail(dem.error(), 1);
  }
  if (count > 0) {
    if (queries_dir.empty()) queries_dir = out + "/queries";
    qr.count = count, qr.seed = static_cast<std::uint64_t>(seed), qr.progress = !quiet;
    qr.camera_height_m = render.camera_height_m;
    if (on_grid) qr.grid_spacing_m = grid.spacing_m;
    const auto made = sk::renderQueries(*dem, qr, queries_dir);
    if (!made) return cli.fail(made.error(), 1);
  }
  const auto set = sk::loadQuerySet(queries_dir);
  if (!set) return cli.fail(set.error(), 1);
  const auto camera = pp::PinholeCamera::fromCameraInfo(set->camera_info);
  if (!camera) return cli.fail(queries_dir + "/camera_info: " + camera.error(), 1);

  // The database: a horizon profile, a file (built when missing) or built here.
  pp::Result<sk::SkylineDatabase> db = pp::Result<sk::SkylineDatabase>::failure("");
  double t_build = 0;
  if (!horizon.empty()) {
    db = horizonDatabase(horizon, render.azimuth_step_deg);
  } else {
    grid.centre_x_m = 0.5 * (dem->x0_m + dem->xMax()), grid.centre_y_m = 0.5 * (dem->yMin() + dem->y_max_m);
    grid.span_x_m = grid.span_y_m = span;
    if (!database.empty() && fs::exists(database)) {
      db = sk::loadDatabase(database);
      if (db) {
        if (const std::string why = sk::mismatch(*db, *dem, render, &grid); !why.empty())
          return cli.fail(database + ": " + why + " (delete it to rebuild)", 1);
      }
    } else {
      sk::BuildOptions build;
      build.progress = !quiet;
      const auto t0 = std::chrono::steady_clock::now();
      db = sk::buildDatabase(*dem, grid, render, build);
      t_build = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (db && !database.empty())
        if (const pp::Status s = sk::saveDatabase(*db, database); !s) return cli.fail(s.error(), 1);
    }
  }
  if (!db) return cli.fail(db.error(), 1);
  if (!set->dem_identity.empty() && dem && set->dem_identity != dem->identity)
    std::fprintf(stderr, "warning: the queries were rendered on another DEM (identity %s, this DEM %s)\n",
                 set->dem_identity.c_str(), dem->identity.c_str());
  const sk::SkylineMatcher matcher(*db, mo);
  std::optional<sk::PanoramaRenderer> truth_renderer;
  if (dem) truth_renderer.emplace(*dem, render);
  std::optional<pp::segmentation::Segmenter> segmenter;
  if (mask == "model") {
    auto s = pp::segmentation::Segmenter::load(model);
    if (!s) return cli.fail(s.error(), 1);
    segmenter = std::move(*s);
  }
  const int sky_class = segmenter ? segmenter->classIndex("sky") : -1;
  if (segmenter && sky_class < 0) return cli.fail(model + ": the model has no 'sky' class", 1);

  std::ofstream csv(out + "/report.csv");
  csv << "query,x_m,y_m,heading_deg,distinctive,median_range_m,relief_deg,points,mean_confidence,accepted,est_x_m,est_"
         "y_m,est_heading_deg,"
         "position_error_m,position_error_cells,heading_error_deg,rmse_deg,truth_rmse_deg,truth_best_heading_error_deg,"
         "sigma_position_m,sigma_heading_deg,ambiguity,spread_m,mask_iou,message\n";
  int n = 0, accepted = 0, within = 0, within_accepted = 0, heading_ok = 0;
  int distinctive_n = 0, distinctive_within = 0, distinctive_heading = 0, distinctive_accepted = 0;
  std::vector<double> heading_errors, position_errors, seconds;
  for (std::size_t i = 0; i < set->queries.size(); ++i) {
    const sk::Query& q = set->queries[i];
    const cv::Mat image = cv::imread(q.image, cv::IMREAD_GRAYSCALE);
    if (image.empty()) return cli.fail(q.image + ": cannot read", 1);
    const cv::Mat truth_mask = q.sky_mask.empty() ? cv::Mat() : cv::imread(q.sky_mask, cv::IMREAD_GRAYSCALE);
    const auto t0 = std::chrono::steady_clock::now();
    cv::Mat sky_mask = truth_mask;
    if (segmenter) {
      const auto seg = segmenter->run(image);
      if (!seg) return cli.fail(q.image + ": " + seg.error(), 1);
      sky_mask = pp::segmentation::Segmenter::mask(*seg, sky_class, 0.5, 200);
    }
    if (sky_mask.empty()) return cli.fail(q.image + ": no sky mask (give --mask model)", 1);
    const auto sky =
        sk::delineate(image, sky_mask, *camera, sk::levelledFromOptical(q.pitch_deg * kDeg, q.roll_deg * kDeg), del);
    if (!sky) return cli.fail(q.image + ": " + sky.error(), 1);
    sk::SkylineFix fix = matcher.match(*sky);
    if (refine.levels > 0 && dem) fix = sk::refineFix(fix, *sky, *db, *dem, mo, refine);
    seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    double iou = NAN;
    if (segmenter && !truth_mask.empty())
      iou = static_cast<double>(cv::countNonZero(sky_mask & truth_mask)) /
            std::max(1, cv::countNonZero(sky_mask | truth_mask));
    const double dpos = horizon.empty() ? (fix.position - Eigen::Vector2d(q.x_m, q.y_m)).norm() : 0;
    const Eigen::Vector2d cell_err = (fix.position - Eigen::Vector2d(q.x_m, q.y_m)) / db->grid.spacing_m;
    const double cells = std::max(std::abs(cell_err.x()), std::abs(cell_err.y()));
    const double dh = std::abs(std::remainder(fix.heading_rad - q.heading_deg * kDeg, 2 * M_PI)) / kDeg;
    // How distinctive the skyline is, from the true position: distant terrain with relief, or not.
    double median_range = NAN, relief = NAN;
    bool distinctive = false;
    if (truth_renderer && !sky->points.empty()) {
      if (const auto pano = truth_renderer->render(q.x_m, q.y_m)) {
        const sk::SkylineExtent extent = sk::skylineExtent(*pano, *sky, q.heading_deg * kDeg);
        median_range = extent.median_range_m;
        relief = extent.relief_rad / kDeg;
        distinctive = median_range >= distinctive_range && relief >= distinctive_relief;
      }
    }
    // The objective at the truth: a truth RMSE under the fix's means the search missed a better
    // pose; above it, the skyline itself prefers the wrong one (ambiguity or model error).
    double truth_rmse = NAN, truth_heading_error = NAN;
    if (dem && !sky->points.empty()) {
      sk::CandidateGrid at_truth;
      at_truth.centre_x_m = q.x_m, at_truth.centre_y_m = q.y_m, at_truth.span_x_m = at_truth.span_y_m = 0;
      sk::BuildOptions one;
      one.threads = 1, one.progress = false;
      if (const auto truth_db = sk::buildDatabase(*dem, at_truth, render, one)) {
        const sk::SkylineMatcher at(*truth_db, mo);
        truth_rmse = at.rmseAt(*sky, 0, q.heading_deg * kDeg) / kDeg;
        if (const sk::SkylineFix best = at.match(*sky); best.valid)
          truth_heading_error = std::abs(std::remainder(best.heading_rad - q.heading_deg * kDeg, 2 * M_PI)) / kDeg;
      }
    }
    ++n;
    if (fix.valid) {
      heading_errors.push_back(dh);
      position_errors.push_back(dpos);
    }
    // Within one grid cell: the estimate is at most one spacing off, east and north.
    const bool in_cell = fix.valid && cells <= 1.0;
    within += in_cell;
    accepted += fix.accepted;
    within_accepted += fix.accepted && in_cell;
    heading_ok += fix.valid && dh <= 0.3;
    if (distinctive) {
      ++distinctive_n;
      distinctive_within += in_cell;
      distinctive_heading += fix.valid && dh <= 0.3;
      distinctive_accepted += fix.accepted;
    }
    char name[64];
    std::snprintf(name, sizeof name, "%04zu", i);
    if (fix.valid) {
      const Eigen::Vector2d rel =
          Eigen::Vector2d(q.x_m - db->grid.centre_x_m, q.y_m - db->grid.centre_y_m) / db->grid.spacing_m;
      const int tc = static_cast<int>(std::lround(rel.x() + (db->grid.cols() - 1) / 2.0));
      const int tr = static_cast<int>(std::lround(rel.y() + (db->grid.rows() - 1) / 2.0));
      const bool inside = tc >= 0 && tr >= 0 && tc < db->grid.cols() && tr < db->grid.rows();
      cv::imwrite(
          out + "/score_maps/" + name + ".png",
          scoreMapImage(fix, inside ? tc : -1, tr, std::max(4, 400 / std::max(db->grid.cols(), db->grid.rows()))));
      cv::imwrite(out + "/score_maps/" + name + "_match.png", sk::drawMatch(*db, fix, *sky));
    }
    std::string message = fix.message;
    std::replace(message.begin(), message.end(), ',', ';');
    char line[512];
    std::snprintf(line, sizeof line,
                  "%s,%.2f,%.2f,%.3f,%d,%.0f,%.2f,%d,%.3f,%d,%.2f,%.2f,%.3f,%.2f,%.2f,%.3f,%.4f,%.4f,%.3f,%.2f,%.4f,%."
                  "3f,%.1f,%.4f,",
                  name, q.x_m, q.y_m, q.heading_deg, distinctive ? 1 : 0, median_range, relief, fix.points,
                  fix.mean_confidence, fix.accepted ? 1 : 0, fix.position.x(), fix.position.y(), fix.heading_rad / kDeg,
                  dpos, cells, dh, fix.rmse_rad / kDeg, truth_rmse, truth_heading_error,
                  std::sqrt(fix.covariance(0, 0) + fix.covariance(1, 1)), std::sqrt(fix.covariance(2, 2)) / kDeg,
                  fix.ambiguity, fix.spread_m, iou);
    csv << line << message << '\n';  // the message apart: a long one must not truncate the line
    if (!quiet)
      std::printf("%s: %s; error %.0f m (%.1f cells), heading %.3f deg\n", name, fix.message.c_str(), dpos, cells, dh);
  }
  auto pct = [&](int k, int of) { return of ? 100.0 * k / of : 0.0; };
  std::sort(heading_errors.begin(), heading_errors.end());
  const double median_h = heading_errors.empty() ? NAN : heading_errors[heading_errors.size() / 2];
  const double p90_h = heading_errors.empty() ? NAN : heading_errors[heading_errors.size() * 9 / 10];
  std::sort(seconds.begin(), seconds.end());
  std::printf("\n%d queries, %d candidates at %.0f m (%s masks%s):\n", n, db->grid.size(), db->grid.spacing_m,
              mask.c_str(), t_build > 0 ? (", database built in " + std::to_string(t_build) + " s").c_str() : "");
  if (horizon.empty())
    std::printf(
        "  within one grid cell: %d (%.1f %%); accepted: %d (%.1f %%), of which within one cell: %d (%.1f %%)\n",
        within, pct(within, n), accepted, pct(accepted, n), within_accepted, pct(within_accepted, accepted));
  if (truth_renderer)
    std::printf(
        "  distinctive skylines (median range >= %.0f m, relief >= %.1f deg): %d; within one cell: %d (%.1f %%), "
        "heading within 0.3 deg: %d (%.1f %%), accepted: %d (%.1f %%)\n",
        distinctive_range, distinctive_relief, distinctive_n, distinctive_within,
        pct(distinctive_within, distinctive_n), distinctive_heading, pct(distinctive_heading, distinctive_n),
        distinctive_accepted, pct(distinctive_accepted, distinctive_n));
  std::printf("  heading error: median %.3f deg, 90th percentile %.3f deg, within 0.3 deg: %d (%.1f %%)\n", median_h,
              p90_h, heading_ok, pct(heading_ok, n));
  std::printf("  time per query (segmentation + delineation + matching): median %.1f ms\n",
              1e3 * seconds[seconds.size() / 2]);
  std::printf("  report: %s/report.csv, score maps: %s/score_maps/\n", out.c_str(), out.c_str());
  return 0;
}

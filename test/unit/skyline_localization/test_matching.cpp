#include <cmath>

#include <gtest/gtest.h>

#include "../../../tools/skyline_query_rendering.h"
#include "planetary_perception/skyline_localization/matching.h"

namespace sk = planetary_perception::skyline;
namespace pp = planetary_perception;

namespace {

constexpr double kDeg = M_PI / 180;

struct World {
  sk::Dem dem;
  sk::SkylineDatabase db;
};

/// A DEM, its database on a 9 x 9 grid at 200 m, and a renderer for queries.
World makeWorld(const std::string& kind, double relief_m) {
  sk::SyntheticDemConfig cfg;
  cfg.kind = kind, cfg.size_m = 8000, cfg.cell_m = 40, cfg.relief_m = relief_m, cfg.seed = 3;
  World w{*sk::syntheticDem(cfg), {}};
  sk::CandidateGrid grid;
  grid.span_x_m = grid.span_y_m = 1600, grid.spacing_m = 200;
  sk::BuildOptions build;
  build.progress = false;
  sk::PanoramaOptions render;
  render.view_horizon_m = 12000;  // all of the DEM, as the query images see it
  w.db = *sk::buildDatabase(w.dem, grid, render, build);
  return w;
}

/// The skyline of a query rendered by the world's renderer, delineated from its exact sky mask.
sk::Skyline query(const World& w, double x, double y, double heading_deg, double pitch_deg, double roll_deg) {
  const pp::world::Scene scene = pp::world::terrainScene(sk::heightfieldOf(w.dem));
  const pp::world::Renderer renderer(scene);
  const pp::PinholeCamera cam(554, 554, 319.5, 159.5, 640, 320);  // 60 degrees wide
  pp::world::RenderOptions ro;
  ro.colour = false, ro.plain_beyond_terrain = false;
  const double eye = w.dem.heightAt(x, y) + w.db.render.camera_height_m;
  const auto view = renderer.render(cam, sk::queryPose({x, y, eye}, heading_deg, pitch_deg, roll_deg),
                                    pp::world::Lighting::sun(135, 35), ro);
  const auto sky = sk::delineate(view.image, cv::Mat(view.labels == pp::labels::kSky), cam,
                                 sk::levelledFromOptical(pitch_deg * kDeg, roll_deg * kDeg));
  EXPECT_TRUE(sky) << sky.error();
  return *sky;
}

TEST(Matching, RenderedQueryFromAGridPointIsFoundAtItsCellAndHeading) {
  const World w = makeWorld("mountains", 400);
  const int truth = 3 * 9 + 6;
  const Eigen::Vector2d p = w.db.grid.position(truth);
  const double heading = 117.3;
  const sk::Skyline sky = query(w, p.x(), p.y(), heading, 4, -1.5);
  ASSERT_GT(sky.points.size(), 500u);
  const sk::SkylineMatcher matcher(w.db);
  const sk::SkylineFix fix = matcher.match(sky);
  ASSERT_TRUE(fix.valid) << fix.message;
  EXPECT_EQ(fix.best_candidate, truth) << fix.message;
  EXPECT_NEAR(fix.heading_rad / kDeg, heading, 0.1);
  EXPECT_TRUE(fix.accepted) << fix.message;
  EXPECT_LT(fix.ambiguity, 0.5);
  EXPECT_LT((fix.position - p).norm(), 100);  // the sub-grid refinement stays inside the cell
  EXPECT_FLOAT_EQ(fix.score_map.at<float>(truth / 9, truth % 9) * fix.mean_confidence, 1.0f);
  // The FFT search finds the RMSE that direct evaluation gives at its heading.
  EXPECT_NEAR(fix.rmse_rad, matcher.rmseAt(sky, truth, fix.heading_rad), 0.02 * kDeg);
  EXPECT_LT(fix.rmse_rad, 0.1 * kDeg);
  // A wrong heading costs more.
  EXPECT_GT(matcher.rmseAt(sky, truth, fix.heading_rad + 2 * kDeg), 3 * fix.rmse_rad);
  const cv::Mat overlay = sk::drawMatch(w.db, fix, sky);
  EXPECT_EQ(overlay.type(), CV_8UC3);
}

TEST(Matching, RefinementBeyondTheGridRecoversAnOffGridPositionAndItsHeading) {
  const World w = makeWorld("mountains", 400);
  const Eigen::Vector2d p = w.db.grid.position(4 * 9 + 4) + Eigen::Vector2d(83, -61);  // half a cell off
  // Towards the farthest skyline from there (near terrain cannot place a camera, see below).
  const auto truth = sk::PanoramaRenderer(w.dem, w.db.render).render(p.x(), p.y());
  double heading = 0, farthest = 0;
  for (int h = -180; h < 180; h += 10) {
    std::vector<float> ranges;
    for (int k = -30; k <= 30; ++k) ranges.push_back(truth->range_m[((h + k + 360) % 360) * 20]);
    std::nth_element(ranges.begin(), ranges.begin() + 30, ranges.end());
    if (ranges[30] > farthest) farthest = ranges[30], heading = h + 3.7;
  }
  ASSERT_GT(farthest, 1500);
  const sk::Skyline sky = query(w, p.x(), p.y(), heading, 2, 1);
  const sk::SkylineMatcher matcher(w.db);
  const sk::SkylineFix coarse = matcher.match(sky);
  ASSERT_TRUE(coarse.valid) << coarse.message;
  sk::RefineOptions ro;
  ro.min_skyline_range_m = 0;
  const sk::SkylineFix fine = sk::refineFix(coarse, sky, w.db, w.dem, matcher.options(), ro);
  ASSERT_TRUE(fine.valid);
  // The grid alone is a cell off in position and off in heading by the parallax of the offset.
  EXPECT_LT((fine.position - p).norm(), 5) << fine.message;
  EXPECT_LT((fine.position - p).norm(), (coarse.position - p).norm());
  EXPECT_NEAR(fine.heading_rad / kDeg, heading, 0.05) << fine.message;
  EXPECT_LT(fine.rmse_rad, coarse.rmse_rad);
  EXPECT_GT(fine.median_range_m, 0);
  EXPECT_LT(fine.covariance(0, 0), coarse.covariance(0, 0));
  EXPECT_TRUE(fine.accepted) << fine.message;
  // The earlier method, a panorama rendered at every position, gets there less closely.
  ro.method = "grid", ro.levels = 3, ro.candidates = 3, ro.half = 3;
  const sk::SkylineFix grid = sk::refineFix(coarse, sky, w.db, w.dem, matcher.options(), ro);
  ASSERT_TRUE(grid.valid);
  EXPECT_LT((grid.position - p).norm(), 15) << grid.message;
  EXPECT_NEAR(grid.heading_rad / kDeg, heading, 0.3) << grid.message;
  EXPECT_LE(fine.rmse_rad, grid.rmse_rad);
  // Rejected when near terrain is demanded to be farther than this skyline is.
  ro = {};
  ro.min_skyline_range_m = 1e6;
  const sk::SkylineFix near = sk::refineFix(coarse, sky, w.db, w.dem, matcher.options(), ro);
  EXPECT_FALSE(near.accepted);
  EXPECT_NE(near.message.find("near terrain"), std::string::npos) << near.message;
}

TEST(Matching, RefinementOptionsAreChecked) {
  sk::RefineOptions ro;
  EXPECT_EQ(ro.problem(), "");
  ro.method = "simplex";
  EXPECT_NE(ro.problem().find("method"), std::string::npos);
  ro = {};
  ro.finalists = 0;
  EXPECT_NE(ro.problem().find("finalists"), std::string::npos);
}

TEST(Matching, FlatTerrainGivesAnAmbiguousRejectedFix) {
  const World w = makeWorld("plains", 3);
  const Eigen::Vector2d p = w.db.grid.position(40);
  const sk::Skyline sky = query(w, p.x(), p.y(), 30, 2, 0);
  ASSERT_GT(sky.points.size(), 500u);
  const sk::SkylineFix fix = sk::SkylineMatcher(w.db).match(sky);
  ASSERT_TRUE(fix.valid) << fix.message;
  EXPECT_FALSE(fix.accepted) << fix.message;
  EXPECT_NE(fix.message.find("ambiguous"), std::string::npos) << fix.message;
  EXPECT_GT(fix.ambiguity, 0.8);
}

TEST(Matching, TooFewSkylinePointsGiveNoFix) {
  const World w = makeWorld("mountains", 400);
  sk::Skyline sky;
  sky.points.resize(5);
  const sk::SkylineFix fix = sk::SkylineMatcher(w.db).match(sky);
  EXPECT_FALSE(fix.valid);
  EXPECT_NE(fix.message.find("too few skyline points"), std::string::npos);
}

}  // namespace

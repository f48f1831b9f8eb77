#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>

#include "planetary_perception/skyline_localization/database.h"
#include "planetary_perception/skyline_localization/dem.h"

namespace sk = planetary_perception::skyline;
namespace fs = std::filesystem;

namespace {

std::string shared(const std::string& rel) { return std::string(PP_SHARED_DATA_DIR) + "/" + rel; }

TEST(Dem, BilinearHeightAndNoData) {
  sk::Dem dem;
  dem.height = (cv::Mat_<float>(2, 3) << 0, 10, 20, 30, 40, std::nanf(""));
  dem.x0_m = 100, dem.y_max_m = 50, dem.cell_m = 10;
  EXPECT_DOUBLE_EQ(dem.heightAt(105, 50), 5);      // half way along row 0
  EXPECT_DOUBLE_EQ(dem.heightAt(100, 45), 15);     // half way down column 0
  EXPECT_TRUE(std::isnan(dem.heightAt(115, 45)));  // next to the no-data sample
  EXPECT_TRUE(std::isnan(dem.heightAt(99, 45)));   // outside
}

TEST(Dem, SyntheticIsDeterministicAndRoundTripsThroughGeoTiff) {
  sk::SyntheticDemConfig cfg;
  cfg.size_m = 1200, cfg.cell_m = 20;
  const auto a = sk::syntheticDem(cfg), b = sk::syntheticDem(cfg);
  ASSERT_TRUE(a) << a.error();
  EXPECT_EQ(a->identity, b->identity);
  double lo, hi;
  cv::minMaxLoc(a->height, &lo, &hi);
  EXPECT_GT(hi - lo, 0.3 * cfg.relief_m);  // mountains, not a plain
  cfg.seed = 2;
  EXPECT_NE(sk::syntheticDem(cfg)->identity, a->identity);
  const std::string path = (fs::temp_directory_path() / "pp_test_dem.tif").string();
  ASSERT_TRUE(sk::saveDem(*a, path));
  const auto back = sk::loadDem(path);
  ASSERT_TRUE(back) << back.error();
  EXPECT_EQ(back->identity, a->identity);  // a database built on one meets the other
  EXPECT_DOUBLE_EQ(back->x0_m, a->x0_m);
  fs::remove(path);
  cfg.kind = "volcanoes";
  EXPECT_FALSE(sk::syntheticDem(cfg));
}

TEST(Dem, MissingOrUnreadableFilesAreRefusedNamingThem) {
  const auto missing = sk::loadDem("/nonexistent/dem.tif");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().find("/nonexistent/dem.tif"), std::string::npos);
  const std::string text = (fs::temp_directory_path() / "pp_not_a_dem.tif").string();
  {
    std::FILE* f = std::fopen(text.c_str(), "w");
    std::fputs("not a raster", f);
    std::fclose(f);
  }
  EXPECT_FALSE(sk::loadDem(text));
  fs::remove(text);
  sk::DemLoadOptions bad;
  bad.projection = "mercator";
  EXPECT_NE(sk::loadDem("x", bad).error().find("projection"), std::string::npos);
}

TEST(Dem, SrtmAsciiGridIsReprojectedToMetres) {
  const std::string path = shared("srtm_indian_peaks_small/SRTMGL3_40.09_-105.55_40.21_-105.35.asc");
  if (!fs::exists(path)) GTEST_SKIP() << "shared data absent: " << path;
  const auto dem = sk::loadDem(path);
  ASSERT_TRUE(dem) << dem.error();
  // 240 x 144 cells of 0.000833 deg at 40.15 N: 17.0 km east, 13.3 km north, cells of ~71 m.
  EXPECT_NEAR(dem->cell_m, 70.9, 1.0);
  EXPECT_NEAR(dem->xMax() - dem->x0_m, 17000, 600);
  EXPECT_NEAR(dem->y_max_m - dem->yMin(), 13340, 600);
  EXPECT_NEAR(0.5 * (dem->x0_m + dem->xMax()), 0, 100);                   // origin at the centre
  EXPECT_NE(dem->frame.find("WGS 84"), std::string::npos) << dem->frame;  // no CRS in the file: assumed
  double lo, hi;
  cv::minMaxLoc(dem->height, &lo, &hi, nullptr, nullptr, dem->height == dem->height);
  EXPECT_GT(lo, 1900);  // the file's heights run from 1943 to 3286 m
  EXPECT_LT(hi, 3300);
  EXPECT_GT(hi - lo, 1000);
  const auto utm = sk::loadDem(path, {"utm", 0, "auto"});
  ASSERT_TRUE(utm) << utm.error();
  EXPECT_GT(utm->x0_m, 400000);  // UTM 13N eastings
}

TEST(Dem, HydroshedsGeoTiffIsNearlyFlat) {
  const std::string path = shared("hydrosheds_fort_worth/dem.tif");
  if (!fs::exists(path)) GTEST_SKIP() << "shared data absent: " << path;
  const auto dem = sk::loadDem(path);
  ASSERT_TRUE(dem) << dem.error();
  double lo, hi;
  cv::minMaxLoc(dem->height, &lo, &hi, nullptr, nullptr, dem->height == dem->height);
  EXPECT_GE(lo, 140);
  EXPECT_LE(hi, 300);
  EXPECT_NEAR(dem->cell_m, 77, 15);
}

TEST(Database, RoundTripsAndRefusesAnotherDemOrACorruptFile) {
  sk::SyntheticDemConfig cfg;
  cfg.size_m = 2000, cfg.cell_m = 40;
  const auto dem = sk::syntheticDem(cfg);
  sk::CandidateGrid grid;
  grid.span_x_m = 400, grid.span_y_m = 200, grid.spacing_m = 100;
  sk::PanoramaOptions render;
  render.azimuth_step_deg = 0.5;
  sk::BuildOptions build;
  build.progress = false;
  const auto db = sk::buildDatabase(*dem, grid, render, build);
  ASSERT_TRUE(db) << db.error();
  EXPECT_EQ(grid.size(), 15);
  const std::string path = (fs::temp_directory_path() / "pp_test_skyline.db").string();
  ASSERT_TRUE(sk::saveDatabase(*db, path));
  const auto back = sk::loadDatabase(path);
  ASSERT_TRUE(back) << back.error();
  EXPECT_EQ(back->elevation, db->elevation);
  EXPECT_EQ(sk::mismatch(*back, *dem, render, &grid), "");
  cfg.seed = 9;
  EXPECT_NE(sk::mismatch(*back, *sk::syntheticDem(cfg), render).find("another DEM"), std::string::npos);
  sk::PanoramaOptions other = render;
  other.view_horizon_m = 3000;
  EXPECT_NE(sk::mismatch(*back, *dem, other).find("other options"), std::string::npos);
  fs::resize_file(path, fs::file_size(path) - 10);
  EXPECT_NE(sk::loadDatabase(path).error().find("truncated"), std::string::npos);
  fs::remove(path);
  EXPECT_NE(sk::loadDatabase(path).error().find("no such skyline database"), std::string::npos);
  grid.centre_x_m = 1e6;  // off the DEM
  EXPECT_FALSE(sk::buildDatabase(*dem, grid, render, build));
}

}  // namespace

// The dense map's DEM: heights per cell from known surfaces, hole filling within its limit, Horn's
// hillshade against its closed form, and the GeoTIFF / PNG files.
#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "planetary_perception/common/dem.h"
#include "planetary_perception/dense_mapping/dem.h"

using namespace planetary_perception;
using namespace planetary_perception::dense_mapping;
namespace fs = std::filesystem;

namespace {

Point point(double x, double y, double z) {
  Point p;
  p.x = static_cast<float>(x), p.y = static_cast<float>(y), p.z = static_cast<float>(z);
  p.r = p.g = p.b = 128;
  return p;
}

// The cell centre of (row, col).
double cellX(const Dem& d, int c) { return d.x0_m + c * d.cell_m; }
double cellY(const Dem& d, int r) { return d.y_max_m - r * d.cell_m; }

// z = a x + b y + c sampled every step over [x0, x1) x [y0, y1).
Cloud plane(double a, double b, double c, double x0, double x1, double y0, double y1, double step) {
  Cloud cloud;
  for (double x = x0 + step / 2; x < x1; x += step)
    for (double y = y0 + step / 2; y < y1; y += step) cloud.push_back(point(x, y, a * x + b * y + c));
  return cloud;
}

// Horn's hillshade of z = a x + b y in closed form: the sun vector on the unit normal.
double planeShade(double a, double b, double azimuth_deg, double elevation_deg) {
  const double az = azimuth_deg * M_PI / 180, el = elevation_deg * M_PI / 180;
  const double lit = (-a * std::sin(az) * std::cos(el) - b * std::cos(az) * std::cos(el) + std::sin(el)) /
                     std::sqrt(1 + a * a + b * b);
  return std::clamp(255 * lit, 1.0, 255.0);
}

}  // namespace

TEST(Dem, HeightfieldAndBoxAreReproducedPerCell) {
  // z = 0.5 sin(x / 3) + 0.1 y over 12 x 8.4 m, sampled every 2 cm, plus a 1 m box on top.
  auto terrain = [](double x, double y) { return 0.5 * std::sin(x / 3) + 0.1 * y; };
  auto inBox = [](double x, double y) { return x >= 3.0 && x < 4.5 && y >= -2.1 && y < -0.6; };
  Cloud cloud;
  for (double x = -6 + 0.01; x < 6; x += 0.02)
    for (double y = -4.2 + 0.01; y < 4.2; y += 0.02)
      cloud.push_back(point(x, y, terrain(x, y) + (inBox(x, y) ? 1 : 0)));
  DemOptions options;
  options.resolution_m = 0.3;
  const auto dem = buildDem(cloud, options);
  ASSERT_TRUE(dem.ok()) << dem.error();
  const Dem& max = dem->max;
  // Edges on multiples of 0.3 m: x -6 .. 6 (cells -20 .. 19), y -4.2 .. 4.2 (cells -14 .. 13).
  EXPECT_EQ(max.height.cols, 40);
  EXPECT_EQ(max.height.rows, 28);
  EXPECT_NEAR(max.x0_m, -5.85, 1e-9);
  EXPECT_NEAR(max.y_max_m, 4.05, 1e-9);
  EXPECT_EQ(dem->mean.height.size(), max.height.size());
  EXPECT_EQ(dem->cellsWithData(), 40 * 28);
  EXPECT_EQ(cv::countNonZero(dem->filled), 0);
  int box_cells = 0;
  for (int r = 0; r < max.height.rows; ++r)
    for (int c = 0; c < max.height.cols; ++c) {
      const double x = cellX(max, c), y = cellY(max, r);
      // The box's cells are exactly 3.0..4.5 by -2.1..-0.6: whole cells.
      const double box = inBox(x, y) ? 1 : 0;
      box_cells += inBox(x, y);
      // Mean over a cell = the centre's height to within the curvature and the sampling.
      EXPECT_NEAR(dem->mean.height.at<float>(r, c), terrain(x, y) + box, 0.005) << x << "," << y;
      // The max is the cell's highest point: at most half a cell's slope above the centre.
      const double half_rise = 0.15 * (0.5 / 3 + 0.1) * 2;
      EXPECT_GE(max.height.at<float>(r, c), dem->mean.height.at<float>(r, c)) << x << "," << y;
      EXPECT_LE(max.height.at<float>(r, c), terrain(x, y) + box + half_rise) << x << "," << y;
      EXPECT_GT(dem->count.at<int>(r, c), 200);
    }
  EXPECT_EQ(box_cells, 25);
}

TEST(Dem, MaxAndMeanOfACellWithTwoHeights) {
  Cloud cloud;
  for (int i = 0; i < 3; ++i) cloud.push_back(point(0.1, 0.1, 0.2));
  cloud.push_back(point(0.2, 0.2, 1.0));
  cloud.push_back(point(std::nan(""), 0, 0));  // ignored
  DemOptions options;
  options.resolution_m = 0.3;
  const auto dem = buildDem(cloud, options);
  ASSERT_TRUE(dem.ok()) << dem.error();
  ASSERT_EQ(dem->max.height.size(), cv::Size(1, 1));
  EXPECT_FLOAT_EQ(dem->max.height.at<float>(0, 0), 1.0f);
  EXPECT_FLOAT_EQ(dem->mean.height.at<float>(0, 0), 0.4f);
  EXPECT_EQ(dem->count.at<int>(0, 0), 4);
  EXPECT_NEAR(dem->max.x0_m, 0.15, 1e-12);
  EXPECT_NEAR(dem->max.y_max_m, 0.15, 1e-12);
}

TEST(Dem, HolesAreFilledWithinTheLimitOnly) {
  // A row of cells at y in [0, 1), x in [0, 10), 1 m cells, data in cells 0, 1 and 9 only:
  // with fill_max_cells 2, cells 2 and 3 are filled from measured cells, 4 to 6 are not (beyond
  // reach of the measured ones, and a filled cell does not seed another), 7 and 8 from cell 9.
  Cloud cloud;
  cloud.push_back(point(0.5, 0.5, 1.0));
  cloud.push_back(point(1.5, 0.5, 3.0));
  cloud.push_back(point(9.5, 0.5, 5.0));
  DemOptions options;
  options.resolution_m = 1.0;
  options.fill_max_cells = 2;
  const auto dem = buildDem(cloud, options);
  ASSERT_TRUE(dem.ok()) << dem.error();
  const cv::Mat& z = dem->max.height;
  ASSERT_EQ(z.size(), cv::Size(10, 1));
  EXPECT_FLOAT_EQ(z.at<float>(0, 2), 2.0f);  // mean of cells 0 and 1
  EXPECT_FLOAT_EQ(z.at<float>(0, 3), 3.0f);  // only cell 1 in reach
  EXPECT_TRUE(std::isnan(z.at<float>(0, 4)));
  EXPECT_TRUE(std::isnan(z.at<float>(0, 5)));
  EXPECT_TRUE(std::isnan(z.at<float>(0, 6)));
  EXPECT_FLOAT_EQ(z.at<float>(0, 7), 5.0f);
  EXPECT_FLOAT_EQ(dem->mean.height.at<float>(0, 8), 5.0f);
  EXPECT_EQ(dem->filled.at<uchar>(0, 2), 255);
  EXPECT_EQ(dem->filled.at<uchar>(0, 1), 0);
  EXPECT_EQ(dem->filled.at<uchar>(0, 4), 0);
  EXPECT_EQ(dem->count.at<int>(0, 2), 0);
  EXPECT_EQ(dem->cellsWithData(), 7);
  EXPECT_EQ(cv::countNonZero(dem->filled), 4);
  options.fill_max_cells = 0;
  EXPECT_EQ(buildDem(cloud, options)->cellsWithData(), 3);
}

TEST(Dem, HillshadeIsHornsClosedFormForAPlane) {
  DemOptions options;
  options.resolution_m = 0.25;
  const double azimuth = 315, elevation = 45;
  // Sun in the north-west: a plane rising to the south-east faces it, one rising to the north-west
  // faces away.
  const double a = 0.3, b = -0.3;
  const auto toward = buildDem(plane(a, b, 0, 0, 5, 0, 5, 0.05), options);
  const auto away = buildDem(plane(-a, -b, 0, 0, 5, 0, 5, 0.05), options);
  ASSERT_TRUE(toward.ok() && away.ok());
  const cv::Mat lit = hillshade(toward->mean, azimuth, elevation);
  const cv::Mat dark = hillshade(away->mean, azimuth, elevation);
  ASSERT_EQ(lit.type(), CV_8UC1);
  ASSERT_EQ(lit.size(), toward->mean.height.size());
  const cv::Rect inner(1, 1, lit.cols - 2, lit.rows - 2);
  EXPECT_GT(cv::mean(lit(inner))[0], cv::mean(dark(inner))[0] + 50);
  for (int r = 1; r + 1 < lit.rows; ++r)
    for (int c = 1; c + 1 < lit.cols; ++c) {
      EXPECT_NEAR(lit.at<uchar>(r, c), planeShade(a, b, azimuth, elevation), 1.0) << r << "," << c;
      EXPECT_NEAR(dark.at<uchar>(r, c), planeShade(-a, -b, azimuth, elevation), 1.0) << r << "," << c;
    }
  // Another sun and a plane rising northward only (east-west is level): lit from the south.
  const auto north = buildDem(plane(0, 0.5, 0, 0, 3, 0, 3, 0.05), options);
  const cv::Mat south_sun = hillshade(north->mean, 180, 30);
  EXPECT_NEAR(south_sun.at<uchar>(5, 5), planeShade(0, 0.5, 180, 30), 1.0);
  EXPECT_GT(south_sun.at<uchar>(5, 5), hillshade(north->mean, 0, 30).at<uchar>(5, 5));
  // Borders and cells next to a hole are 0.
  EXPECT_EQ(lit.at<uchar>(0, 5), 0);
  Dem holed = toward->mean;
  holed.height = holed.height.clone();
  holed.height.at<float>(6, 6) = std::nanf("");
  const cv::Mat around = hillshade(holed, azimuth, elevation);
  EXPECT_EQ(around.at<uchar>(5, 5), 0);
  EXPECT_EQ(around.at<uchar>(6, 6), 0);
  EXPECT_GT(around.at<uchar>(8, 8), 0);
}

TEST(Dem, FilesAreWrittenAndReadBack) {
  const std::string dir = ::testing::TempDir() + "/pp_dense_dem";
  fs::remove_all(dir);
  DemOptions options;
  options.resolution_m = 0.2;
  Cloud cloud = plane(0.1, 0.2, 1.0, -1, 1, 0, 1.6, 0.02);
  const auto dem = buildDem(cloud, options);
  ASSERT_TRUE(dem.ok()) << dem.error();
  const auto files = writeDem(*dem, dir + "/sub", options.sun_azimuth_deg, options.sun_elevation_deg);
  ASSERT_TRUE(files.ok()) << files.error();
  EXPECT_EQ(files->dem_path, dir + "/sub/dem.tif");
  for (const std::string& f : {files->dem_path, files->mean_path, files->hillshade_path})
    EXPECT_TRUE(fs::exists(f)) << f;
  const auto back = readDemGeoTiff(files->dem_path);
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_DOUBLE_EQ(back->x0_m, dem->max.x0_m);
  EXPECT_DOUBLE_EQ(back->y_max_m, dem->max.y_max_m);
  EXPECT_DOUBLE_EQ(back->cell_m, dem->max.cell_m);
  EXPECT_EQ(cv::norm(back->height, dem->max.height, cv::NORM_INF), 0.0);
  const auto mean = readDemGeoTiff(files->mean_path);
  ASSERT_TRUE(mean.ok()) << mean.error();
  EXPECT_EQ(cv::norm(mean->height, dem->mean.height, cv::NORM_INF), 0.0);
  const cv::Mat png = cv::imread(files->hillshade_path, cv::IMREAD_UNCHANGED);
  EXPECT_EQ(png.size(), dem->max.height.size());
  EXPECT_EQ(cv::norm(png, hillshade(dem->max, options.sun_azimuth_deg, options.sun_elevation_deg), cv::NORM_INF), 0.0);

  // A folder under a regular file cannot be made.
  const std::string file = dir + "/a_file";
  std::ofstream(file) << "x";
  const auto bad = writeDem(*dem, file + "/out", 315, 45);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().find(file + "/out"), std::string::npos) << bad.error();
  fs::remove_all(dir);
}

TEST(Dem, EmptyCloudAndBadOptionsFail) {
  DemOptions options;
  EXPECT_FALSE(buildDem(Cloud(), options).ok());
  Cloud nan_only;
  nan_only.push_back(point(std::nan(""), 1, 1));
  EXPECT_NE(buildDem(nan_only, options).error().find("no finite point"), std::string::npos);
  EXPECT_EQ(options.problem(), "");
  options.resolution_m = 0;
  EXPECT_NE(options.problem().find("resolution_m"), std::string::npos);
  EXPECT_FALSE(buildDem(plane(0, 0, 0, 0, 1, 0, 1, 0.1), options).ok());
  options = DemOptions();
  options.fill_max_cells = -1;
  EXPECT_NE(options.problem().find("fill_max_cells"), std::string::npos);
  options = DemOptions();
  options.sun_elevation_deg = 0;
  EXPECT_NE(options.problem().find("sun_elevation_deg"), std::string::npos);
  EXPECT_EQ(DemLayers().cellsWithData(), 0);
}

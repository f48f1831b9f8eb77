// The world's other products: close-up pairs with their similarity, ground-truth DEM export,
// sequence planning and the EuRoC layout, labelled horizon views.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "ncc.h"
#include "planetary_perception/common/labels.h"
#include "planetary_perception/world/closeup.h"
#include "planetary_perception/world/export.h"
#include "planetary_perception/world/horizon_views.h"
#include "planetary_perception/world/rigs.h"
#include "planetary_perception/world/sequence.h"

using namespace planetary_perception;
using namespace planetary_perception::world;
namespace fs = std::filesystem;

namespace {

using test::ncc;

}  // namespace

TEST(Closeup, SimilarityMapsTheContextOntoTheTarget) {
  CloseupConfig cfg;
  cfg.context_width = 400, cfg.context_height = 300, cfg.target_width = 320, cfg.target_height = 240;
  // Same light for both, so that only the geometry differs.
  cfg.target_sun_azimuth_deg = cfg.context_sun_azimuth_deg;
  cfg.target_sun_elevation_deg = cfg.context_sun_elevation_deg;
  const auto pair = renderCloseup(cfg);
  ASSERT_TRUE(pair.ok()) << pair.error();
  // By hand: scale = (f_t / d_t) / (f_c / d_c) with f = w / 2 / tan(hfov / 2).
  const double fc = 200 / std::tan(10 * M_PI / 180), ft = 160 / std::tan(12.5 * M_PI / 180);
  EXPECT_NEAR(pair->scale, (ft / 0.4) / (fc / 1.5), 1e-9);
  EXPECT_NEAR(pair->rotation_rad, 25 * M_PI / 180, 1e-9);
  EXPECT_LT(pair->max_parallax_px, 3.0);
  cv::Mat A(2, 3, CV_64F), warped, grey, mask;
  for (int i = 0; i < 6; ++i) A.at<double>(i / 3, i % 3) = pair->A_target_context(i / 3, i % 3);
  cv::cvtColor(pair->context, grey, cv::COLOR_BGR2GRAY);
  cv::warpAffine(grey, warped, A, pair->target.size(), cv::INTER_LINEAR);
  cv::warpAffine(cv::Mat(grey.size(), CV_8U, cv::Scalar(255)), mask, A, pair->target.size(), cv::INTER_NEAREST);
  cv::erode(mask, mask, cv::Mat(), cv::Point(-1, -1), 3);
  ASSERT_GT(cv::countNonZero(mask), 10000);
  // The context is 2.4 times coarser: compare at its resolution.
  cv::Mat target_blur;
  cv::GaussianBlur(pair->target, target_blur, cv::Size(0, 0), 1.2);
  const double aligned = ncc(warped, target_blur, mask);
  // Shifted by 40 target pixels (1 cm on the rock), the same images no longer line up.
  cv::Mat shift = A.clone();
  shift.at<double>(0, 2) += 40;
  cv::Mat off;
  cv::warpAffine(grey, off, shift, pair->target.size());
  const double misaligned = ncc(off, target_blur, mask);
  std::cout << "close-up NCC aligned " << aligned << ", shifted 40 px " << misaligned << "\n";
  EXPECT_GT(aligned, 0.7);
  EXPECT_LT(misaligned, aligned - 0.2);
  EXPECT_FALSE(renderCloseup([] {
                 CloseupConfig bad;
                 bad.target_distance_m = 0.0;
                 return bad;
               }())
                   .ok());
}

TEST(Export, DemIsTheTopSurfaceAndRoundTripsThroughGeoTiff) {
  SceneConfig cfg = SceneConfig::depot(true, 2);
  cfg.size_x_m = cfg.size_y_m = 2.0;
  const Scene scene = generateScene(cfg);
  const Renderer renderer(scene);
  const Dem dem = groundTruthDem(renderer, 0.02);
  ASSERT_EQ(dem.height.cols, 101);
  // On sand, away from objects, the DEM is the heightfield; at the tube's centre, its top.
  int sand = 0;
  for (int r = 0; r < dem.height.rows; r += 10)
    for (int c = 0; c < dem.height.cols; c += 10) {
      const double x = dem.x0_m + c * dem.cell_m, y = dem.y_max_m - r * dem.cell_m;
      const double z = dem.height.at<float>(r, c), ground = scene.ground.height(x, y);
      ASSERT_GE(z, ground - 1e-3) << x << "," << y;  // nothing under the sand
      if (z - ground < 1e-3) ++sand;
    }
  EXPECT_GT(sand, 50);
  const Eigen::Vector3d top = *scene.T_map_tube * Eigen::Vector3d(0, 0, cfg.tube_diameter_m / 2);
  const int c = static_cast<int>(std::lround((top.x() - dem.x0_m) / dem.cell_m));
  const int r = static_cast<int>(std::lround((dem.y_max_m - top.y()) / dem.cell_m));
  EXPECT_NEAR(dem.height.at<float>(r, c), top.z(), 0.002);

  const std::string path = ::testing::TempDir() + "/pp_dem.tif";
  ASSERT_TRUE(writeDemGeoTiff(dem, path, kGroundTruthDemSource).ok());
  const auto back = readDemGeoTiff(path);
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_DOUBLE_EQ(back->x0_m, dem.x0_m);
  EXPECT_DOUBLE_EQ(back->y_max_m, dem.y_max_m);
  EXPECT_DOUBLE_EQ(back->cell_m, dem.cell_m);
  EXPECT_EQ(cv::norm(back->height, dem.height, cv::NORM_INF), 0.0);
  EXPECT_TRUE(writeDemPointCloud(dem, ::testing::TempDir() + "/pp_dem.pcd").ok());
  EXPECT_FALSE(readDemGeoTiff("/nonexistent/dem.tif").ok());
  EXPECT_FALSE(writeDemGeoTiff(dem, "/nonexistent/dir/dem.tif", kGroundTruthDemSource).ok());
  fs::remove(path);
}

TEST(Sequence, LoopReturnsToItsStartWithPansAndSteadyStamps) {
  SceneConfig site = SceneConfig::site(3);
  site.size_x_m = site.size_y_m = 16.0;
  site.craters = site.mounds = 1;
  const Scene scene = generateScene(site);
  SequenceConfig cfg;
  cfg.loop_radius_x_m = 5.0;
  cfg.loop_radius_y_m = 4.0;
  cfg.pan_every_m = 10.0;
  const auto frames = planSequence(scene, cfg);
  ASSERT_TRUE(frames.ok()) << frames.error();
  const auto& f = *frames;
  ASSERT_GT(f.size(), 100u);
  // Closed loop: the last frame is within one step of the first.
  EXPECT_LT((f.back().T_map_base.translation() - f.front().T_map_base.translation()).head<2>().norm(), 0.1);
  int panning = 0;
  for (std::size_t i = 1; i < f.size(); ++i) {
    EXPECT_EQ(f[i].stamp_ns - f[i - 1].stamp_ns, 200'000'000) << i;
    panning += std::abs(f[i].pan_deg) > 1e-9;
    // Camera on the mast: 1.5 m above the base (along the base's up axis).
    const Eigen::Vector3d cam_in_base = f[i].T_map_base.inverse() * f[i].T_map_left().translation();
    EXPECT_NEAR(cam_in_base.z(), 1.5, 1e-9);
  }
  // Perimeter about 28.4 m: two pans of (4 x 60 deg) / (30 deg/s x 0.2 s) frames each.
  EXPECT_GE(panning, 2 * 38);
  SequenceConfig too_big = cfg;
  too_big.loop_radius_x_m = 20;
  EXPECT_NE(planSequence(scene, too_big).error().find("does not fit"), std::string::npos);
}

TEST(Sequence, EurocLayoutHasTheFramesAndTheirGroundTruth) {
  SceneConfig site = SceneConfig::site(4);
  site.size_x_m = site.size_y_m = 12.0;
  const Scene scene = generateScene(site);
  SequenceConfig cfg;
  cfg.loop_radius_x_m = cfg.loop_radius_y_m = 3.0;
  cfg.max_frames = 4;
  cfg.scale = 0.25;
  const auto frames = planSequence(scene, cfg);
  ASSERT_TRUE(frames.ok());
  const StereoCamera rig = makeStereo(*rigSpec("construction"), cfg.scale);
  const std::string dir = ::testing::TempDir() + "/pp_euroc";
  fs::remove_all(dir);
  auto writer = EurocWriter::create(dir, rig, cfg, frames->front().T_mast_left);
  ASSERT_TRUE(writer.ok()) << writer.error();
  const Renderer renderer(scene);
  ASSERT_TRUE(renderSequence(
                  renderer, rig, cfg, *frames, 2,
                  [&](std::size_t, const SequenceFrame& f, const Renderer::StereoPair& p) {
                    return writer.value().write(f, p);
                  },
                  false)
                  .ok());
  ASSERT_TRUE(writer.value().close().ok());
  std::ifstream csv(dir + "/mav0/cam1/data.csv");
  std::string header, line;
  std::getline(csv, header);
  EXPECT_EQ(header, "#timestamp [ns],filename");
  int rows = 0;
  while (std::getline(csv, line)) {
    const std::string file = line.substr(line.find(',') + 1);
    const cv::Mat image = cv::imread(dir + "/mav0/cam1/data/" + file, cv::IMREAD_UNCHANGED);
    EXPECT_EQ(image.cols, rig.left().width()) << file;
    ++rows;
  }
  EXPECT_EQ(rows, 4);
  std::ifstream sensor(dir + "/mav0/cam0/sensor.yaml");
  std::stringstream text;
  text << sensor.rdbuf();
  EXPECT_NE(text.str().find("camera_model: pinhole"), std::string::npos);
  EXPECT_NE(text.str().find("T_BS:"), std::string::npos);
  fs::remove_all(dir);
}

TEST(HorizonViews, SkyAboveTerrainInEveryViewAndAnIndexOfThem) {
  const std::string dir = ::testing::TempDir() + "/pp_horizons";
  fs::remove_all(dir);
  HorizonViewsConfig cfg;
  cfg.views = 4;
  cfg.scenes = 1;
  cfg.scale = 0.1;
  cfg.min_pitch_deg = cfg.max_pitch_deg = 0;  // level cameras: the horizon crosses every image
  cfg.progress = false;
  const auto n = writeHorizonViews(cfg, dir);
  ASSERT_TRUE(n.ok()) << n.error();
  EXPECT_EQ(*n, 4);
  std::ifstream index(dir + "/index.csv");
  std::string line;
  std::getline(index, line);
  EXPECT_EQ(line, "image,labels");
  int rows = 0;
  while (std::getline(index, line)) {
    ++rows;
    const std::string image = line.substr(0, line.find(',')), labels = line.substr(line.find(',') + 1);
    const cv::Mat l = cv::imread(dir + "/" + labels, cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(l.empty()) << labels;
    EXPECT_EQ(cv::imread(dir + "/" + image, cv::IMREAD_UNCHANGED).size(), l.size());
    // Level camera: the top row is sky, the bottom row ground, and some of each.
    EXPECT_GT(cv::countNonZero(l.row(0) == labels::kSky), l.cols * 9 / 10) << labels;
    EXPECT_EQ(cv::countNonZero(l.row(l.rows - 1) == labels::kSky), 0) << labels;
  }
  EXPECT_EQ(rows, 4);
  cfg.rigs = {"pinhole"};
  EXPECT_FALSE(writeHorizonViews(cfg, dir).ok());
  cfg.rigs = {"construction"};
  cfg.min_pitch_deg = 5;
  cfg.max_pitch_deg = -5;
  EXPECT_NE(cfg.problem().find("pitch"), std::string::npos);
  fs::remove_all(dir);
}

#include <filesystem>
#include <fstream>
#include <map>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "planetary_perception/common/labels.h"
#include "planetary_perception/world/capture_grid.h"

using namespace planetary_perception;
using namespace planetary_perception::world;
namespace fs = std::filesystem;

namespace {

CaptureGridConfig tinyGrid() {
  CaptureGridConfig cfg;
  cfg.densities = {"sparse"};
  cfg.distances_m = {1.0};
  cfg.angles_deg = {0, 90, 180};
  cfg.heights_m = {0.8};
  cfg.lights = {"all", "north"};
  cfg.rigs = {"grasshopper", "flea"};
  cfg.scale = 0.1;
  cfg.progress = false;
  return cfg;
}

}  // namespace

TEST(CaptureGrid, WritesAFolderThatLoadsBackWithItsGroundTruth) {
  const std::string dir = ::testing::TempDir() + "/pp_capture_grid";
  fs::remove_all(dir);
  const auto written = writeCaptureGrid(tinyGrid(), dir);
  ASSERT_TRUE(written.ok()) << written.error();
  ASSERT_EQ(written->captures.size(), 12u);
  const auto ds = loadCaptureDataset(dir);
  ASSERT_TRUE(ds.ok()) << ds.error();
  ASSERT_EQ(ds->captures.size(), 12u);
  EXPECT_DOUBLE_EQ(ds->scale, 0.1);
  ASSERT_EQ(ds->rigs.count("grasshopper"), 1u);
  EXPECT_NEAR(ds->rigs.at("flea").baseline_m, 0.30, 1e-12);
  EXPECT_NEAR(-ds->rigs.at("flea").right.P(0, 3) / ds->rigs.at("flea").right.P(0, 0), 0.30, 1e-9);
  const Pose T_map_tube = ds->scenes.at("sparse").T_map_tube;
  int tube_at_centre = 0, grasshoppers = 0;
  for (std::size_t i = 0; i < ds->captures.size(); ++i) {
    const Capture& c = ds->captures[i];
    EXPECT_TRUE(c.T_map_cam.isApprox(written->captures[i].T_map_cam, 1e-12)) << c.id;
    const cv::Mat left = cv::imread(ds->path(c.left), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(left.empty()) << c.left;
    EXPECT_EQ(left.cols, 245);
    EXPECT_EQ(left.channels(), c.rig == "grasshopper" ? 3 : 1);
    // Distance to the tube is what the capture says, horizontally.
    const Eigen::Vector3d d = c.T_map_cam.translation() - T_map_tube.translation();
    if (c.rig == "grasshopper") {
      EXPECT_NEAR(std::hypot(d.x(), d.y()), 1.0, 1e-9) << c.id;
      // The grasshopper looks at the tube: its centre pixel is labelled tube (unless a rock hides it).
      const cv::Mat labels = cv::imread(ds->path(c.labels_left), cv::IMREAD_UNCHANGED);
      ++grasshoppers;
      tube_at_centre += labels.at<std::uint8_t>(labels.rows / 2, labels.cols / 2) == labels::kTube;
    }
    const cv::Mat depth = cv::imread(ds->path(c.depth_left), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(depth.type(), CV_32FC1) << c.depth_left;
  }
  EXPECT_GE(tube_at_centre, grasshoppers - 1);
  fs::remove_all(dir);
}

TEST(CaptureGrid, BadRequestsAndBadFoldersFailWithAReason) {
  CaptureGridConfig cfg = tinyGrid();
  cfg.lights = {"sunset"};
  EXPECT_NE(cfg.problem().find("sunset"), std::string::npos);
  const auto r = writeCaptureGrid(cfg, ::testing::TempDir() + "/pp_never");
  EXPECT_FALSE(r.ok());
  EXPECT_NE(loadCaptureDataset("/nonexistent/grid").error().find("/nonexistent/grid/index.yaml"), std::string::npos);

  const std::string dir = ::testing::TempDir() + "/pp_bad_grid";
  fs::create_directories(dir);
  std::ofstream(dir + "/index.yaml") << "format: planetary_perception/capture_grid\nversion: 2\nscale: 0.5\n";
  const auto bad = loadCaptureDataset(dir);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().find("'version'"), std::string::npos) << bad.error();
  fs::remove_all(dir);
}

TEST(CaptureGrid, ConditionsShowTheSameDepotBuriedOrDusty) {
  CaptureGridConfig cfg = tinyGrid();
  cfg.densities = {"dense"};
  cfg.angles_deg = {90};
  cfg.lights = {"all"};
  cfg.rigs = {"grasshopper"};
  cfg.scale = 0.25;  // the tube is 9 px wide
  cfg.depth = false;
  cfg.conditions = {"clean", "tube_buried", "dusty"};
  const std::string dir = ::testing::TempDir() + "/pp_capture_conditions";
  fs::remove_all(dir);
  ASSERT_TRUE(writeCaptureGrid(cfg, dir).ok());
  const auto ds = loadCaptureDataset(dir);
  ASSERT_TRUE(ds.ok()) << ds.error();
  ASSERT_EQ(ds->captures.size(), 3u);
  std::map<std::string, cv::Mat> image, labels;
  for (const Capture& c : ds->captures) {
    image[c.condition] = cv::imread(ds->path(c.left), cv::IMREAD_GRAYSCALE);
    labels[c.condition] = cv::imread(ds->path(c.labels_left), cv::IMREAD_GRAYSCALE);
    // One place: the same tube and camera in every condition.
    EXPECT_TRUE(ds->scene(c).T_map_tube.isApprox(ds->scenes.at("dense").T_map_tube, 1e-12)) << c.id;
    EXPECT_TRUE(c.T_map_cam.isApprox(ds->captures[0].T_map_cam, 1e-9)) << c.id;
  }
  EXPECT_EQ(ds->captures[1].id, "dense_tube_buried_d100_a090_h080_all_grasshopper");
  const auto count = [](const cv::Mat& l, int cls) { return cv::countNonZero(l == cls); };
  EXPECT_GT(count(labels["clean"], labels::kTube), 100);
  EXPECT_LT(count(labels["tube_buried"], labels::kTube), count(labels["clean"], labels::kTube) / 10);
  // Dust changes the image, not what is where.
  EXPECT_EQ(cv::countNonZero(labels["dusty"] != labels["clean"]), 0);
  EXPECT_GT(cv::norm(image["dusty"], image["clean"], cv::NORM_L1) / image["clean"].total(), 2.0);
  cfg.conditions = {"flooded"};
  EXPECT_NE(cfg.problem().find("flooded"), std::string::npos);
  fs::remove_all(dir);
}

TEST(CaptureGrid, FiltersPickCapturesByEveryConfiguration) {
  Capture c;
  c.density = "dense", c.condition = "dusty", c.light = "east", c.rig = "flea";
  c.distance_m = 2.0, c.angle_deg = 90, c.height_m = 1.6;
  CaptureFilter f;
  EXPECT_TRUE(f.matches(c));  // empty lists: anything
  f.angles_deg = {60, 90.0000000001}, f.densities = {"dense"}, f.conditions = {"clean", "dusty"};
  EXPECT_TRUE(f.matches(c));
  f.heights_m = {0.8};
  EXPECT_FALSE(f.matches(c));
  f.heights_m = {};
  f.rigs = {"grasshopper"};
  EXPECT_FALSE(f.matches(c));
}

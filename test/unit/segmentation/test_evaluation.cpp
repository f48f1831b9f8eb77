#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "planetary_perception/segmentation/evaluation.h"

using namespace planetary_perception::segmentation;

TEST(Evaluation, ConfusionIouAndAccuracyByHand) {
  // truth   0 0 1 1 2 255      predicted 0 1 1 1 0 2
  const cv::Mat truth = (cv::Mat_<std::uint8_t>(1, 6) << 0, 0, 1, 1, 2, 255);
  const cv::Mat pred = (cv::Mat_<std::uint8_t>(1, 6) << 0, 1, 1, 1, 0, 2);
  Confusion c(3);
  c.add(truth, pred);
  EXPECT_EQ(c.at(0, 0), 1);
  EXPECT_EQ(c.at(0, 1), 1);
  EXPECT_EQ(c.at(1, 1), 2);
  EXPECT_EQ(c.at(2, 0), 1);
  // Class 0: TP 1, FP 1 (a 2 predicted 0), FN 1 -> 1/3. Class 1: TP 2, FP 1, FN 0 -> 2/3. Class 2: 0/1.
  EXPECT_NEAR(c.iou(0), 1.0 / 3, 1e-12);
  EXPECT_NEAR(c.iou(1), 2.0 / 3, 1e-12);
  EXPECT_NEAR(c.iou(2), 0.0, 1e-12);
  EXPECT_NEAR(c.pixelAccuracy(), 3.0 / 5, 1e-12);  // the ignored pixel does not count
  EXPECT_TRUE(std::isnan(Confusion(2).iou(0)));
}

TEST(Evaluation, GroundTruthMapsSourcesToTheModelsClasses) {
  const cv::Mat world = (cv::Mat_<std::uint8_t>(1, 4) << 0, 1, 2, 3);  // sand rock tube sky
  auto rst = groundTruth(world, LabelFormat::kWorld, {"sand", "rock", "tube"});
  ASSERT_TRUE(rst.ok()) << rst.error();
  const cv::Mat want1 = (cv::Mat_<std::uint8_t>(1, 4) << 0, 1, 2, kIgnore);
  EXPECT_EQ(cv::norm(*rst, want1, cv::NORM_INF), 0.0);
  auto sky = groundTruth(world, LabelFormat::kWorld, {"terrain", "sky"});
  ASSERT_TRUE(sky.ok());
  const cv::Mat want2 = (cv::Mat_<std::uint8_t>(1, 4) << 0, 0, 0, 1);
  EXPECT_EQ(cv::norm(*sky, want2, cv::NORM_INF), 0.0);
  const cv::Mat ai4mars = (cv::Mat_<std::uint8_t>(1, 5) << 0, 1, 2, 3, 255);  // soil bedrock sand bigrock unlabelled
  auto mars = groundTruth(ai4mars, LabelFormat::kAi4Mars, {"sand", "rock", "tube"});
  ASSERT_TRUE(mars.ok()) << mars.error();
  const cv::Mat want3 = (cv::Mat_<std::uint8_t>(1, 5) << 0, 1, 0, 1, kIgnore);
  EXPECT_EQ(cv::norm(*mars, want3, cv::NORM_INF), 0.0);
  EXPECT_FALSE(groundTruth(ai4mars, LabelFormat::kAi4Mars, {"terrain", "sky"}).ok());
  EXPECT_FALSE(groundTruth(cv::Mat(), LabelFormat::kWorld, {"sand", "rock"}).ok());
}

namespace {

void write(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

}  // namespace

TEST(Evaluation, LabelledFoldersInEveryFormatAndTheirFolds) {
  namespace fs = std::filesystem;
  const std::string dir = ::testing::TempDir() + "/pp_labelled";
  fs::remove_all(dir);
  for (const char* sub : {"world", "csv", "ai4mars", "scapes", "none"}) fs::create_directories(dir + "/" + sub);
  const cv::Mat grey(4, 6, CV_8UC1, cv::Scalar(100));
  // A world capture dataset: two captures, one without labels.
  cv::imwrite(dir + "/world/a.png", grey);
  cv::imwrite(dir + "/world/a_labels.png", cv::Mat(4, 6, CV_8UC1, cv::Scalar(1)));
  write(dir + "/world/index.yaml", "captures:\n  - {left: a.png, labels_left: a_labels.png}\n  - {left: b.png}\n");
  auto world = labelledFolder(dir + "/world");
  ASSERT_TRUE(world.ok()) << world.error();
  ASSERT_EQ(world->size(), 1u);
  const auto pair = readLabelled(world->front(), {"sand", "rock", "tube"});
  ASSERT_TRUE(pair.ok()) << pair.error();
  EXPECT_EQ(cv::countNonZero(pair->truth == 1), 24);
  // image,labels (world values) and image,mask (AI4Mars), with folds of 3.
  std::string csv = "image,labels\n", ai = "id,image,mask\n";
  for (int i = 0; i < 7; ++i) {
    csv += "i" + std::to_string(i) + ".png,l" + std::to_string(i) + ".png\n";
    ai += std::to_string(i) + ",i" + std::to_string(i) + ".jpg,m" + std::to_string(i) + ".png\n";
  }
  write(dir + "/csv/index.csv", csv);
  write(dir + "/ai4mars/index.csv", ai);
  const auto all = labelledFolder(dir + "/csv");
  ASSERT_TRUE(all.ok()) << all.error();
  EXPECT_EQ(all->size(), 7u);
  EXPECT_EQ(all->at(0).format, LabelFormat::kWorld);
  const auto fold1 = labelledFolder(dir + "/ai4mars", 3, 1);
  ASSERT_TRUE(fold1.ok()) << fold1.error();
  ASSERT_EQ(fold1->size(), 2u);  // items 1 and 4
  EXPECT_EQ(fold1->at(1).image, dir + "/ai4mars/i4.jpg");
  EXPECT_EQ(fold1->at(1).format, LabelFormat::kAi4Mars);
  EXPECT_FALSE(labelledFolder(dir + "/csv", 3, 3).ok());
  // MarsScapes: a 10x4 panorama, square tiles 4x4 at x = 0, 4 and 6; sky dark green, black unlabelled.
  cv::Mat colours(4, 10, CV_8UC3, cv::Scalar(255, 0, 0));
  colours.row(0).setTo(cv::Scalar(19, 56, 34));
  colours.at<cv::Vec3b>(3, 9) = cv::Vec3b(0, 0, 0);
  cv::imwrite(dir + "/scapes/p_color.png", colours);
  cv::imwrite(dir + "/scapes/p.png", cv::Mat(4, 10, CV_8UC3, cv::Scalar(90, 90, 90)));
  const auto tiles = labelledFolder(dir + "/scapes");
  ASSERT_TRUE(tiles.ok()) << tiles.error();
  ASSERT_EQ(tiles->size(), 3u);
  EXPECT_EQ(tiles->at(2).tile, cv::Rect(6, 0, 4, 4));
  const auto last = readLabelled(tiles->at(2), {"terrain", "sky"});
  ASSERT_TRUE(last.ok()) << last.error();
  EXPECT_EQ(last->image.size(), cv::Size(4, 4));
  EXPECT_EQ(cv::countNonZero(last->truth == 1), 4);        // the sky row
  EXPECT_EQ(cv::countNonZero(last->truth == kIgnore), 1);  // the black pixel
  EXPECT_FALSE(readLabelled(tiles->at(0), {"sand", "rock"}).ok());
  // No known index.
  const auto none = labelledFolder(dir + "/none");
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.error().find("index.yaml"), std::string::npos) << none.error();
  fs::remove_all(dir);
}

#include <cmath>

#include <gtest/gtest.h>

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

// The benchmark's CSV (round trip, errors naming the line), shard parsing, and the error tables.
#include <cstdio>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "planetary_perception/tube_localization/benchmark.h"

using namespace planetary_perception::tube_localization;

TEST(Benchmark, PairCsvRoundTripsEvenReasonsWithCommasAndQuotes) {
  PairResult ok{"ref_a", "query_b", true, 30, 25, 0.3456, 1.2345, 0.0567, ""};
  PairResult failed{"ref_a", "query_c", false, 4, 0, 0, 0, 0, "4 circular matches, fewer than the \"6\" needed"};
  const std::string path = ::testing::TempDir() + "/pairs.csv";
  {
    std::ofstream out(path);
    out << pairCsvHeader() << '\n' << toCsvLine(ok) << '\n' << toCsvLine(failed) << '\n';
  }
  const auto rows = readPairCsv(path);
  ASSERT_TRUE(rows.ok()) << rows.error();
  ASSERT_EQ(rows->size(), 2u);
  EXPECT_EQ((*rows)[0].query, "query_b");
  EXPECT_TRUE((*rows)[0].success);
  EXPECT_EQ((*rows)[0].inliers, 25);
  EXPECT_NEAR((*rows)[0].translation_mm, 1.2345, 1e-9);
  EXPECT_FALSE((*rows)[1].success);
  EXPECT_EQ((*rows)[1].reason, failed.reason);
}

TEST(Benchmark, PairCsvKeepsTheSigmaAndReadsFilesWrittenBeforeIt) {
  PairResult ok{"ref_a", "query_b", true, 30, 25, 0.3456, 1.2345, 0.0567, "", 0.75};
  const std::string path = ::testing::TempDir() + "/sigma.csv";
  std::ofstream(path) << pairCsvHeader() << '\n' << toCsvLine(ok) << '\n';
  auto rows = readPairCsv(path);
  ASSERT_TRUE(rows.ok()) << rows.error();
  EXPECT_NEAR((*rows)[0].sigma_mm, 0.75, 1e-9);
  std::ofstream(path) << "reference,query,success,matches,inliers,rms_px,tube_translation_mm,tube_rotation_deg,reason\n"
                      << "r,q,1,30,25,0.3,1.2,0.05,\"\"\n";
  rows = readPairCsv(path);
  ASSERT_TRUE(rows.ok()) << rows.error();
  EXPECT_NEAR((*rows)[0].translation_mm, 1.2, 1e-9);
  EXPECT_EQ((*rows)[0].sigma_mm, 0.0);
  std::ofstream(path) << pairCsvHeader() << "\nr,q,1,30,25,0.3,1.2,0.05,0.7,\"\"\n";  // a field short
  rows = readPairCsv(path);
  ASSERT_FALSE(rows.ok());
  EXPECT_NE(rows.error().find("11 fields expected"), std::string::npos) << rows.error();
}

TEST(Benchmark, PairCsvKeepsTheChannelAndReadsFilesWrittenBeforeIt) {
  PairResult lit{"ref_a", "query_b", true, 30, 25, 0.3456, 1.2345, 0.0567, "", 0.75, true};
  const std::string path = ::testing::TempDir() + "/channel.csv";
  std::ofstream(path) << pairCsvHeader() << '\n' << toCsvLine(lit) << '\n' << toCsvLine(PairResult{}) << '\n';
  auto rows = readPairCsv(path);
  ASSERT_TRUE(rows.ok()) << rows.error();
  EXPECT_TRUE((*rows)[0].light_channel);
  EXPECT_FALSE((*rows)[1].light_channel);
  const std::string before =
      "reference,query,success,matches,inliers,rms_px,tube_translation_mm,tube_rotation_deg,tube_sigma_mm,reason";
  std::ofstream(path) << before << "\nr,q,1,30,25,0.3,1.2,0.05,0.7,\"\"\n";
  rows = readPairCsv(path);
  ASSERT_TRUE(rows.ok()) << rows.error();
  EXPECT_NEAR((*rows)[0].sigma_mm, 0.7, 1e-9);
  EXPECT_FALSE((*rows)[0].light_channel);
  std::ofstream(path) << pairCsvHeader() << "\nr,q,1,30,25,0.3,1.2,0.05,0.7,dark,\"\"\n";
  rows = readPairCsv(path);
  ASSERT_FALSE(rows.ok());
  EXPECT_NE(rows.error().find("channel 'dark'"), std::string::npos) << rows.error();
}

TEST(Benchmark, BadCsvFilesAreRefusedNamingTheLine) {
  const std::string path = ::testing::TempDir() + "/bad.csv";
  std::ofstream(path) << "a,b\n";
  auto rows = readPairCsv(path);
  ASSERT_FALSE(rows.ok());
  EXPECT_NE(rows.error().find("line 1 is not the header"), std::string::npos) << rows.error();
  std::ofstream(path) << pairCsvHeader() << "\nr,q,1,3,3,x,1,1,\"\"\n";
  rows = readPairCsv(path);
  ASSERT_FALSE(rows.ok());
  EXPECT_NE(rows.error().find("bad.csv:2"), std::string::npos) << rows.error();
  EXPECT_FALSE(readPairCsv("/nonexistent/x.csv").ok());
}

TEST(Benchmark, ShardsAreKOfN) {
  EXPECT_EQ(parseShard("0/4"), (std::pair{0, 4}));
  EXPECT_EQ(parseShard("3/4"), (std::pair{3, 4}));
  for (const char* bad : {"4/4", "-1/4", "1/0", "1", "a/b", "1/4x", ""}) EXPECT_FALSE(parseShard(bad)) << bad;
}

TEST(Benchmark, SuccessRangeIsTheLargestAngleDifferenceUpToWhichEveryPairSucceeds) {
  // 0 and 20 degrees apart all succeed, one pair 40 apart fails, 60 apart succeeds again.
  const auto range = successRange(
      {{90, 90, true}, {60, 80, true}, {80, 60, true}, {60, 100.2, false}, {100, 60, true}, {120, 60, true}});
  EXPECT_EQ(range.every_up_to_deg, 20);
  ASSERT_EQ(range.by_difference.size(), 4u);
  EXPECT_EQ(range.by_difference.at(0), (std::pair{1, 1}));
  EXPECT_EQ(range.by_difference.at(20), (std::pair{2, 2}));
  EXPECT_EQ(range.by_difference.at(40), (std::pair{2, 1}));
  EXPECT_EQ(range.by_difference.at(60), (std::pair{1, 1}));
  EXPECT_EQ(successRange({{90, 90, false}, {60, 80, true}}).every_up_to_deg, -1);
  EXPECT_TRUE(successRange({}).by_difference.empty());
}

TEST(Benchmark, ErrorTablesColourCellsByErrorGreyForFailuresBlackWhenNotEvaluated) {
  const std::vector<std::string> axis{"a60", "a90", "a120"};
  std::vector<std::vector<TableCell>> cells(3, std::vector<TableCell>(3));
  cells[0][1] = {true, true, 0.5};
  cells[0][2] = {true, true, 9.0};
  cells[1][0] = {true, false, 0};
  const cv::Mat image = renderErrorTable("test", axis, axis, cells, 10.0);
  ASSERT_EQ(image.type(), CV_8UC3);
  // Find the cell grid from the black (not evaluated) diagonal: sample cell centres row by row.
  const auto count = [&](const cv::Vec3b& colour) {
    int n = 0;
    for (int y = 0; y < image.rows; ++y)
      for (int x = 0; x < image.cols; ++x) n += image.at<cv::Vec3b>(y, x) == colour;
    return n;
  };
  EXPECT_GT(count({160, 160, 160}), 30 * 30);  // one failure cell
  EXPECT_GT(count({0, 0, 0}), 6 * 30 * 30);    // six cells not evaluated
  // The low and the high error differ in colour (viridis: dark blue to yellow).
  cv::Mat ramp(2, 1, CV_8UC1), colours;
  ramp.at<std::uint8_t>(0) = static_cast<std::uint8_t>(0.05 * 255);
  ramp.at<std::uint8_t>(1) = static_cast<std::uint8_t>(0.9 * 255);
  cv::applyColorMap(ramp, colours, cv::COLORMAP_VIRIDIS);
  EXPECT_GT(count(colours.at<cv::Vec3b>(0)), 30 * 30);
  EXPECT_GT(count(colours.at<cv::Vec3b>(1)), 30 * 30);
}

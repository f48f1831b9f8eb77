// Map accuracy against a reference: ICP undoes a known rigid offset, the errors then are the
// noise, and the histogram, top view and report describe them.
#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include <gtest/gtest.h>
#include <pcl/common/transforms.h>
#include <Eigen/Geometry>

#include "planetary_perception/dense_mapping/map_evaluation.h"

using namespace planetary_perception;
using namespace planetary_perception::dense_mapping;

namespace {

// A tilted plane with two bumps (they pin x, y and the heading).
double terrain(double x, double y) {
  auto bump = [](double x, double y, double cx, double cy, double h, double s) {
    return h * std::exp(-((x - cx) * (x - cx) + (y - cy) * (y - cy)) / (2 * s * s));
  };
  return 0.05 * x + bump(x, y, 0.8, 0.6, 0.4, 0.5) + bump(x, y, -0.9, -0.7, 0.3, 0.4);
}

Point point(double x, double y, double z) {
  Point p;
  p.x = static_cast<float>(x), p.y = static_cast<float>(y), p.z = static_cast<float>(z);
  p.r = p.g = p.b = 200;
  return p;
}

// The terrain every 2 cm over 6 x 6 m.
Cloud reference() {
  Cloud cloud;
  for (int i = -150; i < 150; ++i)
    for (int j = -150; j < 150; ++j) cloud.push_back(point(0.02 * i, 0.02 * j, terrain(0.02 * i, 0.02 * j)));
  return cloud;
}

// The map frame's pose in the reference's: the offset the map is built with.
Eigen::Affine3d offset() {
  return Eigen::Translation3d(0.08, -0.05, 0.06) * Eigen::AngleAxisd(2 * M_PI / 180, Eigen::Vector3d::UnitZ());
}

constexpr double kNoise = 0.02;

// 5000 points of the central 4 x 4 m at random places (a map sampled on a grid like the
// reference's would lock ICP onto the grid), with depth noise, in the map frame.
Cloud map() {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> where(-2, 2);
  std::normal_distribution<double> noise(0, kNoise);
  Cloud cloud;
  for (int i = 0; i < 5000; ++i) {
    const double x = where(rng), y = where(rng);
    cloud.push_back(point(x, y, terrain(x, y) + noise(rng)));
  }
  Cloud moved;
  pcl::transformPointCloud(cloud, moved, offset().inverse().cast<float>());
  return moved;
}

}  // namespace

TEST(MapEvaluation, IcpRecoversTheOffsetAndTheErrorsAreTheNoise) {
  const Cloud ref = reference();
  const Cloud m = map();
  MapEvaluationOptions options;
  options.icp_max_correspondence_m = 0.2;
  const auto ev = evaluateMap(m, ref, options);
  ASSERT_TRUE(ev.ok()) << ev.error();
  EXPECT_TRUE(ev->icp_converged);
  // alignment is reference <- map, i.e. the offset: their difference is the residual.
  const Eigen::Affine3d residual = offset().inverse() * Eigen::Affine3d(ev->alignment);
  // 2 deg and 11 cm undone to a few millimetres over the map (the heading is the weakest: two
  // bumps under 2 cm noise pin it to about 0.15 deg).
  EXPECT_LT(residual.translation().norm(), 0.01) << ev->alignment;
  EXPECT_LT(Eigen::AngleAxisd(residual.rotation()).angle() * 180 / M_PI, 0.3) << ev->alignment;
  for (const Eigen::Vector3d& corner : {Eigen::Vector3d(2, 2, 0), Eigen::Vector3d(-2, 2, 0), Eigen::Vector3d(2, -2, 0)})
    EXPECT_LT((residual * corner - corner).norm(), 0.01) << corner.transpose();
  EXPECT_EQ(ev->points, static_cast<int>(m.size()));
  EXPECT_EQ(ev->errors.size(), ev->aligned.size());
  // About the noise: the reference's 2 cm sampling adds to it, a nearest point off the vertical
  // takes from it.
  EXPECT_GT(ev->rmse_m, 0.5 * kNoise);
  EXPECT_LT(ev->rmse_m, 1.3 * kNoise);
  EXPECT_LE(ev->mean_m, ev->rmse_m);
  EXPECT_LE(ev->median_m, ev->p95_m);
  EXPECT_LE(ev->p95_m, ev->max_m);
  EXPECT_LT(ev->p95_m, 3 * kNoise);
  EXPECT_DOUBLE_EQ(ev->below_threshold, 1.0);
  ASSERT_EQ(ev->histogram.size(), static_cast<std::size_t>(options.histogram_bins));
  EXPECT_EQ(std::accumulate(ev->histogram.begin(), ev->histogram.end(), 0), ev->points);
  EXPECT_GT(ev->histogram[0], ev->histogram[2]);  // 0..2 cm holds most of a 2 cm noise

  const std::string report = formatReport(*ev, options);
  EXPECT_NE(report.find("RMSE"), std::string::npos) << report;
  EXPECT_NE(report.find("converged"), std::string::npos) << report;
  EXPECT_NE(report.find("0.000-0.020 m"), std::string::npos) << report;
  EXPECT_NE(report.find("0.480+ m"), std::string::npos) << report;
  EXPECT_NE(report.find('#'), std::string::npos) << report;
  EXPECT_EQ(std::count(report.begin(), report.end(), '\n'), 6 + options.histogram_bins) << report;
}

TEST(MapEvaluation, WithoutIcpTheErrorsShowTheOffset) {
  const Cloud ref = reference();
  MapEvaluationOptions options;
  options.icp = false;
  const auto ev = evaluateMap(map(), ref, options);
  ASSERT_TRUE(ev.ok()) << ev.error();
  EXPECT_FALSE(ev->icp_converged);
  EXPECT_TRUE(ev->alignment.isIdentity());
  // The offset along the surface normal (6 cm up), and the 2 deg turn on the bumps' slopes.
  EXPECT_GT(ev->rmse_m, 0.04);
  EXPECT_LT(ev->rmse_m, 0.09);
  EXPECT_EQ(std::accumulate(ev->histogram.begin(), ev->histogram.end(), 0), ev->points);
  EXPECT_NE(formatReport(*ev, options).find("ICP off"), std::string::npos);
}

TEST(MapEvaluation, TopViewColoursCellsByTheirWorstError) {
  const Cloud ref = reference();
  Cloud m = map();
  // A patch floating 0.3 m above the terrain at x in [-1.5, -1.3], y in [1.3, 1.5] (reference
  // frame, moved into the map's like the rest): red in the top view.
  Cloud patch, moved;
  for (double x = -1.5; x < -1.3; x += 0.05)
    for (double y = 1.3; y < 1.5; y += 0.05) patch.push_back(point(x, y, terrain(x, y) + 0.3));
  pcl::transformPointCloud(patch, moved, offset().inverse().cast<float>());
  m += moved;
  MapEvaluationOptions options;
  options.icp_max_correspondence_m = 0.2;
  const auto ev = evaluateMap(m, ref, options);
  ASSERT_TRUE(ev.ok()) << ev.error();
  EXPECT_GT(ev->max_m, 0.25);
  const double cell = 0.1;
  const cv::Mat view = errorTopView(*ev, cell, 0.1);
  ASSERT_FALSE(view.empty());
  EXPECT_EQ(view.type(), CV_8UC3);
  Eigen::Vector2f lo(1e9, 1e9), hi(-1e9, -1e9);
  for (const Point& p : ev->aligned) {
    lo = lo.cwiseMin(Eigen::Vector2f(p.x, p.y));
    hi = hi.cwiseMax(Eigen::Vector2f(p.x, p.y));
  }
  const int cols = static_cast<int>(std::floor((hi.x() - lo.x()) / cell)) + 1;
  const int rows = static_cast<int>(std::floor((hi.y() - lo.y()) / cell)) + 1;
  // The map, then a 90 px colour bar panel; at least 160 px tall for the bar's labels.
  EXPECT_EQ(view.cols, cols + 90);
  EXPECT_EQ(view.rows, std::max(rows, 160));
  auto pixel = [&](double x, double y) {
    return view.at<cv::Vec3b>(static_cast<int>((hi.y() - y) / cell), static_cast<int>((x - lo.x()) / cell));
  };
  const cv::Vec3b floating = pixel(-1.4, 1.4), ground = pixel(0.5, -0.5);
  EXPECT_GT(floating[2], 100);  // red (dark red when saturated)
  EXPECT_LT(floating[0], 50);
  EXPECT_GT(ground[0], ground[2]);  // blue to cyan: small errors
  // No point beyond the map: black there, and in the bar panel's background.
  EXPECT_EQ(view.at<cv::Vec3b>(view.rows - 1, view.cols - 1), cv::Vec3b(0, 0, 0));
  EXPECT_TRUE(errorTopView(MapEvaluation(), cell, 0.1).empty());
}

TEST(MapEvaluation, EmptyOrDisjointInputsAndBadOptionsFail) {
  const Cloud ref = reference();
  const Cloud m = map();
  const MapEvaluationOptions options;
  EXPECT_EQ(options.problem(), "");
  EXPECT_FALSE(evaluateMap(Cloud(), ref, options).ok());
  EXPECT_FALSE(evaluateMap(m, Cloud(), options).ok());
  Cloud far;
  pcl::transformPointCloud(m, far, Eigen::Affine3f(Eigen::Translation3f(100, 0, 0)));
  const auto disjoint = evaluateMap(far, ref, options);
  ASSERT_FALSE(disjoint.ok());
  EXPECT_NE(disjoint.error().find("no map point lies over the reference"), std::string::npos) << disjoint.error();
  MapEvaluationOptions bad;
  bad.histogram_bins = 0;
  EXPECT_NE(bad.problem().find("histogram_bins"), std::string::npos);
  EXPECT_FALSE(evaluateMap(m, ref, bad).ok());
  bad = MapEvaluationOptions();
  bad.icp_max_correspondence_m = 0;
  EXPECT_NE(bad.problem().find("icp_max_correspondence_m"), std::string::npos);
}

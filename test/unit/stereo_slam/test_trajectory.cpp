// Trajectory evaluation: alignments recovered exactly, ATE and RPE on trajectories whose errors
// are known by construction, TUM files, association and the plot.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "planetary_perception/stereo_slam/trajectory.h"

using namespace planetary_perception;
using namespace planetary_perception::stereo_slam;
namespace fs = std::filesystem;

namespace {

// A 3D curve (a rising, wobbling circle), so that every alignment is well determined.
std::vector<Pose> curve(int n) {
  std::vector<Pose> out;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    out.push_back(poseFromXyzRpy({5 * std::cos(a), 3 * std::sin(a), 0.5 * std::sin(3 * a) + 0.01 * i},
                                 {0.1 * std::sin(a), 0.05, a}));
  }
  return out;
}

Pose randomPose(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  return makePose(Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized(),
                  Eigen::Vector3d(10 * u(rng), 10 * u(rng), 10 * u(rng)));
}

fs::path tempFolder(const std::string& name) {
  const fs::path p = fs::path(testing::TempDir()) / ("pp_trajectory_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

Associated pairsOf(const std::vector<Pose>& estimate, const std::vector<Pose>& truth) {
  Associated a;
  a.estimate = estimate;
  a.truth = truth;
  for (std::size_t i = 0; i < estimate.size(); ++i) a.stamps_ns.push_back(static_cast<std::int64_t>(i) * 100'000'000);
  return a;
}

}  // namespace

TEST(TrajectoryAlignment, RecoversRandomSe3) {
  std::mt19937 rng(7);
  const std::vector<Pose> estimate = curve(50);
  for (int trial = 0; trial < 5; ++trial) {
    const Pose T = randomPose(rng);
    std::vector<Pose> truth;
    for (const Pose& p : estimate) truth.push_back(T * p);
    const auto a = alignTrajectories(estimate, truth, false);
    ASSERT_TRUE(a.ok()) << a.error();
    EXPECT_DOUBLE_EQ(a->scale, 1.0);
    EXPECT_NEAR((a->T_truth_estimate.matrix() - T.matrix()).norm(), 0.0, 1e-9);
  }
}

TEST(TrajectoryAlignment, RecoversRandomSim3) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> scale(0.2, 5.0);
  const std::vector<Pose> estimate = curve(50);
  for (int trial = 0; trial < 5; ++trial) {
    const Pose T = randomPose(rng);
    const double s = scale(rng);
    std::vector<Pose> truth;
    for (const Pose& p : estimate) truth.push_back(makePose(T.linear() * p.linear(), T * (s * p.translation())));
    const auto a = alignTrajectories(estimate, truth, true);
    ASSERT_TRUE(a.ok()) << a.error();
    EXPECT_NEAR(a->scale, s, 1e-9 * s);
    EXPECT_NEAR((a->T_truth_estimate.matrix() - T.matrix()).norm(), 0.0, 1e-8);
    // And the ATE after Sim(3) alignment is zero, while SE(3) cannot absorb the scale.
    const auto sim3 = absoluteTrajectoryError(pairsOf(estimate, truth), true);
    ASSERT_TRUE(sim3.ok()) << sim3.error();
    EXPECT_NEAR(sim3->rmse_m, 0.0, 1e-8);
    const auto se3 = absoluteTrajectoryError(pairsOf(estimate, truth), false);
    ASSERT_TRUE(se3.ok()) << se3.error();
    EXPECT_GT(se3->rmse_m, 0.01);
  }
}

TEST(TrajectoryAlignment, FailsOnTooFewOrCollinearPositions) {
  const std::vector<Pose> ten = curve(10), two(ten.begin(), ten.begin() + 2);
  const auto few = alignTrajectories(two, two, false);
  ASSERT_FALSE(few.ok());
  EXPECT_NE(few.error().find("at least 3"), std::string::npos) << few.error();
  std::vector<Pose> line;
  for (int i = 0; i < 10; ++i) line.push_back(makePose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(i, 2.0 * i, 0)));
  const auto collinear = alignTrajectories(line, line, true);
  ASSERT_FALSE(collinear.ok());
  EXPECT_NE(collinear.error().find("line"), std::string::npos) << collinear.error();
  EXPECT_FALSE(alignTrajectories(curve(10), curve(11), false).ok());
}

TEST(TrajectoryAte, ZeroForIdenticalTrajectories) {
  const std::vector<Pose> poses = curve(40);
  for (bool with_scale : {false, true}) {
    const auto ate = absoluteTrajectoryError(pairsOf(poses, poses), with_scale);
    ASSERT_TRUE(ate.ok()) << ate.error();
    EXPECT_EQ(ate->poses, 40);
    EXPECT_NEAR(ate->rmse_m, 0.0, 1e-9);
    EXPECT_NEAR(ate->max_m, 0.0, 1e-9);
    EXPECT_NEAR(ate->alignment.scale, 1.0, 1e-12);
  }
}

TEST(TrajectoryAte, KnownValueForAKnownOffset) {
  // A circle in the x-y plane; the estimate is +d, -d, +d, ... off along z. The offsets have zero
  // mean and no correlation with the positions (the cosines sum to zero against the alternating
  // sign), so the best alignment is the identity and every error is exactly d.
  const int n = 36;
  const double d = 0.25;
  std::vector<Pose> truth, estimate;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    truth.push_back(makePose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(4 * std::cos(a), 4 * std::sin(a), 1)));
    estimate.push_back(truth.back());
    estimate.back().translation().z() += (i % 2 ? -d : d);
  }
  const auto ate = absoluteTrajectoryError(pairsOf(estimate, truth));
  ASSERT_TRUE(ate.ok()) << ate.error();
  EXPECT_NEAR(ate->rmse_m, d, 1e-9);
  EXPECT_NEAR(ate->mean_m, d, 1e-9);
  EXPECT_NEAR(ate->median_m, d, 1e-9);
  EXPECT_NEAR(ate->max_m, d, 1e-9);
  ASSERT_EQ(ate->errors_m.size(), static_cast<std::size_t>(n));
  EXPECT_NEAR((ate->alignment.T_truth_estimate.matrix() - Eigen::Matrix4d::Identity()).norm(), 0.0, 1e-9);
}

TEST(TrajectoryRpe, ScaleDriftGivesItsPercentage) {
  // Straight along x every 0.1 m; the estimate overestimates distances by 2 %. A 1.05 m segment
  // ends at the first pose 1.1 m on, whose error is 2 % of 1.1 m.
  std::vector<Pose> truth, estimate;
  const int n = 60;
  for (int i = 0; i < n; ++i) {
    truth.push_back(makePose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.1 * i, 0, 0)));
    estimate.push_back(makePose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(1.02 * 0.1 * i, 0, 0)));
  }
  const auto rpe = relativePoseError(pairsOf(estimate, truth), {1.05});
  ASSERT_TRUE(rpe.ok()) << rpe.error();
  EXPECT_EQ(rpe->segments, n - 11);
  EXPECT_NEAR(rpe->translation_percent, 2.0 * 1.1 / 1.05, 1e-9);
  EXPECT_NEAR(rpe->rotation_deg_per_m, 0.0, 1e-9);
}

TEST(TrajectoryRpe, HeadingDriftGivesItsDegreesPerMetre) {
  // The estimate rolls 0.5 deg per metre about the direction of travel: no translation error,
  // rotation error 0.5 deg per metre travelled.
  std::vector<Pose> truth, estimate;
  const double rate = 0.5 * M_PI / 180;
  for (int i = 0; i < 80; ++i) {
    const double s = 0.1 * i;
    truth.push_back(makePose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(s, 0, 0)));
    estimate.push_back(
        makePose(Eigen::AngleAxisd(rate * s, Eigen::Vector3d::UnitX()).toRotationMatrix(), Eigen::Vector3d(s, 0, 0)));
  }
  const auto rpe = relativePoseError(pairsOf(estimate, truth), {2.05});
  ASSERT_TRUE(rpe.ok()) << rpe.error();
  EXPECT_NEAR(rpe->translation_percent, 0.0, 1e-9);
  EXPECT_NEAR(rpe->rotation_deg_per_m, 0.5 * 2.1 / 2.05, 1e-9);
}

TEST(TrajectoryRpe, FailsWhenThePathIsShorterThanEveryLength) {
  const std::vector<Pose> poses = curve(20);
  const double length = pathLength(poses);
  const auto rpe = relativePoseError(pairsOf(poses, poses), {2 * length, 3 * length});
  ASSERT_FALSE(rpe.ok());
  EXPECT_NE(rpe.error().find("shorter"), std::string::npos) << rpe.error();
}

TEST(TrajectoryPathLength, SumsTheSteps) {
  std::vector<Pose> square;
  for (const auto& p : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(1, 1, 0),
                        Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(0, 0, 0)})
    square.push_back(makePose(Eigen::Matrix3d::Identity(), p));
  EXPECT_DOUBLE_EQ(pathLength(square), 4.0);
  EXPECT_DOUBLE_EQ(pathLength({}), 0.0);
}

TEST(TrajectoryTum, RoundTripKeepsNanosecondStamps) {
  const fs::path dir = tempFolder("round_trip");
  Trajectory t;
  const std::vector<Pose> poses = curve(25);
  for (std::size_t i = 0; i < poses.size(); ++i)
    t.push_back({1403715273262142976LL + static_cast<std::int64_t>(i) * 50'000'128, poses[i]});
  const std::string file = (dir / "t.txt").string();
  ASSERT_TRUE(writeTum(file, t).ok());
  const auto back = readTum(file);
  ASSERT_TRUE(back.ok()) << back.error();
  ASSERT_EQ(back->size(), t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    EXPECT_EQ((*back)[i].stamp_ns, t[i].stamp_ns);
    EXPECT_NEAR(((*back)[i].pose.matrix() - t[i].pose.matrix()).norm(), 0.0, 1e-8);
  }
}

TEST(TrajectoryTum, ReadsCommentsAndShortStamps) {
  const fs::path dir = tempFolder("comments");
  const std::string file = (dir / "t.txt").string();
  std::ofstream(file) << "# timestamp tx ty tz qx qy qz qw\n\n1403715273.26214 1 2 3 0 0 0 1\n"
                      << "  # indented comment\n1.5e-1 0 0 0 0 0 0.7071067811865476 0.7071067811865476\n";
  const auto t = readTum(file);
  ASSERT_TRUE(t.ok()) << t.error();
  ASSERT_EQ(t->size(), 2u);
  EXPECT_EQ((*t)[0].stamp_ns, 1403715273262140000LL);
  EXPECT_EQ((*t)[1].stamp_ns, 150'000'000);
  EXPECT_NEAR((*t)[1].pose.linear()(1, 0), 1.0, 1e-12);  // 90 deg about z
}

TEST(TrajectoryTum, BadLineFailsNamingTheFileAndLine) {
  const fs::path dir = tempFolder("bad");
  const std::string file = (dir / "t.txt").string();
  std::ofstream(file) << "# header\n0.1 0 0 0 0 0 0 1\n0.2 0 0 0 0 0 1\n";
  const auto t = readTum(file);
  ASSERT_FALSE(t.ok());
  EXPECT_NE(t.error().find(file + ":3"), std::string::npos) << t.error();
  std::ofstream(file) << "0.1 0 0 0 0 0 0 1\nabc 0 0 0 0 0 0 1\n";
  EXPECT_NE(readTum(file).error().find(file + ":2"), std::string::npos);
  std::ofstream(file) << "0.1 0 0 0 0 0 0 0\n";  // zero quaternion
  EXPECT_NE(readTum(file).error().find(file + ":1"), std::string::npos);
  const auto missing = readTum((dir / "none.txt").string());
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().find("none.txt"), std::string::npos);
}

TEST(TrajectoryAssociate, PairsNearestStampsWithinTheTolerance) {
  const std::vector<Pose> poses = curve(10);
  Trajectory truth, estimate;
  for (int i = 0; i < 10; ++i) truth.push_back({i * 100'000'000LL, poses[i]});
  estimate.push_back({300'000'000LL + 2'000'000, poses[0]});  // 2 ms after truth 3
  estimate.push_back({100'000'000LL - 4'000'000, poses[1]});  // 4 ms before truth 1 (unsorted input)
  estimate.push_back({550'000'000LL, poses[2]});              // 50 ms from either: none
  const Associated a = associate(estimate, truth);
  ASSERT_EQ(a.stamps_ns.size(), 2u);
  EXPECT_EQ(a.stamps_ns[0], 96'000'000);
  EXPECT_TRUE(a.truth[0].isApprox(poses[1]));
  EXPECT_TRUE(a.estimate[0].isApprox(poses[1]));
  EXPECT_TRUE(a.truth[1].isApprox(poses[3]));
  EXPECT_EQ(associate(estimate, truth, 1'000'000).stamps_ns.size(), 0u);
  EXPECT_EQ(associate(estimate, {}).stamps_ns.size(), 0u);
}

TEST(TrajectoryPlot, WritesAPngWithBothTrajectories) {
  const fs::path dir = tempFolder("plot");
  const std::vector<Pose> truth = curve(60);
  std::vector<Pose> estimate;
  for (const Pose& p : truth) estimate.push_back(makePose(p.linear(), p.translation() + Eigen::Vector3d(0.3, 0, 0)));
  const std::string png = (dir / "plot.png").string();
  const Status s = plotTrajectories(png, truth, estimate, "test plot");
  ASSERT_TRUE(s.ok()) << s.error();
  const cv::Mat img = cv::imread(png, cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  int dark = 0, orange = 0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      const cv::Vec3b c = img.at<cv::Vec3b>(y, x);
      dark += c[0] < 60 && c[1] < 60 && c[2] < 60;
      orange += c[2] > 200 && c[0] < 60;
    }
  EXPECT_GT(dark, 500);  // truth, text, scale bar
  EXPECT_GT(orange, 300);
  EXPECT_TRUE(plotTrajectories(png, truth, {}, "truth only", "xz").ok());
  EXPECT_FALSE(plotTrajectories(png, truth, estimate, "bad", "yz").ok());
  EXPECT_FALSE(plotTrajectories(png, {}, {}, "empty").ok());
  const Status unwritable = plotTrajectories((dir / "no" / "such" / "p.png").string(), truth, estimate, "x");
  ASSERT_FALSE(unwritable.ok());
  EXPECT_NE(unwritable.error().find("p.png"), std::string::npos);
}

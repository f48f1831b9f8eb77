// Pose-graph optimisation: a drifting loop closed by one loop edge, the graph of a map, and the
// correction of map points with their reference keyframes.
#include <random>

#include <gtest/gtest.h>

#include "planetary_perception/stereo_slam/pose_graph.h"

namespace pp = planetary_perception;
namespace ss = planetary_perception::stereo_slam;

namespace {

// Poses on a circle of radius 5 m, the optical axis along the direction of travel (y down).
std::vector<pp::Pose> circle(int n) {
  std::vector<pp::Pose> out;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    // Yaw about the optical frame's -y (up), position in the x-z plane.
    const Eigen::Matrix3d R = pp::expSO3(Eigen::Vector3d(0, -a, 0));
    out.push_back(pp::makePose(R, Eigen::Vector3d(5 * std::sin(a), 0.1 * std::sin(3 * a), 5 - 5 * std::cos(a))));
  }
  return out;
}

double meanPositionError(const std::map<int, pp::Pose>& poses, const std::vector<pp::Pose>& truth) {
  double sum = 0;
  for (const auto& [id, T] : poses) sum += (T.translation() - truth[static_cast<std::size_t>(id)].translation()).norm();
  return sum / static_cast<double>(poses.size());
}

}  // namespace

TEST(PoseGraph, LoopEdgeRemovesAccumulatedDrift) {
  const int n = 30;
  const std::vector<pp::Pose> truth = circle(n);
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 1);
  // Odometry with a systematic heading bias plus noise: the chained poses drift.
  std::vector<ss::PoseGraphEdge> edges;
  std::map<int, pp::Pose> poses;
  poses[0] = truth[0];
  for (int i = 0; i + 1 < n; ++i) {
    const pp::Pose rel = truth[static_cast<std::size_t>(i)].inverse() * truth[static_cast<std::size_t>(i + 1)];
    const Eigen::Vector3d w = Eigen::Vector3d(0.002 * noise(rng), -0.012 + 0.002 * noise(rng), 0.002 * noise(rng));
    const Eigen::Vector3d dt = 0.003 * Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    const pp::Pose measured = pp::makePose(rel.linear() * pp::expSO3(w), rel.translation() + dt);
    edges.push_back({i, i + 1, measured, pp::Matrix6d::Identity()});
    poses[i + 1] = poses[i] * measured;
  }
  // The loop: the last pose measured against the first without drift (geometric verification).
  edges.push_back(
      {n - 1, 0, truth[static_cast<std::size_t>(n - 1)].inverse() * truth[0], pp::Matrix6d::Identity() * 10});
  const double before = meanPositionError(poses, truth);
  ASSERT_GT(before, 0.5) << "the test needs drift";

  const auto r = ss::optimizePoseGraph(poses, edges, 0);
  ASSERT_TRUE(r) << r.error();
  EXPECT_EQ(r->poses, n);
  EXPECT_EQ(r->edges, n);
  EXPECT_GT(r->iterations, 0);
  EXPECT_LT(r->final_cost, 0.01 * r->initial_cost);
  EXPECT_TRUE(poses.at(0).isApprox(truth[0], 1e-12)) << "the fixed pose does not move";
  const double after = meanPositionError(poses, truth);
  EXPECT_LT(after, before / 10) << "drift " << before << " m -> " << after << " m";
  for (const auto& [id, T] : poses) EXPECT_TRUE(pp::isValidPose(T, 1e-9)) << id;
}

TEST(PoseGraph, ConsistentEdgesKeepThePoses) {
  const std::vector<pp::Pose> truth = circle(8);
  std::map<int, pp::Pose> poses;
  std::vector<ss::PoseGraphEdge> edges;
  for (int i = 0; i < 8; ++i) poses[i] = truth[static_cast<std::size_t>(i)];
  for (int i = 0; i < 8; ++i) {
    const int j = (i + 1) % 8;
    pp::Matrix6d info = pp::Matrix6d::Identity();
    info(0, 3) = info(3, 0) = 0.3;  // a full information matrix, weighted through its Cholesky factor
    edges.push_back({i, j, truth[static_cast<std::size_t>(i)].inverse() * truth[static_cast<std::size_t>(j)], info});
  }
  const auto r = ss::optimizePoseGraph(poses, edges, 3);
  ASSERT_TRUE(r) << r.error();
  EXPECT_LT(r->initial_cost, 1e-20);
  for (int i = 0; i < 8; ++i) EXPECT_TRUE(poses[i].isApprox(truth[static_cast<std::size_t>(i)], 1e-9)) << i;
}

TEST(PoseGraph, RejectsInvalidGraphs) {
  std::map<int, pp::Pose> poses{{0, pp::Pose::Identity()}, {1, pp::Pose::Identity()}};
  std::vector<ss::PoseGraphEdge> edges{{0, 2, pp::Pose::Identity(), pp::Matrix6d::Identity()}};
  auto r = ss::optimizePoseGraph(poses, edges, 0);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("missing"), std::string::npos) << r.error();
  EXPECT_FALSE(ss::optimizePoseGraph(poses, {}, 5)) << "the fixed pose must exist";
  edges = {{0, 1, pp::Pose::Identity(), -pp::Matrix6d::Identity()}};
  r = ss::optimizePoseGraph(poses, edges, 0);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("positive definite"), std::string::npos) << r.error();
}

namespace {

// Three keyframes; points 0..39 seen by keyframes 0 and 1, 40..79 by all three.
ss::SlamMap threeKeyframeMap(const std::vector<pp::Pose>& poses) {
  ss::SlamMap map;
  for (const pp::Pose& T : poses) {
    ss::Keyframe kf;
    kf.T_map_cam = T;
    kf.features.left.keypoints.resize(80);
    kf.features.u_right.assign(80, -1.f);
    kf.features.rules.assign(80, ss::kNone);
    map.addKeyframe(kf);
  }
  for (int i = 0; i < 80; ++i) {
    ss::MapPoint p;
    p.reference_keyframe = i % 3 == 0 ? 1 : 0;
    p.position = poses[static_cast<std::size_t>(p.reference_keyframe)] * Eigen::Vector3d(0.1 * i - 4, 0.5, 6);
    const int id = map.addPoint(p);
    for (int k = 0; k < (i < 40 ? 2 : 3); ++k) map.addObservation(id, k, i);
  }
  return map;
}

}  // namespace

TEST(PoseGraph, MapGraphHasConsecutiveAndCovisibleEdges) {
  const std::vector<pp::Pose> truth = circle(12);
  const ss::SlamMap map = threeKeyframeMap({truth[0], truth[1], truth[2]});
  const std::vector<ss::PoseGraphEdge> edges = ss::mapGraphEdges(map, 30);
  ASSERT_EQ(edges.size(), 3u);  // 0-1 (80 shared), 0-2 (40), 1-2 (40)
  std::map<std::pair<int, int>, double> weight;
  for (const ss::PoseGraphEdge& e : edges) {
    weight[{e.from, e.to}] = e.information(0, 0);
    EXPECT_TRUE(e.T_from_to.isApprox(map.keyframe(e.from).T_map_cam.inverse() * map.keyframe(e.to).T_map_cam, 1e-12));
  }
  EXPECT_DOUBLE_EQ(weight.at({0, 1}), 80);
  EXPECT_DOUBLE_EQ(weight.at({0, 2}), 40);
  EXPECT_DOUBLE_EQ(weight.at({1, 2}), 40);
  // Above the shared count only the consecutive edges remain.
  EXPECT_EQ(ss::mapGraphEdges(map, 50).size(), 2u);
}

TEST(PoseGraph, CorrectMapMovesPointsWithTheirReferenceKeyframe) {
  const std::vector<pp::Pose> truth = circle(12);
  ss::SlamMap map = threeKeyframeMap({truth[0], truth[1], truth[2]});
  std::vector<Eigen::Vector3d> in_ref;  // each point in its reference keyframe's frame
  std::vector<Eigen::Vector3d> before;
  for (const ss::MapPoint& p : map.points()) {
    in_ref.push_back(map.keyframe(p.reference_keyframe).T_map_cam.inverse() * p.position);
    before.push_back(p.position);
  }
  const pp::Pose moved = pp::makePose(pp::expSO3(Eigen::Vector3d(0, 0.2, 0.05)), Eigen::Vector3d(0.5, -0.1, 0.3)) *
                         map.keyframe(1).T_map_cam;
  ss::correctMap(map, {{1, moved}});
  EXPECT_TRUE(map.keyframe(1).T_map_cam.isApprox(moved, 1e-12));
  EXPECT_TRUE(map.keyframe(0).T_map_cam.isApprox(truth[0], 1e-12));
  for (const ss::MapPoint& p : map.points()) {
    const auto i = static_cast<std::size_t>(p.id);
    if (p.reference_keyframe == 1) {
      EXPECT_LT((map.keyframe(1).T_map_cam.inverse() * p.position - in_ref[i]).norm(), 1e-9) << p.id;
      EXPECT_GT((p.position - before[i]).norm(), 0.1) << p.id;
    } else {
      EXPECT_EQ(p.position, before[i]) << p.id;
    }
  }
}

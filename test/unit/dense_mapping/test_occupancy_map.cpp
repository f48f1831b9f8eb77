// The OctoMap of dense points: a wall seen from an origin (occupied at the wall, free before it,
// unknown behind), both insertions agreeing, colour, the range limit, and .bt / .ot files.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <random>
#include <set>
#include <tuple>

#include <octomap/ColorOcTree.h>
#include <octomap/OcTree.h>

#include "planetary_perception/dense_mapping/occupancy_map.h"

namespace planetary_perception::dense_mapping {
namespace {

namespace fs = std::filesystem;

// A 2 m x 2 m wall at x = 3.05 (a voxel centre at 10 cm), points every 2 cm, one colour.
Cloud wall(double x = 3.05) {
  Cloud c;
  for (int i = -50; i <= 50; ++i)
    for (int j = -50; j <= 50; ++j) {
      Point p;
      p.x = static_cast<float>(x);
      p.y = 0.02f * i;
      p.z = 0.02f * j;
      p.r = 200;
      p.g = 100;
      p.b = 50;
      c.push_back(p);
    }
  return c;
}

OccupancyMapOptions options(bool discretised) {
  OccupancyMapOptions o;
  o.resolution_m = 0.1;
  o.discretised = discretised;
  return o;
}

enum class State { kUnknown, kFree, kOccupied };
State state(const OccupancyMap& map, double x, double y, double z) {
  const auto* n = map.tree().search(x, y, z);
  if (n == nullptr) return State::kUnknown;
  return map.tree().isNodeOccupied(n) ? State::kOccupied : State::kFree;
}

std::set<std::tuple<int, int, int>> voxels(const Cloud& c, double res) {
  std::set<std::tuple<int, int, int>> s;
  for (const auto& p : c)
    s.emplace(static_cast<int>(std::floor(p.x / res)), static_cast<int>(std::floor(p.y / res)),
              static_cast<int>(std::floor(p.z / res)));
  return s;
}

class OccupancyModes : public ::testing::TestWithParam<bool> {};

TEST_P(OccupancyModes, WallSeenFromTheOrigin) {
  OccupancyMap map(options(GetParam()));
  map.insert(wall(), Eigen::Vector3d::Zero());
  EXPECT_EQ(state(map, 3.05, 0.05, 0.05), State::kOccupied);
  EXPECT_EQ(state(map, 3.05, -0.75, 0.85), State::kOccupied);
  for (const double x : {0.05, 1.05, 2.05, 2.85}) EXPECT_EQ(state(map, x, 0.0, 0.0), State::kFree) << x;
  EXPECT_EQ(state(map, 1.55, 0.45, -0.35), State::kFree);
  for (const double x : {3.25, 4.05, 6.0}) EXPECT_EQ(state(map, x, 0.0, 0.0), State::kUnknown) << x;
  EXPECT_EQ(state(map, 1.0, 2.0, 0.0), State::kUnknown);  // outside the rays
  // 2 m / 10 cm: the wall's 21 x 21 voxels (its edge points at +-1.00 start a voxel of their own).
  EXPECT_EQ(map.occupiedCount(), 21u * 21u);
  const Cloud occ = map.occupiedCentres();
  ASSERT_EQ(occ.size(), map.occupiedCount());
  for (const auto& p : occ) {
    EXPECT_NEAR(p.x, 3.05, 1e-4);
    EXPECT_EQ(p.r, 200);
    EXPECT_EQ(p.g, 100);
    EXPECT_EQ(p.b, 50);
  }
  EXPECT_GT(map.memoryBytes(), 0u);
  map.clear();
  EXPECT_EQ(map.occupiedCount(), 0u);
}

TEST_P(OccupancyModes, PointsBeyondMaxRangeAreDropped) {
  OccupancyMapOptions o = options(GetParam());
  o.max_range_m = 2.5;
  OccupancyMap map(o);
  map.insert(wall(), Eigen::Vector3d::Zero());
  EXPECT_EQ(map.occupiedCount(), 0u);
  EXPECT_EQ(state(map, 1.05, 0.0, 0.0), State::kUnknown);  // no free ray either
  o.max_range_m = -1;
  OccupancyMap unlimited(o);
  unlimited.insert(wall(), Eigen::Vector3d::Zero());
  EXPECT_EQ(unlimited.occupiedCount(), 21u * 21u);
}

INSTANTIATE_TEST_SUITE_P(DenseMapping, OccupancyModes, ::testing::Values(true, false),
                         [](const auto& info) { return info.param ? "discretised" : "raycast"; });

TEST(OccupancyMap, DiscretisedAndRayCastAgreeOnOccupiedVoxels) {
  // Two walls and a floor seen from two origins.
  Cloud scene = wall(3.05);
  const Cloud back = wall(5.05);
  for (const auto& p : back)
    if (p.y > 0.3f) scene.push_back(p);
  for (int i = 0; i < 200; ++i)
    for (int j = -40; j <= 40; ++j) {
      Point p;
      p.x = 0.5f + 0.02f * i;
      p.y = 0.03f * j;
      p.z = -1.13f;
      scene.push_back(p);
    }
  OccupancyMap disc(options(true)), ray(options(false));
  for (const Eigen::Vector3d& origin : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.5, -0.3, 0.2)}) {
    disc.insert(scene, origin);
    ray.insert(scene, origin);
  }
  EXPECT_GT(disc.occupiedCount(), 500u);
  const auto a = voxels(disc.occupiedCentres(), 0.1), b = voxels(ray.occupiedCentres(), 0.1);
  std::size_t common = 0;
  for (const auto& v : a) common += b.count(v);
  // The rays differ in where they end (a voxel's centre or the point), so a few voxels may differ.
  EXPECT_GE(common, 0.98 * std::max(a.size(), b.size()));
  // The free space between origin and the first wall is the same.
  for (const double x : {0.35, 1.05, 2.55}) EXPECT_EQ(state(disc, x, 0.05, 0.05), state(ray, x, 0.05, 0.05)) << x;
}

TEST(OccupancyMap, FarApartPointsWithoutRangeLimit) {
  // Rays spanning a box too large for the bitmap: the sorted-vector path.
  OccupancyMapOptions o = options(true);
  o.max_range_m = -1;
  OccupancyMap disc(o);
  Cloud c;
  for (const Eigen::Vector3f& q : {Eigen::Vector3f(800.05f, 0.05f, 0.05f), Eigen::Vector3f(0.05f, 800.05f, 0.05f),
                                   Eigen::Vector3f(0.05f, 0.05f, -799.95f)}) {
    Point p;
    p.getVector3fMap() = q;
    c.push_back(p);
  }
  disc.insert(c, Eigen::Vector3d(0.01, 0.01, 0.01));
  EXPECT_EQ(disc.occupiedCount(), 3u);
  EXPECT_EQ(state(disc, 800.05, 0.05, 0.05), State::kOccupied);
  EXPECT_EQ(state(disc, 400.05, 0.05, 0.05), State::kFree);
  EXPECT_EQ(state(disc, 0.05, 0.05, -400.05), State::kFree);
  EXPECT_EQ(state(disc, 400.05, 400.05, 0.05), State::kUnknown);
}

// What the discretised insertion must give, from OctoMap itself: the distinct end voxels, and the
// voxels computeRayKeys lists from the origin to each end voxel's centre, less the end voxels.
struct Expected {
  octomap::KeySet ends, free;
};
Expected expected(const octomap::ColorOcTree& tree, const Cloud& points, const Eigen::Vector3d& origin) {
  Expected e;
  for (const auto& p : points) e.ends.insert(tree.coordToKey(octomap::point3d(p.x, p.y, p.z)));
  const octomap::point3d o(static_cast<float>(origin.x()), static_cast<float>(origin.y()),
                           static_cast<float>(origin.z()));
  octomap::KeyRay ray;
  for (const auto& k : e.ends) {
    EXPECT_TRUE(tree.computeRayKeys(o, tree.keyToCoord(k), ray));
    for (const auto& f : ray)
      if (e.ends.count(f) == 0) e.free.insert(f);
  }
  return e;
}

// Every finest voxel the tree knows (pruned leaves expanded), with its log-odds.
std::map<std::tuple<int, int, int>, float> knownVoxels(const octomap::ColorOcTree& tree) {
  std::map<std::tuple<int, int, int>, float> known;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    const int size = 1 << (tree.getTreeDepth() - it.getDepth()), half = size / 2;
    const octomap::OcTreeKey k = it.getKey();  // a coarser leaf's key is its centre
    for (int x = 0; x < size; ++x)
      for (int y = 0; y < size; ++y)
        for (int z = 0; z < size; ++z) known[{k[0] - half + x, k[1] - half + y, k[2] - half + z}] = it->getLogOdds();
  }
  return known;
}

// Random points in a box about a random origin, plus exact ties: points at voxel centres on
// lines and diagonals from the origin's voxel centre (crossings at equal distances).
Cloud randomRays(std::mt19937& rng, Eigen::Vector3d& origin, double half_box, int n) {
  std::uniform_real_distribution<double> u(-1, 1);
  origin = Eigen::Vector3d(u(rng), u(rng), u(rng)) * 2.0;
  Cloud c;
  for (int i = 0; i < n; ++i) {
    Point p;
    p.getVector3fMap() = (origin + Eigen::Vector3d(u(rng), u(rng), u(rng)) * half_box).cast<float>();
    c.push_back(p);
  }
  return c;
}
Cloud tiedRays(const Eigen::Vector3d& origin_centre, double res, int reach) {
  Cloud c;
  for (int x = -1; x <= 1; ++x)
    for (int y = -1; y <= 1; ++y)
      for (int z = -1; z <= 1; ++z)
        for (int k = 1; k <= reach; k += 3)
          for (const Eigen::Vector3i& m :
               {Eigen::Vector3i(x, y, z), Eigen::Vector3i(2 * x, y, z), Eigen::Vector3i(x, 2 * y, 3 * z)}) {
            if (m.isZero()) continue;
            Point p;
            p.getVector3fMap() = (origin_centre + res * k * m.cast<double>()).cast<float>();
            c.push_back(p);
          }
  return c;
}

// The traversal is checked against computeRayKeys voxel for voxel: each cloud into a fresh map
// must make exactly the expected voxels known, free (one miss) or occupied (one hit).
void expectExactRays(double half_box, double res, int clouds, int points) {
  std::mt19937 rng(7);
  OccupancyMapOptions o = options(true);
  o.resolution_m = res;
  o.max_range_m = -1;
  std::size_t checked = 0;
  for (int c = 0; c <= clouds; ++c) {
    Eigen::Vector3d origin;
    Cloud cloud = randomRays(rng, origin, half_box, points);
    if (c == clouds) {  // the ties, from a voxel centre
      const octomap::ColorOcTree probe(res);
      const octomap::point3d centre = probe.keyToCoord(probe.coordToKey(0.3, 0.1, -0.2));
      origin = Eigen::Vector3d(centre.x(), centre.y(), centre.z());
      cloud = tiedRays(origin, res, static_cast<int>(half_box / res / 3));
    }
    OccupancyMap map(o);
    map.insert(cloud, origin);
    const Expected e = expected(map.tree(), cloud, origin);
    const auto known = knownVoxels(map.tree());
    const float miss = map.tree().getProbMissLog(), hit = map.tree().getProbHitLog();
    EXPECT_EQ(known.size(), e.ends.size() + e.free.size()) << "cloud " << c;
    std::size_t wrong = 0;
    for (const auto& [keys, want] : {std::pair{&e.free, miss}, std::pair{&e.ends, hit}})
      for (const auto& k : *keys) {
        const auto it = known.find({k[0], k[1], k[2]});
        wrong += it == known.end() || it->second != want;
      }
    EXPECT_EQ(wrong, 0u) << "cloud " << c;
    checked += e.free.size();
  }
  EXPECT_GT(checked, 10000u);
}

TEST(OccupancyMap, DiscretisedRaysAreComputeRayKeysVoxelForVoxel) {
  expectExactRays(6.0, 0.05, 6, 400);  // the bitmap of the rays' box
}

TEST(OccupancyMap, DiscretisedRaysAreComputeRayKeysWithoutTheBitmap) {
  expectExactRays(40.0, 0.05, 2, 150);  // a box of more than 2^27 voxels: the sorted vector
}

TEST(OccupancyMap, DiscretisedUpdatesAreOctoMapsPerVoxelUpdates) {
  // Several clouds into one map, against OctoMap's own updateNode once per voxel and cloud
  // (occupied winning), so that the one-pass update (and its whole-subtree misses) cannot drift.
  std::mt19937 rng(11);
  OccupancyMapOptions o = options(true);
  o.max_range_m = -1;
  OccupancyMap map(o);
  octomap::ColorOcTree ref(o.resolution_m);
  ref.setProbHit(o.prob_hit);
  ref.setProbMiss(o.prob_miss);
  ref.setClampingThresMin(o.clamp_min);
  ref.setClampingThresMax(o.clamp_max);
  for (int c = 0; c < 8; ++c) {
    Eigen::Vector3d origin;
    Cloud cloud = randomRays(rng, origin, 3.0, 300);
    const Cloud w = wall(2.05 + 0.1 * c);  // a dense surface: whole free subtrees
    cloud.insert(cloud.end(), w.begin(), w.end());
    map.insert(cloud, origin);
    const Expected e = expected(ref, cloud, origin);
    for (const auto& k : e.free) ref.updateNode(k, false, true);
    for (const auto& k : e.ends) ref.updateNode(k, true, true);
  }
  ref.updateInnerOccupancy();
  const auto a = knownVoxels(map.tree()), b = knownVoxels(ref);
  ASSERT_EQ(a.size(), b.size());
  std::size_t differ = 0;
  for (auto i = a.begin(), j = b.begin(); i != a.end(); ++i, ++j)
    differ += i->first != j->first || i->second != j->second;
  EXPECT_EQ(differ, 0u);
  EXPECT_GT(a.size(), 50000u);
}

TEST(OccupancyMap, BtAndOtRoundTrips) {
  const fs::path dir = fs::temp_directory_path() / "pp_test_occupancy_map";
  fs::create_directories(dir);
  OccupancyMap map(options(true));
  map.insert(wall(), Eigen::Vector3d::Zero());
  const Cloud before = map.occupiedCentres();
  for (const char* name : {"map.bt", "map.ot"}) {
    const std::string path = (dir / name).string();
    const Status st = map.write(path);
    ASSERT_TRUE(st) << st.error();
    const auto back = OccupancyMap::read(path);
    ASSERT_TRUE(back) << back.error();
    EXPECT_EQ(back->occupiedCount(), map.occupiedCount()) << name;
    EXPECT_DOUBLE_EQ(back->options().resolution_m, 0.1);
    EXPECT_EQ(state(*back, 1.05, 0, 0), State::kFree) << name;
    if (std::string(name) == "map.ot") {
      const Cloud after = back->occupiedCentres();
      ASSERT_EQ(after.size(), before.size());
      for (std::size_t i = 0; i < after.size(); ++i) {
        EXPECT_FLOAT_EQ(after[i].x, before[i].x);
        EXPECT_EQ(after[i].r, before[i].r);
        EXPECT_EQ(after[i].g, before[i].g);
        EXPECT_EQ(after[i].b, before[i].b);
      }
    }
  }
  fs::remove_all(dir);
}

TEST(OccupancyMap, FileErrorsNameThePath) {
  const fs::path dir = fs::temp_directory_path() / "pp_test_occupancy_map_errors";
  fs::create_directories(dir);
  OccupancyMap map(options(true));
  map.insert(wall(), Eigen::Vector3d::Zero());
  const std::string nowhere = (dir / "no_such_dir" / "map.bt").string();
  const Status st = map.write(nowhere);
  ASSERT_FALSE(st);
  EXPECT_NE(st.error().find(nowhere), std::string::npos);
  const std::string bad_ext = (dir / "map.octomap").string();
  const Status ext = map.write(bad_ext);
  ASSERT_FALSE(ext);
  EXPECT_NE(ext.error().find(bad_ext), std::string::npos);
  EXPECT_FALSE(OccupancyMap::read(bad_ext));
  const auto missing = OccupancyMap::read(nowhere);
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().find(nowhere), std::string::npos);
  // An .ot of a plain OcTree is not a ColorOcTree.
  octomap::OcTree plain(0.1);
  plain.updateNode(octomap::point3d(1, 1, 1), true);
  const std::string plain_ot = (dir / "plain.ot").string();
  ASSERT_TRUE(plain.write(plain_ot));
  const auto not_colour = OccupancyMap::read(plain_ot);
  ASSERT_FALSE(not_colour);
  EXPECT_NE(not_colour.error().find("ColorOcTree"), std::string::npos);
  EXPECT_NE(not_colour.error().find(plain_ot), std::string::npos);
  fs::remove_all(dir);
}

TEST(OccupancyMap, OptionsProblem) {
  OccupancyMapOptions o;
  EXPECT_EQ(o.problem(), "");
  o.resolution_m = -1;
  EXPECT_NE(o.problem().find("resolution_m"), std::string::npos);
  o = OccupancyMapOptions();
  o.prob_hit = 0.4;
  EXPECT_NE(o.problem().find("prob_hit"), std::string::npos);
  o = OccupancyMapOptions();
  o.clamp_max = 1.5;
  EXPECT_NE(o.problem().find("clamp_max"), std::string::npos);
  EXPECT_THROW(OccupancyMap{o}, std::invalid_argument);
}

}  // namespace
}  // namespace planetary_perception::dense_mapping

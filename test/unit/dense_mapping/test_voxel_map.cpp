// The voxel map: hits per cloud, mean positions and colours, min_hits, removal as the exact inverse of insertion,
// and an order that does not depend on the insertion history.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "planetary_perception/dense_mapping/voxel_map.h"

namespace planetary_perception::dense_mapping {
namespace {

Point point(float x, float y, float z, std::uint8_t r = 0, std::uint8_t g = 0, std::uint8_t b = 0) {
  Point p;
  p.x = x;
  p.y = y;
  p.z = z;
  p.r = r;
  p.g = g;
  p.b = b;
  return p;
}

void expectSame(const Cloud& a, const Cloud& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].x, b[i].x);
    EXPECT_EQ(a[i].y, b[i].y);
    EXPECT_EQ(a[i].z, b[i].z);
    EXPECT_EQ(a[i].r, b[i].r);
    EXPECT_EQ(a[i].g, b[i].g);
    EXPECT_EQ(a[i].b, b[i].b);
  }
}

Cloud randomCloud(int n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> xy(-2, 2), z(-0.3f, 0.3f);
  std::uniform_int_distribution<int> c(0, 255);
  Cloud cloud;
  for (int i = 0; i < n; ++i)
    cloud.push_back(point(xy(rng), xy(rng), z(rng), static_cast<std::uint8_t>(c(rng)),
                          static_cast<std::uint8_t>(c(rng)), static_cast<std::uint8_t>(c(rng))));
  return cloud;
}

TEST(VoxelMap, HitsCountCloudsAndTheMeansArePerPoint) {
  VoxelMapOptions o;
  o.resolution_m = 0.1;
  o.min_hits = 2;
  VoxelMap map(o);
  Cloud c;
  c.push_back(point(0.01f, 0.02f, 0.03f, 10, 100, 200));
  c.push_back(point(0.09f, 0.05f, 0.01f, 20, 110, 220));
  c.push_back(point(0.05f, 0.05f, 0.05f, 30, 120, 240));
  c.push_back(point(-0.01f, 0.05f, 0.05f, 255, 255, 255));  // in the voxel at x in [-0.1, 0)
  c.push_back(point(std::numeric_limits<float>::quiet_NaN(), 0, 0));
  map.insert(c);
  // Three points in one voxel are one cloud's hit: not yet seen twice.
  EXPECT_EQ(map.voxelCount(), 2u);
  EXPECT_EQ(map.occupiedCount(), 0u);
  Cloud again;
  for (int i = 0; i < 3; ++i) again.push_back(c[i]);
  map.insert(again);
  EXPECT_EQ(map.occupiedCount(), 1u);
  const Cloud occ = map.occupied();
  ASSERT_EQ(occ.size(), 1u);
  EXPECT_NEAR(occ[0].x, 0.05, 1e-4);  // the mean of the six points
  EXPECT_NEAR(occ[0].y, 0.04, 1e-4);
  EXPECT_NEAR(occ[0].z, 0.03, 1e-4);
  EXPECT_EQ(occ[0].r, 20);
  EXPECT_EQ(occ[0].g, 110);
  EXPECT_EQ(occ[0].b, 220);
  EXPECT_GT(map.memoryBytes(), 0u);
  o.centroid = false;
  VoxelMap centres(o);
  centres.insert(c);
  centres.insert(again);
  ASSERT_EQ(centres.occupied().size(), 1u);
  EXPECT_NEAR(centres.occupied()[0].y, 0.05, 1e-6);

  o.min_hits = 1;
  VoxelMap all(o);
  all.insert(c);
  const Cloud both = all.occupied();
  ASSERT_EQ(both.size(), 2u);
  EXPECT_NEAR(both[0].x, -0.05, 1e-6);  // sorted by index: the negative x first
  EXPECT_EQ(both[0].r, 255);
  all.clear();
  EXPECT_EQ(all.voxelCount(), 0u);
}

TEST(VoxelMap, RemoveIsTheExactInverseOfInsert) {
  const Cloud a = randomCloud(3000, 1), b = randomCloud(3000, 2);
  VoxelMap fused, only_a;  // a twice: its voxels are seen by min_hits = 2 clouds
  fused.insert(a);
  fused.insert(b);
  fused.insert(a);
  fused.remove(b);
  only_a.insert(a);
  only_a.insert(a);
  EXPECT_EQ(fused.voxelCount(), only_a.voxelCount());
  EXPECT_EQ(fused.occupiedCount(), only_a.occupiedCount());
  EXPECT_GT(only_a.occupiedCount(), 0u);
  expectSame(fused.occupied(), only_a.occupied());
  fused.remove(a);
  fused.remove(a);
  EXPECT_EQ(fused.voxelCount(), 0u);
}

TEST(VoxelMap, OccupiedDoesNotDependOnInsertionOrder) {
  const Cloud a = randomCloud(5000, 3);
  Cloud shuffled = a;
  std::mt19937 rng(4);
  std::shuffle(shuffled.begin(), shuffled.end(), rng);
  VoxelMap m1, m2;
  m1.insert(a);
  m1.insert(a);
  m2.insert(shuffled);
  m2.insert(randomCloud(2000, 5));
  m2.insert(shuffled);
  m2.remove(randomCloud(2000, 5));
  expectSame(m1.occupied(), m2.occupied());
  EXPECT_EQ(m1.occupiedCount(), m1.voxelCount());  // every voxel hit twice
}

TEST(VoxelMap, OptionsProblem) {
  VoxelMapOptions o;
  EXPECT_EQ(o.problem(), "");
  o.resolution_m = 0;
  EXPECT_NE(o.problem().find("resolution_m"), std::string::npos);
  o = VoxelMapOptions();
  o.min_hits = 0;
  EXPECT_NE(o.problem().find("min_hits"), std::string::npos);
  EXPECT_THROW(VoxelMap{o}, std::invalid_argument);
}

}  // namespace
}  // namespace planetary_perception::dense_mapping

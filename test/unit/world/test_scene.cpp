#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "planetary_perception/common/labels.h"
#include "planetary_perception/world/scene.h"

using namespace planetary_perception;
using namespace planetary_perception::world;

namespace {

SceneConfig small(std::uint64_t seed) {
  SceneConfig c = SceneConfig::depot(true, seed);
  c.size_x_m = 2.0;
  c.size_y_m = 2.0;
  c.resolution_m = 0.02;
  return c;
}

}  // namespace

TEST(Scene, SameSeedSameSceneBitForBit) {
  const Scene a = generateScene(small(7)), b = generateScene(small(7)), c = generateScene(small(8));
  EXPECT_EQ(a.ground.z, b.ground.z);
  ASSERT_EQ(a.objects.size(), b.objects.size());
  for (std::size_t i = 0; i < a.objects.size(); ++i) EXPECT_EQ(a.objects[i].mesh.vertices, b.objects[i].mesh.vertices);
  EXPECT_NE(a.ground.z, c.ground.z);
}

TEST(Scene, TubeLiesOnTheSandWithItsAxisAlongYaw) {
  SceneConfig cfg = small(3);
  cfg.tube_yaw_deg = 30.0;
  cfg.tube_xy_m = {0.2, -0.1};
  const Scene s = generateScene(cfg);
  ASSERT_TRUE(s.T_map_tube.has_value());
  const Pose& T = *s.T_map_tube;
  EXPECT_NEAR(T.translation().x(), 0.2, 1e-9);
  EXPECT_NEAR(T.translation().y(), -0.1, 1e-9);
  // Centre 0.8 radius above the sand at its ends, on average.
  const double r = cfg.tube_diameter_m / 2;
  EXPECT_NEAR(T.translation().z() - s.ground.height(0.2, -0.1), 0.8 * r, 0.004);
  const Eigen::Vector3d axis = T.linear().col(0);
  EXPECT_NEAR(std::atan2(axis.y(), axis.x()), 30.0 * M_PI / 180, 0.02);
  EXPECT_TRUE(isRotation(T.linear(), 1e-9));
  // The tube is the last object and the only one labelled tube.
  int tubes = 0;
  for (const auto& o : s.objects) tubes += o.label == labels::kTube;
  EXPECT_EQ(tubes, 1);
  EXPECT_EQ(s.objects.back().label, labels::kTube);
}

TEST(Scene, RocksKeepClearOfTheTubeAndArePartlyBuried) {
  const SceneConfig cfg = small(5);
  const Scene s = generateScene(cfg);
  int rocks = 0;
  for (const auto& o : s.objects) {
    if (o.material != Material::kRock) continue;
    ++rocks;
    const Eigen::Vector3d c = o.T_map_object.translation();
    EXPECT_GT(std::hypot(c.x(), c.y()), cfg.rock_free_radius_m) << o.name;
    // Some of the rock is below the sand at its centre, some above.
    float zmin = 1e9f, zmax = -1e9f;
    for (const auto& v : o.mesh.vertices) zmin = std::min(zmin, v.z()), zmax = std::max(zmax, v.z());
    const double ground = s.ground.height(c.x(), c.y());
    EXPECT_LT(zmin, ground) << o.name;
    EXPECT_GT(zmax, ground) << o.name;
  }
  EXPECT_GT(rocks, 5);
}

TEST(Scene, ConfigRoundTripsThroughYaml) {
  SceneConfig cfg = SceneConfig::site(9);
  cfg.tube = true;
  cfg.tube_xy_m = {1.5, -2.0};
  cfg.dust = 0.3;
  ConfigReader r(YAML::Load(cfg.toYaml()));
  const SceneConfig back = SceneConfig::fromConfig(r);
  r.finish();
  EXPECT_EQ(back.toYaml(), cfg.toYaml());
  EXPECT_EQ(back.seed, 9u);
  EXPECT_EQ(back.tube_xy_m, cfg.tube_xy_m);
}

TEST(Scene, BadConfigsNameTheKey) {
  auto error = [](const std::string& yaml) -> std::string {
    try {
      ConfigReader r(YAML::Load(yaml), "scene");
      SceneConfig::fromConfig(r);
      r.finish();
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(error("resolution_m: 0").find("'scene.resolution_m'"), std::string::npos);
  EXPECT_NE(error("resolution_m: 0.001\nsize_x_m: 1000\nsize_y_m: 1000").find("50 million"), std::string::npos);
  EXPECT_NE(error("rock_min_diameter_m: 0.5\nrock_max_diameter_m: 0.2").find("'scene.rock_min_diameter_m'"),
            std::string::npos);
  EXPECT_NE(error("tube_xy_m: [10, 0]").find("outside the scene"), std::string::npos);
  EXPECT_NE(error("dust: 2").find("'scene.dust'"), std::string::npos);
  EXPECT_NE(error("rocks: 3").find("unknown config key 'scene.rocks'"), std::string::npos);
}

#include <cmath>

#include <gtest/gtest.h>

#include "planetary_perception/common/static_frames.h"

using namespace planetary_perception;

namespace {

StaticFrames load(const std::string& yaml) {
  ConfigReader r(YAML::Load(yaml), "rover_frames");
  StaticFrames f = StaticFrames::fromConfig(r);
  r.finish();
  return f;
}

std::string errorOf(const std::string& yaml) {
  try {
    load(yaml);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

const char* kRig = R"(
frames:
  - {parent: base_link, child: cam_link, xyz_m: [1, 0, 2], rpy_rad: [0, 0, 1.5707963267948966]}
  - {parent: cam_link, child: cam_optical, xyz_m: [0, 0.5, 0], rpy_rad: [-1.5707963267948966, 0, -1.5707963267948966]}
  - {parent: base_link, child: arm, xyz_m: [0, 0, 1], quaternion_xyzw: [0, 0, 0, 1]}
)";

}  // namespace

TEST(StaticFrames, ComposesChainsByHand) {
  const StaticFrames f = load(kRig);
  EXPECT_EQ(f.frames().size(), 3u);
  EXPECT_EQ(f.roots(), std::vector<std::string>{"base_link"});
  // cam_link is yawed 90 deg: its y axis points along -x of base_link, so cam_optical sits at
  // (1, 0, 2) + 0.5 * (-1, 0, 0) = (0.5, 0, 2).
  auto T = f.lookup("base_link", "cam_optical");
  ASSERT_TRUE(T.ok()) << T.error();
  EXPECT_NEAR((T->translation() - Eigen::Vector3d(0.5, 0, 2)).norm(), 0.0, 1e-12);
  // The optical z axis (forward) is cam_link's x axis, which is base_link's +y.
  EXPECT_NEAR((T->linear() * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-12);
  // Optical y (down) is base_link -z.
  EXPECT_NEAR((T->linear() * Eigen::Vector3d::UnitY() + Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-12);
  // Between two branches: arm <- cam_optical.
  auto A = f.lookup("arm", "cam_optical");
  ASSERT_TRUE(A.ok());
  EXPECT_NEAR((A->translation() - Eigen::Vector3d(0.5, 0, 1)).norm(), 0.0, 1e-12);
  EXPECT_FALSE(f.lookup("base_link", "nowhere").ok());
}

TEST(StaticFrames, RejectsBadTrees) {
  EXPECT_NE(errorOf("frames: []").find("at least one"), std::string::npos);
  EXPECT_NE(errorOf("{}").find("'rover_frames.frames': missing"), std::string::npos);
  EXPECT_NE(errorOf("frames: [{parent: a, child: a, xyz_m: [0,0,0], rpy_rad: [0,0,0]}]").find("own parent"),
            std::string::npos);
  EXPECT_NE(errorOf("frames: [{parent: a, child: b, xyz_m: [0,0,0], rpy_rad: [0,0,0]},"
                    " {parent: c, child: b, xyz_m: [0,0,0], rpy_rad: [0,0,0]}]")
                .find("'b' already has parent 'a'"),
            std::string::npos);
  EXPECT_NE(errorOf("frames: [{parent: a, child: b, xyz_m: [0,0,0], rpy_rad: [0,0,0]},"
                    " {parent: b, child: a, xyz_m: [0,0,0], rpy_rad: [0,0,0]}]")
                .find("cycle"),
            std::string::npos);
  EXPECT_NE(errorOf("frames: [{parent: /a, child: b, xyz_m: [0,0,0], rpy_rad: [0,0,0]}]")
                .find("'rover_frames.frames[0].parent'"),
            std::string::npos);
  EXPECT_NE(errorOf("frames: [{parent: a, child: b, xyz_m: [0,0], rpy_rad: [0,0,0]}]")
                .find("'rover_frames.frames[0].xyz_m': must have 3 elements"),
            std::string::npos);
  EXPECT_NE(
      errorOf("frames: [{parent: a, child: b, xyz_m: [0,0,0], quaternion_xyzw: [0,0,0,2]}]").find("unit quaternion"),
      std::string::npos);
  EXPECT_NE(errorOf("frames: [{parent: a, child: b, xyz_m: [0,0,0]}]").find("exactly one of"), std::string::npos);
  EXPECT_NE(errorOf("frames: [{parent: a, child: b, xyz_m: [0,0,0], rpy_rad: [0,0,0], colour: red}]")
                .find("'rover_frames.frames[0].colour'"),
            std::string::npos);
}

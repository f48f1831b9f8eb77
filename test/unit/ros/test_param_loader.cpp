#include <gtest/gtest.h>

#include "planetary_perception/common/static_frames.h"
#include "planetary_perception/ros/param_loader.h"

using namespace planetary_perception;

namespace {

XmlRpc::XmlRpcValue frameEntry(const std::string& parent, const std::string& child) {
  XmlRpc::XmlRpcValue e;
  e["parent"] = parent;
  e["child"] = child;
  XmlRpc::XmlRpcValue xyz;
  xyz[0] = 1;  // an int where a double is expected, as rosparam writes "1"
  xyz[1] = 0.5;
  xyz[2] = -2.25;
  e["xyz_m"] = xyz;
  XmlRpc::XmlRpcValue rpy;
  rpy[0] = 0.0;
  rpy[1] = 0.0;
  rpy[2] = 0.1;
  e["rpy_rad"] = rpy;
  return e;
}

}  // namespace

TEST(ParamLoader, XmlRpcToYamlKeepsTypesAndValues) {
  XmlRpc::XmlRpcValue v;
  v["flag"] = true;
  v["count"] = 7;
  v["ratio"] = 0.1;
  v["name"] = std::string("sift");
  v["list"][0] = 1.0;
  v["list"][1] = 2.5;
  v["nested"]["x"] = 3;
  const YAML::Node y = glue::toYaml(v);
  EXPECT_TRUE(y["flag"].as<bool>());
  EXPECT_EQ(y["count"].as<int>(), 7);
  EXPECT_EQ(y["ratio"].as<double>(), 0.1);  // all digits kept
  EXPECT_EQ(y["name"].as<std::string>(), "sift");
  EXPECT_EQ(y["list"].as<std::vector<double>>(), (std::vector<double>{1.0, 2.5}));
  EXPECT_EQ(y["nested"]["x"].as<int>(), 3);
  // A double with no fraction stays readable as a double but is not silently an integer key.
  XmlRpc::XmlRpcValue whole(2.0);
  EXPECT_EQ(glue::toYaml(whole).as<double>(), 2.0);
}

TEST(ParamLoader, RosParametersReadLikeTheConfigFile) {
  XmlRpc::XmlRpcValue params;
  params["frames"][0] = frameEntry("base_link", "cam");
  ConfigReader r(glue::toYaml(params), "/rover_frames", '/');
  const StaticFrames f = StaticFrames::fromConfig(r);
  r.finish();
  auto T = f.lookup("base_link", "cam");
  ASSERT_TRUE(T.ok());
  EXPECT_NEAR((T->translation() - Eigen::Vector3d(1, 0.5, -2.25)).norm(), 0.0, 1e-12);
}

TEST(ParamLoader, BadParameterIsNamedAsARosParameter) {
  XmlRpc::XmlRpcValue params;
  params["frames"][0] = frameEntry("base_link", "cam");
  params["frames"][0]["xyz_m"][1] = std::string("half");
  ConfigReader r(glue::toYaml(params), "/rover_frames", '/');
  try {
    StaticFrames::fromConfig(r);
    FAIL() << "accepted a string in xyz_m";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("'/rover_frames/frames[0]/xyz_m'"), std::string::npos) << e.what();
  }
}

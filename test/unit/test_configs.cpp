// Every shipped config/*.yaml loads and validates with its node's loader; every deliberately bad
// config in test/config/bad/ is rejected with a message naming what its "# expect:" line says;
// every top-level key of a shipped config is documented in the README.
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>

#include <gtest/gtest.h>

#include "planetary_perception/common/demo_report_config.h"
#include "planetary_perception/common/static_frames.h"
#include "planetary_perception/segmentation/segmentation_config.h"
#include "planetary_perception/tube_localization/tube_localization_config.h"
#include "planetary_perception/world/depot_publisher_config.h"

using namespace planetary_perception;
namespace fs = std::filesystem;

namespace {

// Config file stem -> the loader its node uses. A new config/*.yaml must be added here.
const std::map<std::string, std::function<void(ConfigReader&)>>& loaders() {
  static const std::map<std::string, std::function<void(ConfigReader&)>> m{
      {"rover_frames", [](ConfigReader& r) { StaticFrames::fromConfig(r); }},
      {"demo_report", [](ConfigReader& r) { DemoReportConfig::fromConfig(r); }},
      {"depot_publisher", [](ConfigReader& r) { world::DepotPublisherConfig::fromConfig(r); }},
      {"segmentation", [](ConfigReader& r) { segmentation::SegmentationConfig::fromConfig(r); }},
      {"segmentation_sky", [](ConfigReader& r) { segmentation::SegmentationConfig::fromConfig(r); }},
      {"tube_localization", [](ConfigReader& r) { tube_localization::TubeLocalizationConfig::fromConfig(r); }},
  };
  return m;
}

// Parameters that launch files set rather than the shipped YAML.
const std::map<std::string, std::string> kLaunchParameters{
    {"depot_publisher", "dataset: /launch/sets/this"},
    {"segmentation", "model: /launch/sets/this.onnx"},
    {"segmentation_sky", "model: /launch/sets/this.onnx"},
    {"tube_localization", "{depot_map: /launch/sets/this, segmentation_model: m.onnx}"}};

void loadFile(const fs::path& file, const std::string& loader) {
  ConfigReader r = ConfigReader::fromFile(file.string());
  if (kLaunchParameters.count(loader) && file.parent_path().filename() == "config") {
    YAML::Node node = YAML::LoadFile(file.string());
    for (const auto& kv : YAML::Load(kLaunchParameters.at(loader))) node[kv.first] = kv.second;
    r = ConfigReader(node);
  }
  loaders().at(loader)(r);
  r.finish();
}

std::vector<fs::path> yamlFiles(const fs::path& dir) {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".yaml") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

std::string readText(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

const fs::path kRoot(PP_SOURCE_DIR);

}  // namespace

TEST(ShippedConfigs, EveryFileLoads) {
  const auto files = yamlFiles(kRoot / "config");
  ASSERT_FALSE(files.empty());
  for (const fs::path& f : files) {
    const std::string stem = f.stem().string();
    ASSERT_TRUE(loaders().count(stem)) << f << " has no loader registered in test_configs.cpp";
    EXPECT_NO_THROW(loadFile(f, stem)) << f;
    try {
      loadFile(f, stem);
    } catch (const ConfigError& e) {
      ADD_FAILURE() << e.what();
    }
  }
}

TEST(ShippedConfigs, EveryTopLevelKeyIsInTheReadme) {
  const std::string readme = readText(kRoot / "README.md");
  for (const fs::path& f : yamlFiles(kRoot / "config"))
    for (const auto& kv : YAML::LoadFile(f.string())) {
      const std::string key = kv.first.as<std::string>();
      EXPECT_NE(readme.find("`" + key + "`"), std::string::npos)
          << "parameter '" << key << "' of " << f.filename() << " is not documented in README.md";
    }
}

TEST(BadConfigs, EveryFileIsRejectedNamingTheProblem) {
  const auto files = yamlFiles(kRoot / "test" / "config" / "bad");
  ASSERT_GE(files.size(), 5u);
  for (const fs::path& f : files) {
    // <loader>__<case>.yaml, first line "# expect: <text the error must contain>"
    const std::string stem = f.stem().string();
    const std::string loader = stem.substr(0, stem.find("__"));
    ASSERT_TRUE(loaders().count(loader)) << f << ": no loader '" << loader << "'";
    std::string first_line;
    std::getline(std::ifstream(f) >> std::ws, first_line);
    const std::string tag = "# expect: ";
    ASSERT_EQ(first_line.rfind(tag, 0), 0u) << f << " must start with '" << tag << "...'";
    const std::string expected = first_line.substr(tag.size());
    try {
      loadFile(f, loader);
      ADD_FAILURE() << f << " was accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos)
          << f << ": error '" << e.what() << "' does not contain '" << expected << "'";
    }
  }
}

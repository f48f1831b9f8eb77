// The module libraries must stay ROS-free: no file of include/planetary_perception/<module>/ or
// src/<module>/ includes a ROS header, and no module library links a ROS library.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include <gtest/gtest.h>

namespace fs = std::filesystem;

namespace {

std::vector<std::string> split(const std::string& csv) {
  std::vector<std::string> out;
  std::stringstream s(csv);
  for (std::string item; std::getline(s, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

// Headers of ROS packages (all of Debian's ROS lives in /usr/include, beside OpenCV and Eigen, so
// include paths alone cannot keep them out), our own glue and our generated messages.
bool isRosHeader(const std::string& header) {
  static const std::regex ros(
      R"(^(ros|rosbag|rosconsole|roslib|tf|tf2|tf2_ros|tf2_eigen|tf2_geometry_msgs|tf2_sensor_msgs|)"
      R"(std_msgs|std_srvs|geometry_msgs|sensor_msgs|nav_msgs|visualization_msgs|diagnostic_msgs|)"
      R"(actionlib|actionlib_msgs|cv_bridge|image_transport|image_geometry|camera_info_manager|)"
      R"(message_filters|pcl_ros|pcl_conversions|diagnostic_updater|nodelet|pluginlib|xmlrpcpp|)"
      R"(dynamic_reconfigure)/.*|^XmlRpc.*|^planetary_perception/ros/.*|^planetary_perception/[A-Z]\w*\.h$)");
  return std::regex_match(header, ros);
}

// The ROS includes of one source text, as "line N: <header>".
std::vector<std::string> rosIncludes(const std::string& text) {
  static const std::regex include(R"(^\s*#\s*include\s*[<"]([^>"]+)[>"])");
  std::vector<std::string> found;
  std::stringstream s(text);
  int n = 0;
  for (std::string line; std::getline(s, line);) {
    ++n;
    std::smatch m;
    if (std::regex_search(line, m, include) && isRosHeader(m[1]))
      found.push_back("line " + std::to_string(n) + ": " + m[1].str());
  }
  return found;
}

bool isRosLibrary(const std::string& soname) {
  static const std::regex ros(
      R"(^lib(roscpp|rosconsole|rostime|roslib|rosbag|cpp_common|xmlrpcpp|tf2|tf2_ros|cv_bridge|)"
      R"(image_transport|message_filters|pcl_ros|actionlib|diagnostic_updater|class_loader|nodelet)[._].*)");
  return std::regex_match(soname, ros);
}

std::vector<std::string> neededLibraries(const std::string& library) {
  std::vector<std::string> needed;
  FILE* p = popen(("readelf -d '" + library + "' 2>&1").c_str(), "r");
  if (!p) return needed;
  char buf[4096];
  static const std::regex line(R"(\(NEEDED\).*\[(.+)\])");
  while (std::fgets(buf, sizeof buf, p)) {
    std::cmatch m;
    if (std::regex_search(buf, m, line)) needed.push_back(m[1]);
  }
  pclose(p);
  return needed;
}

}  // namespace

TEST(RosFree, DetectorCatchesRosIncludes) {
  // The checker must be able to fail.
  EXPECT_EQ(rosIncludes("#include <ros/ros.h>\n#include <opencv2/core.hpp>\n").size(), 1u);
  EXPECT_EQ(rosIncludes("  #  include \"sensor_msgs/Image.h\"\n").size(), 1u);
  EXPECT_EQ(rosIncludes("#include <planetary_perception/TubePose.h>\n").size(), 1u);
  EXPECT_EQ(rosIncludes("#include \"planetary_perception/ros/conversions.h\"\n").size(), 1u);
  EXPECT_EQ(rosIncludes("#include <tf2/LinearMath/Transform.h>\n").size(), 1u);
  EXPECT_TRUE(rosIncludes("#include <Eigen/Core>\n#include \"planetary_perception/common/se3.h\"\n"
                          "#include <pcl/point_types.h>\n#include <octomap/octomap.h>\n#include <rosette.h>\n")
                  .empty());
  EXPECT_TRUE(isRosLibrary("libroscpp.so.1d"));
  EXPECT_TRUE(isRosLibrary("libtf2_ros.so.0d"));
  EXPECT_FALSE(isRosLibrary("libopencv_core.so.406"));
}

TEST(RosFree, ModuleSourcesIncludeNoRosHeader) {
  const fs::path root(PP_SOURCE_DIR);
  const auto modules = split(PP_MODULES);
  ASSERT_FALSE(modules.empty());
  int files = 0;
  for (const std::string& module : modules)
    for (const fs::path& dir : {root / "include" / "planetary_perception" / module, root / "src" / module}) {
      ASSERT_TRUE(fs::is_directory(dir)) << dir;
      for (const auto& e : fs::recursive_directory_iterator(dir)) {
        if (!e.is_regular_file()) continue;
        std::ifstream in(e.path());
        std::stringstream text;
        text << in.rdbuf();
        for (const std::string& hit : rosIncludes(text.str())) ADD_FAILURE() << e.path() << " " << hit;
        ++files;
      }
    }
  EXPECT_GT(files, 0);
}

TEST(RosFree, ModuleLibrariesLinkNoRosLibrary) {
  const auto libraries = split(PP_MODULE_LIBS);
  ASSERT_EQ(libraries.size(), split(PP_MODULES).size());
  for (const std::string& lib : libraries) {
    const auto needed = neededLibraries(lib);
    EXPECT_FALSE(needed.empty()) << "readelf found no NEEDED entries in " << lib;
    for (const std::string& so : needed) EXPECT_FALSE(isRosLibrary(so)) << lib << " links " << so;
  }
}

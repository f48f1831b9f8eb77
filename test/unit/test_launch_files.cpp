// Every launch file parses as roslaunch reads it and starts existing executables; pipeline.launch
// places nodes on the machines its arguments name; replay.launch and record.launch play and record
// what users need (test/launch/check_launch_files.py says what is checked).
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

TEST(LaunchFiles, ParseWithTheirArgumentsAndPlaceNodesOnMachines) {
  const std::string root = PP_SOURCE_DIR;
  FILE* p =
      popen(("/usr/bin/python3 '" + root + "/test/launch/check_launch_files.py' '" + root + "' 2>&1").c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string output;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) output += buf;
  EXPECT_EQ(pclose(p), 0) << output;
  EXPECT_NE(output.find(", 0 problems"), std::string::npos) << output;
}

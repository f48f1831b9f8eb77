// debian-packages.txt pulls in every Debian package the build used (headers read, libraries
// loaded), so that `make deps` on a fresh machine installs all of it.
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

TEST(PackageList, PullsInEverythingTheBuildUses) {
  const std::string cmd = std::string("/usr/bin/python3 '") + PP_SOURCE_DIR + "/scripts/check_package_list.py' '" +
                          PP_BUILD_DIR + "' '" + PP_SOURCE_DIR + "/debian-packages.txt' " + PP_BINARIES + " 2>&1";
  std::string output;
  FILE* p = popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) output += buf;
  EXPECT_EQ(pclose(p), 0) << output;
  EXPECT_NE(output.find("system files used"), std::string::npos) << output;
}

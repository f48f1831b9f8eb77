// The package stays catkin_lint clean (strict) and formatted with .clang-format, and its rostests
// configure in any checkout.
#include <cstdio>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

namespace {

struct CommandRun {
  int status;
  std::string output;
};

CommandRun run(const std::string& command) {
  CommandRun r{-1, ""};
  FILE* p = popen((command + " 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) r.output += buf;
  r.status = pclose(p);
  return r;
}

const std::string kRoot = PP_SOURCE_DIR;

}  // namespace

TEST(Lint, CatkinLintStrictIsClean) {
  // catkin_lint needs the package folder to carry the package's name, as .ws/src/ does.
  const CommandRun r = run("catkin_lint --strict -W2 '" + kRoot + "'");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("found 0 problems"), std::string::npos) << r.output;
}

TEST(Lint, SourcesAreClangFormatted) {
  const CommandRun r = run("cd '" + kRoot +
                           "' && find include src nodes test tools bench \\( -name '*.h' -o -name '*.cpp' \\)"
                           " -print0 | xargs -0 clang-format --dry-run --Werror");
  EXPECT_EQ(r.status, 0) << "run 'make format':\n" << r.output.substr(0, 4000);
}

TEST(Lint, RostestArgumentsCarryNoPathButTheTestDataFolder) {
  // add_rostest puts its launch arguments into target and folder names: two full paths there went
  // past the 255 bytes a file name may have in a checkout under /check/work/main, and CMake failed.
  std::ifstream in(kRoot + "/CMakeLists.txt");
  ASSERT_TRUE(in) << kRoot << "/CMakeLists.txt";
  std::stringstream text;
  text << in.rdbuf();
  const std::string cmake = text.str();
  const std::regex call(R"(add_rostest\(([^)]*)\))"), arg(R"((\w+):=(\S+))");
  int calls = 0;
  for (std::sregex_iterator c(cmake.begin(), cmake.end(), call), end; c != end; ++c, ++calls) {
    const std::string body = (*c)[1];
    for (std::sregex_iterator a(body.begin(), body.end(), arg); a != end; ++a) {
      const std::string value = (*a)[2];
      if (value.find('/') != std::string::npos || value.find("${") != std::string::npos) {
        EXPECT_EQ((*a).str(), "test_data:=${PP_TEST_DATA}") << "in add_rostest(" << body << ")";
      }
    }
  }
  EXPECT_GE(calls, 10) << "add_rostest calls found in CMakeLists.txt";
}

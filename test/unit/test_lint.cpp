// The package stays catkin_lint clean (strict) and formatted with .clang-format.
#include <cstdio>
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

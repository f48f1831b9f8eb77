#include <gtest/gtest.h>

#include "planetary_perception/common/cli.h"

namespace pp = planetary_perception;

namespace {
int parse(pp::CommandLine& cli, std::vector<std::string> args) {
  args.insert(args.begin(), "tool");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  return cli.parse(static_cast<int>(argv.size()), argv.data());
}
}  // namespace

TEST(CommandLine, ListsAreCommaSeparated) {
  pp::CommandLine cli("tool", "A test.");
  std::vector<std::string> files;
  cli.option("merge", files, "files");
  EXPECT_EQ(parse(cli, {"--merge", "a.csv,b.csv"}), -1);
  EXPECT_EQ(files, (std::vector<std::string>{"a.csv", "b.csv"}));
}

TEST(CommandLine, AnArgumentAToolDoesNotTakeIsRefusedNotDropped) {
  pp::CommandLine cli("tool", "A test.");
  std::vector<std::string> files;
  cli.option("merge", files, "files");
  testing::internal::CaptureStderr();
  EXPECT_EQ(parse(cli, {"--merge", "a.csv", "b.csv"}), 2);
  EXPECT_NE(testing::internal::GetCapturedStderr().find("unexpected argument 'b.csv'"), std::string::npos);

  pp::CommandLine takes("tool", "A test.", "FILE...");
  EXPECT_EQ(parse(takes, {"x", "y"}), -1);
  EXPECT_EQ(takes.positional(), (std::vector<std::string>{"x", "y"}));
}

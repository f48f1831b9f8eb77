// Runs a node binary as a child process against the test's master, to check how it fails on bad
// input (exit code and what it printed). Never waits longer than 30 s.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace planetary_perception::testing {

struct NodeRun {
  int exit_code = -1;
  std::string output;  ///< stdout and stderr
};

inline NodeRun runNodeBinary(const std::string& binary, const std::string& args) {
  NodeRun run;
  FILE* p = popen(("timeout 30 " + binary + " " + args + " 2>&1").c_str(), "r");
  if (!p) return run;
  char buf[1024];
  while (std::fgets(buf, sizeof buf, p)) run.output += buf;
  const int status = pclose(p);
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return run;
}

}  // namespace planetary_perception::testing

// A small command-line parser for the tools: --name value options and flags, --help text built
// from the declarations, and errors that name the option (exit code 2, as for misuse).
//
//   CommandLine cli("world_capture_grid", "Renders the capture grid of the tube-localization paper.");
//   std::string out;  double scale = 0.5;
//   cli.option("out", out, "output folder", true);
//   cli.option("scale", scale, "resolution scale");
//   if (int rc = cli.parse(argc, argv); rc >= 0) return rc;   // --help (0) or an error (2)
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace planetary_perception {

class CommandLine {
 public:
  CommandLine(std::string program, std::string description, std::string positional_usage = "");

  void option(const std::string& name, std::string& value, const std::string& help, bool required = false);
  void option(const std::string& name, double& value, const std::string& help, bool required = false);
  void option(const std::string& name, int& value, const std::string& help, bool required = false);
  /// A comma-separated list ("1,2,5" or "dense,sparse").
  void option(const std::string& name, std::vector<std::string>& value, const std::string& help);
  void option(const std::string& name, std::vector<double>& value, const std::string& help);
  void flag(const std::string& name, bool& value, const std::string& help);

  /// -1 to go on; 0 after printing --help; 2 after printing an error and the usage.
  int parse(int argc, char** argv);
  const std::vector<std::string>& positional() const { return positional_; }
  /// After parse: whether --name was on the command line (a value that overrides a config file).
  bool given(const std::string& name) const;
  /// Prints "<program>: what" on stderr and returns code, for a tool's error exits.
  int fail(const std::string& what, int code) const;
  std::string usage() const;

 private:
  struct Option {
    std::string name, help, default_text;
    bool required, is_flag;
    std::function<bool(const std::string&)> set;  // false: not a valid value
    bool seen = false;
  };
  void add(Option o) { options_.push_back(std::move(o)); }

  std::string program_, description_, positional_usage_;
  std::vector<Option> options_;
  std::vector<std::string> positional_;
};

}  // namespace planetary_perception

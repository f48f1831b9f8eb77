// Configuration reading that rejects what it does not understand. A ConfigReader walks a YAML
// map (a config/*.yaml file, or a node's private ROS parameters converted to YAML); every read
// marks its key as used, a check rejects a bad value naming the full key, and finish() rejects
// every key nobody read (a typo must not silently leave a default in place).
//
//   ConfigReader r = ConfigReader::fromFile("config/x.yaml");
//   r.read("ratio", cfg.ratio, inRange(0.0, 1.0));   // optional: keeps the default if absent
//   r.require("model_path", cfg.model_path);          // mandatory
//   r.finish();                                       // throws on unknown keys
//
// Errors are thrown as ConfigError: configuration is read once at start-up, where the right
// reaction to a bad value is to stop with a message, not to carry on.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "planetary_perception/common/result.h"

namespace planetary_perception {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A check returns empty when a value is fine, else what is wrong ("must be positive").
template <typename T>
using Check = std::function<std::optional<std::string>(const T&)>;

class ConfigReader {
 public:
  /// node must be a map (or null, meaning empty); path prefixes the keys in messages, joined by
  /// separator ('.' for files, '/' for ROS parameters).
  explicit ConfigReader(const YAML::Node& node, const std::string& path = "", char separator = '.');
  /// Throws ConfigError naming the file when it is missing or not valid YAML.
  static ConfigReader fromFile(const std::string& file);

  bool has(const std::string& key) const;

  /// Reads key into value if present (value keeps its default otherwise).
  template <typename T>
  void read(const std::string& key, T& value, const Check<T>& check = {});
  /// Like read(), but a missing key is an error.
  template <typename T>
  void require(const std::string& key, T& value, const Check<T>& check = {});

  /// A nested map. Missing means empty, unless required.
  ConfigReader child(const std::string& key, bool required = false);
  /// A list of maps (e.g. frames: [{parent: a, child: b}, ...]).
  std::vector<ConfigReader> list(const std::string& key, bool required = false);

  /// Throws ConfigError listing every key of this map and of its children nobody read.
  void finish() const;

  /// The full name of a key, e.g. "tube_localization.ransac.iterations".
  std::string keyPath(const std::string& key) const;
  /// Throws ConfigError naming a key (for cross-field checks after reading).
  [[noreturn]] void fail(const std::string& key, const std::string& what) const;

 private:
  struct State;
  explicit ConfigReader(std::shared_ptr<State> state);
  YAML::Node take(const std::string& key, bool required);
  template <typename T>
  void convert(const std::string& key, const YAML::Node& node, T& value, const Check<T>& check) const;

  std::shared_ptr<State> state_;
};

// ---- checks ------------------------------------------------------------------------------------

template <typename T>
Check<T> positive() {
  return [](const T& v) -> std::optional<std::string> {
    if (!(v > T(0))) return std::string("must be positive");
    return std::nullopt;
  };
}

template <typename T>
Check<T> nonNegative() {
  return [](const T& v) -> std::optional<std::string> {
    if (!(v >= T(0))) return std::string("must be zero or positive");
    return std::nullopt;
  };
}

/// Closed interval [lo, hi].
template <typename T>
Check<T> inRange(T lo, T hi) {
  return [lo, hi](const T& v) -> std::optional<std::string> {
    if (!(v >= lo && v <= hi)) {
      std::ostringstream s;
      s << "must be in [" << lo << ", " << hi << "]";
      return s.str();
    }
    return std::nullopt;
  };
}

Check<std::string> oneOf(const std::vector<std::string>& allowed);
Check<std::string> nonEmpty();
/// A ROS frame id: non-empty, no leading '/', no spaces.
Check<std::string> frameId();
/// Every element finite, and exactly n of them (n = 0: any number).
Check<std::vector<double>> finiteVector(std::size_t n = 0);

/// A dataset index read as a Result: parse(reader) (returning Result<T>, or throwing ConfigError
/// for a bad field), then finish(); a missing or malformed file or a bad field is a failure whose
/// message names the file.
template <typename T, typename Parse>
Result<T> readIndexFile(const std::string& file, Parse&& parse) {
  std::optional<ConfigReader> reader;
  try {
    reader.emplace(ConfigReader::fromFile(file));  // its errors name the file already
  } catch (const ConfigError& e) {
    return Result<T>::failure(e.what());
  }
  try {
    Result<T> r = parse(*reader);
    if (r) reader->finish();
    return r;
  } catch (const ConfigError& e) {
    return Result<T>::failure(file + ": " + e.what());
  }
}

}  // namespace planetary_perception

#include "planetary_perception/common/config_impl.h"

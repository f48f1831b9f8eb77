#include "planetary_perception/common/config.h"

#include <algorithm>
#include <cmath>
#include <fstream>

namespace planetary_perception {

struct ConfigReader::State {
  YAML::Node node;
  std::string path;
  char separator = '.';
  std::set<std::string> used;
  std::vector<std::shared_ptr<State>> children;
};

ConfigReader::ConfigReader(std::shared_ptr<State> state) : state_(std::move(state)) {}

ConfigReader::ConfigReader(const YAML::Node& node, const std::string& path, char separator)
    : state_(std::make_shared<State>()) {
  state_->path = path;
  state_->separator = separator;
  if (node && !node.IsNull() && !node.IsMap())
    throw ConfigError((path.empty() ? std::string("configuration") : "config key '" + path + "'") +
                      ": expected a map of keys");
  state_->node = node && node.IsMap() ? node : YAML::Node(YAML::NodeType::Map);
}

ConfigReader ConfigReader::fromFile(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw ConfigError(file + ": cannot open config file");
  try {
    return ConfigReader(YAML::LoadFile(file), "");
  } catch (const YAML::Exception& e) {
    throw ConfigError(file + ": not valid YAML (" + e.msg + " at line " + std::to_string(e.mark.line + 1) + ")");
  } catch (const ConfigError& e) {
    throw ConfigError(file + ": " + e.what());
  }
}

std::string ConfigReader::keyPath(const std::string& key) const {
  return state_->path.empty() ? key : state_->path + state_->separator + key;
}

void ConfigReader::fail(const std::string& key, const std::string& what) const {
  throw ConfigError("config key '" + keyPath(key) + "': " + what);
}

// Const access throughout: yaml-cpp's non-const operator[] may insert the key it looks up.
bool ConfigReader::has(const std::string& key) const {
  const YAML::Node& node = state_->node;
  return static_cast<bool>(node[key]);
}

YAML::Node ConfigReader::take(const std::string& key, bool required) {
  const YAML::Node& map = state_->node;
  YAML::Node node = map[key];
  if (!node) {
    if (required) fail(key, "missing (required)");
    return node;
  }
  state_->used.insert(key);
  return node;
}

ConfigReader ConfigReader::child(const std::string& key, bool required) {
  YAML::Node node = take(key, required);
  if (node && !node.IsMap() && !node.IsNull()) fail(key, "expected a map of keys");
  auto child = std::make_shared<State>();
  child->path = keyPath(key);
  child->separator = state_->separator;
  child->node = node && node.IsMap() ? node : YAML::Node(YAML::NodeType::Map);
  state_->children.push_back(child);
  return ConfigReader(child);
}

std::vector<ConfigReader> ConfigReader::list(const std::string& key, bool required) {
  YAML::Node node = take(key, required);
  std::vector<ConfigReader> out;
  if (!node || node.IsNull()) return out;
  if (!node.IsSequence()) fail(key, "expected a list");
  for (std::size_t i = 0; i < node.size(); ++i) {
    const std::string path = keyPath(key) + "[" + std::to_string(i) + "]";
    if (!node[i].IsMap()) throw ConfigError("config key '" + path + "': expected a map of keys");
    auto child = std::make_shared<State>();
    child->path = path;
    child->separator = state_->separator;
    child->node = node[i];
    state_->children.push_back(child);
    out.emplace_back(ConfigReader(child));
  }
  return out;
}

void ConfigReader::finish() const {
  std::vector<std::string> unknown;
  std::vector<const State*> todo{state_.get()};
  while (!todo.empty()) {
    const State* s = todo.back();
    todo.pop_back();
    for (const auto& kv : s->node) {
      const std::string key = kv.first.as<std::string>();
      if (!s->used.count(key)) unknown.push_back(s->path.empty() ? key : s->path + s->separator + key);
    }
    for (const auto& c : s->children) todo.push_back(c.get());
  }
  if (unknown.empty()) return;
  std::sort(unknown.begin(), unknown.end());
  std::string msg = "unknown config key";
  msg += unknown.size() > 1 ? "s " : " ";
  for (std::size_t i = 0; i < unknown.size(); ++i) msg += (i ? ", '" : "'") + unknown[i] + "'";
  throw ConfigError(msg + " (misspelt, or not a known parameter)");
}

Check<std::string> oneOf(const std::vector<std::string>& allowed) {
  return [allowed](const std::string& v) -> std::optional<std::string> {
    if (std::find(allowed.begin(), allowed.end(), v) != allowed.end()) return std::nullopt;
    std::string s = "must be one of";
    for (const auto& a : allowed) s += " '" + a + "'";
    return s;
  };
}

Check<std::string> nonEmpty() {
  return [](const std::string& v) -> std::optional<std::string> {
    if (v.empty()) return std::string("must not be empty");
    return std::nullopt;
  };
}

Check<std::string> frameId() {
  return [](const std::string& v) -> std::optional<std::string> {
    if (v.empty()) return std::string("must not be empty");
    if (v.front() == '/') return std::string("must not start with '/' (tf2 frame ids have no leading slash)");
    if (v.find_first_of(" \t\n") != std::string::npos) return std::string("must not contain spaces");
    return std::nullopt;
  };
}

Check<std::vector<double>> finiteVector(std::size_t n) {
  return [n](const std::vector<double>& v) -> std::optional<std::string> {
    if (n && v.size() != n) return "must have " + std::to_string(n) + " elements, got " + std::to_string(v.size());
    for (double x : v)
      if (!std::isfinite(x)) return std::string("must contain only finite numbers");
    return std::nullopt;
  };
}

}  // namespace planetary_perception

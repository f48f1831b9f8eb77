// Template part of config.h.
#pragma once

#include <cmath>
#include <sstream>
#include <type_traits>

namespace planetary_perception {

namespace config_detail {

template <typename T>
struct IsVector : std::false_type {};
template <typename T>
struct IsVector<std::vector<T>> : std::true_type {};

template <typename T>
const char* typeName() {
  if constexpr (std::is_same_v<T, bool>)
    return "true or false";
  else if constexpr (std::is_integral_v<T>)
    return "an integer";
  else if constexpr (std::is_floating_point_v<T>)
    return "a number";
  else if constexpr (std::is_same_v<T, std::string>)
    return "a string";
  else if constexpr (IsVector<T>::value)
    return "a list";
  else
    return "a value";
}

}  // namespace config_detail

template <typename T>
void ConfigReader::convert(const std::string& key, const YAML::Node& node, T& value, const Check<T>& check) const {
  T parsed{};
  bool ok = true;
  try {
    if constexpr (config_detail::IsVector<T>::value) {
      if (!node.IsSequence())
        ok = false;
      else
        parsed = node.as<T>();
    } else {
      if (!node.IsScalar())
        ok = false;
      else
        parsed = node.as<T>();
    }
  } catch (const YAML::Exception&) {
    ok = false;
  }
  if (ok) {
    if constexpr (std::is_floating_point_v<T>) ok = std::isfinite(parsed);
  }
  if (!ok) {
    std::ostringstream s;
    s << "expected " << config_detail::typeName<T>();
    if (node.IsScalar()) s << ", got '" << node.Scalar() << "'";
    fail(key, s.str());
  }
  if (check) {
    if (auto problem = check(parsed)) fail(key, *problem);
  }
  value = std::move(parsed);
}

template <typename T>
void ConfigReader::read(const std::string& key, T& value, const Check<T>& check) {
  YAML::Node node = take(key, false);
  if (node) convert(key, node, value, check);
}

template <typename T>
void ConfigReader::require(const std::string& key, T& value, const Check<T>& check) {
  convert(key, take(key, true), value, check);
}

}  // namespace planetary_perception

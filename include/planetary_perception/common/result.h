// Result<T>: a value or a message a person can act on, for expected failures
// (too few matches, no convergence, a missing file). Programmer errors still throw.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>

namespace planetary_perception {

template <typename T>
class Result {
 public:
  static Result success(T value) { return Result(std::move(value), {}); }
  static Result failure(std::string error) { return Result(std::nullopt, std::move(error)); }

  bool ok() const { return value_.has_value(); }
  explicit operator bool() const { return ok(); }

  /// The value; throws std::logic_error when called on a failure (a programmer error).
  const T& value() const {
    if (!value_) throw std::logic_error("Result::value() on a failure: " + error_);
    return *value_;
  }
  T& value() {
    if (!value_) throw std::logic_error("Result::value() on a failure: " + error_);
    return *value_;
  }
  const T& operator*() const { return value(); }
  const T* operator->() const { return &value(); }

  /// Empty on success.
  const std::string& error() const { return error_; }

 private:
  Result(std::optional<T> value, std::string error) : value_(std::move(value)), error_(std::move(error)) {}
  std::optional<T> value_;
  std::string error_;
};

/// The outcome of an action that has no value: ok() or an error a person can act on.
using Status = Result<std::monostate>;
inline Status okStatus() { return Status::success(std::monostate{}); }

}  // namespace planetary_perception

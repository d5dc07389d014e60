#pragma once

// Error values for expected failures (bad input, degenerate geometry, a hull
// that cannot be built). Broken internal invariants are bugs and throw
// std::logic_error instead; see docs/architecture.md "Errors".

#include <stdexcept>
#include <string>
#include <utility>
#include <variant>

namespace sightline::core {

/// Why an operation failed. Stable: tools map these to messages and exit codes.
enum class ErrorCode {
  kInvalidArgument,  ///< A parameter or option is out of its documented range.
  kNonFinite,        ///< An input coordinate is NaN or infinite.
  kDegenerateInput,  ///< Too few points, all coplanar, points at the viewpoint, ...
  kHullFailure,      ///< qhull reported an error (its message is kept).
  kParse,            ///< Text (JSON, numbers) could not be parsed.
  kIo,               ///< A file could not be read or written (io module only).
  kLimitExceeded,    ///< A size limit (points, voxels, file size) was exceeded.
  kTransport,        ///< The middleware (DDS, api module only) reported an error.
  kNotFound,         ///< A named thing (agent, frontier, route) does not exist.
};

/// Short stable name of an error code, e.g. "degenerate_input".
const char* to_string(ErrorCode code);

/// An expected failure: a code and a message that names the problem.
struct Error {
  ErrorCode code;
  std::string message;
};

/// Either a value or an error `E` (core's Error by default; a module with its
/// own failure codes, e.g. storage, supplies its own struct with a `message`).
/// Accessing the wrong alternative is a bug and throws std::logic_error.
template <typename T, typename E = Error>
class [[nodiscard]] Result {
 public:
  Result(T value) : data_(std::move(value)) {}  // NOLINT(google-explicit-constructor)
  Result(E error) : data_(std::move(error)) {}  // NOLINT(google-explicit-constructor)

  bool ok() const { return std::holds_alternative<T>(data_); }
  explicit operator bool() const { return ok(); }

  T& value() & {
    check_value();
    return std::get<T>(data_);
  }
  const T& value() const& {
    check_value();
    return std::get<T>(data_);
  }
  T&& value() && {
    check_value();
    return std::get<T>(std::move(data_));
  }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

  const E& error() const {
    if (ok()) throw std::logic_error("Result::error() called on a value");
    return std::get<E>(data_);
  }

 private:
  void check_value() const {
    if (!ok()) {
      throw std::logic_error("Result::value() called on an error: " + std::get<E>(data_).message);
    }
  }
  std::variant<T, E> data_;
};

/// Result of an operation that yields nothing on success.
struct Ok {};
using Status = Result<Ok>;

inline Error make_error(ErrorCode code, std::string message) {
  return Error{code, std::move(message)};
}

}  // namespace sightline::core

// Errors as values for paths that can fail at run time (files, configs,
// frames). g++ 12 has no std::expected, so this is the small subset we use.
#pragma once

#include <string>
#include <utility>
#include <variant>

namespace sparseface {

enum class ErrorCode {
  kIo,         // open/read/write failed
  kTruncated,  // fewer bytes than the format says
  kCorrupt,    // checksum or hash mismatch, impossible field
  kVersion,    // format version this build does not read
  kInvalidArgument,
  kOutOfRange,
};

const char* to_string(ErrorCode code);

struct Error {
  ErrorCode code;
  std::string message;
};

template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : state_(std::move(value)) {}      // NOLINT: implicit by design
  Result(Error error) : state_(std::move(error)) {}  // NOLINT: implicit by design

  bool ok() const { return std::holds_alternative<T>(state_); }
  explicit operator bool() const { return ok(); }
  const T& value() const& { return std::get<T>(state_); }
  T& value() & { return std::get<T>(state_); }
  T&& value() && { return std::get<T>(std::move(state_)); }
  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }
  const Error& error() const { return std::get<Error>(state_); }

 private:
  std::variant<T, Error> state_;
};

struct Ok {};
using Status = Result<Ok>;
inline Status ok_status() { return Ok{}; }

}  // namespace sparseface

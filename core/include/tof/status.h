#pragma once
// Status and StatusOr: how every fallible core function reports failure.
// No exceptions cross the core API; a failed call returns a Status whose
// message names the offending input and why it is wrong.

#include <cassert>
#include <string>
#include <utility>
#include <variant>

namespace tof {

enum class StatusCode {
  kOk = 0,
  kInvalidArgument,     // the caller passed something malformed
  kFailedPrecondition,  // e.g. a refinement needs a calibration that is absent
  kOutOfRange,          // a value outside what the model allows
  kInternal,            // a numerical failure that should not happen
  kCancelled,           // stopped on request (tof/cancellation.h)
};

const char* StatusCodeName(StatusCode code);

class [[nodiscard]] Status final {
 public:
  Status() = default;
  Status(StatusCode code, std::string message)
      : code_(code), message_(std::move(message)) {}

  static Status Ok() { return Status(); }
  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }
  // "INVALID_ARGUMENT: <message>", or "OK".
  std::string ToString() const;

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

inline Status InvalidArgument(std::string message) {
  return Status(StatusCode::kInvalidArgument, std::move(message));
}
inline Status FailedPrecondition(std::string message) {
  return Status(StatusCode::kFailedPrecondition, std::move(message));
}
inline Status OutOfRange(std::string message) {
  return Status(StatusCode::kOutOfRange, std::move(message));
}
inline Status Internal(std::string message) {
  return Status(StatusCode::kInternal, std::move(message));
}
inline Status Cancelled(std::string message) {
  return Status(StatusCode::kCancelled, std::move(message));
}

// Either a value or a non-OK Status. Accessing value() of an error is a
// programming bug (asserted in debug builds).
template <typename T>
class [[nodiscard]] StatusOr final {
 public:
  StatusOr(T value)
      : storage_(std::move(value)) {}  // NOLINT: implicit by design
  StatusOr(Status status) : storage_(std::move(status)) {  // NOLINT
    assert(!std::get<Status>(storage_).ok());
  }

  bool ok() const { return std::holds_alternative<T>(storage_); }
  Status status() const {
    return ok() ? Status::Ok() : std::get<Status>(storage_);
  }
  T& value() & { return std::get<T>(storage_); }
  const T& value() const& { return std::get<T>(storage_); }
  T&& value() && { return std::get<T>(std::move(storage_)); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T&& operator*() && { return std::move(*this).value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }

 private:
  std::variant<Status, T> storage_;
};

}  // namespace tof

// Returns early from the enclosing function if `expr` yields a non-OK Status.
#define TOF_RETURN_IF_ERROR(expr)              \
  do {                                         \
    ::tof::Status tof_status_ = (expr);        \
    if (!tof_status_.ok()) return tof_status_; \
  } while (0)

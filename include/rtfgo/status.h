// The data/request error tier of rtfgo: a Status (or Result<T>) returned for
// bad input. Programmer invariants use assert() instead. Nothing in the
// library throws across its API or calls exit/abort.
#pragma once

#include <optional>
#include <string>
#include <utility>

namespace rtfgo {

enum class StatusCode {
  kOk = 0,
  kInvalidArgument,    // NaN/Inf, sigma <= 0, malformed sample
  kOutOfOrder,         // time going backwards / duplicate stamp
  kOutOfRange,         // gap too long, batch too large, time outside a window
  kNotFound,           // unknown session / no data
  kFailedPrecondition, // not initialized yet, wrong state
  kParseError,         // malformed file / text
  kIoError,            // file cannot be opened / written
  kInternal,           // solver failure and the like (reported, never thrown)
};

const char* toString(StatusCode code);

class Status {
 public:
  Status() = default;  // OK
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}
  static Status Ok() { return Status(); }

  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }
  // "<code>: <message>" for logs.
  std::string toString() const;

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

// A value or an error Status (a minimal std::expected). Reading value() of an
// error is defined: a value-initialized T (ok() stays false, status() says
// why), so a caller that forgot to check gets a default, never the storage of
// an empty optional. Built from an OK Status (no value) it is a kInternal error.
template <class T>
class Result {
 public:
  Result(T value) : value_(std::move(value)) {}             // NOLINT: implicit by design
  Result(Status status)                                     // NOLINT: implicit by design
      : status_(status.ok() ? Status(StatusCode::kInternal, "Result built from an OK status without a value")
                            : std::move(status)) {}
  bool ok() const { return status_.ok(); }
  const Status& status() const { return status_; }
  T& value() & { return holder(); }
  const T& value() const& {
    static const T kFallback{};
    return value_ ? *value_ : kFallback;
  }
  T&& value() && { return std::move(holder()); }
  T* operator->() { return &holder(); }
  const T* operator->() const { return &value(); }

 private:
  T& holder() {
    if (!value_) value_.emplace();
    return *value_;
  }
  std::optional<T> value_;
  Status status_;
};

}  // namespace rtfgo

// Transport-independent value types of the rtfgo service: errors (with the
// HTTP status each maps to), ingest batches and acknowledgements, estimates
// with latency metadata. HTTP and DDS adapters translate these; neither the
// service nor the estimator knows about JSON or DDS.
//
// Clock domains: measurement times (t_ns, measurement_t_ns) are GPS ns
// (rtfgo/time.h); service times are server clocks: *_mono_ns = steady clock
// (CLOCK_MONOTONIC, for durations), *_utc_ns = system clock (UNIX ns, UTC).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "gnss/nav_data.h"
#include "gnss/rinex_obs.h"
#include "rtfgo/types.h"

namespace rtfgo::server {

enum class ErrorKind {
  kBadRequest,       // 400 malformed (not JSON, wrong type, missing field)
  kUnauthorized,     // 401 missing/wrong bearer token
  kNotFound,         // 404 unknown session / route
  kMethodNotAllowed, // 405 a route that does not take this method (Allow lists the ones it takes)
  kLengthRequired,   // 411 a body without Content-Length or chunked encoding
  kUnsupportedMediaType,  // 415 a JSON route given a body that is not declared JSON
  kConflict,         // 409 session exists, sequence-number conflict, session finished
  kPayloadTooLarge,  // 413 body or batch too large
  kInvalidValue,     // 422 NaN, time going backwards, sigma <= 0, out-of-range option
  kTooManyRequests,  // 429 this session's queue is full
  kUnavailable,      // 503 server-wide overload, capacity, shutting down
  kInternal,         // 500 a bug (never for bad input)
};
constexpr std::size_t kErrorKindCount = static_cast<std::size_t>(ErrorKind::kInternal) + 1;
int httpStatus(ErrorKind kind);
const char* errorCode(ErrorKind kind);  // "bad_request", "not_found", ...

struct ServiceError {
  ErrorKind kind = ErrorKind::kInternal;
  std::string message;
  std::string field;  // offending field path ("imu[3].f_b"), "" if none
};

// A value or a ServiceError. value() of an error is a value-initialized T
// (as rtfgo::Result): a misuse reads a default, never an empty optional.
template <class T>
class Outcome {
 public:
  Outcome(T value) : value_(std::move(value)), ok_(true) {}   // NOLINT: implicit by design
  Outcome(ServiceError error) : error_(std::move(error)) {}   // NOLINT: implicit by design
  bool ok() const { return ok_; }
  const ServiceError& error() const { return error_; }
  T& value() & {
    if (!value_) value_.emplace();
    return *value_;
  }
  const T& value() const& {
    static const T kFallback{};
    return value_ ? *value_ : kFallback;
  }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }

 private:
  std::optional<T> value_;
  ServiceError error_;
  bool ok_ = false;
};

inline ServiceError makeError(ErrorKind kind, std::string message, std::string field = "") {
  return ServiceError{kind, std::move(message), std::move(field)};
}

// Session creation request (overrides already merged into `options` by the adapter).
struct SessionSpec {
  std::string vehicle_id;
  std::optional<std::string> options_json;  // EstimatorOptions overrides (config_json keys)
  std::optional<double> late_tolerance_s;   // reorder window override, s
  std::optional<double> idle_timeout_s;     // idle timeout override, s
};

struct SessionInfo {
  std::string vehicle_id;
  std::int64_t created_utc_ns = 0;
  std::int64_t last_activity_utc_ns = 0;
  std::uint64_t last_seq = 0;        // highest applied sequence number (0 = none)
  std::uint64_t batches = 0, imu_accepted = 0, gnss_accepted = 0, rejected = 0;
  std::size_t queued_samples = 0;    // accepted, not yet processed by the worker
  std::size_t buffered_samples = 0;  // held in the reorder window
  bool finished = false;
  double lag_s = 0.0, late_tolerance_s = 0.0, idle_timeout_s = 0.0, max_propagation_s = 0.0;
  int tau = 0;
  EstimateStatus status = EstimateStatus::kInitializing;
  std::string options_json;          // effective estimator options
};

// One ingest batch (IMU, GNSS or mixed); times strictly increasing per stream.
struct IngestBatch {
  std::uint64_t seq = 0;             // per-session sequence number, >= 1
  std::vector<ImuSample> imu;
  std::vector<GnssFix> gnss;
  // Tightly coupled input (/measurements): raw observation epochs, time-ordered like
  // the fixes, and broadcast navigation (ephemerides, ionosphere) that the session
  // adds to its own before the batch's epochs are processed.
  std::vector<gnss::ObservationEpoch> observations;
  gnss::NavData navigation;
  bool end_of_stream = false;        // flush the reorder window and finish the smoother
  // Filled by the service:
  std::uint64_t digest = 0;          // content hash (retry vs conflict)
  std::int64_t receive_mono_ns = 0, receive_utc_ns = 0;
};

struct Rejection {
  std::string stream;   // "imu" | "gnss"
  std::size_t index = 0;// index in the batch
  std::uint64_t seq = 0;// batch it came from (differs from the ack's seq for deferred ones)
  std::string reason;
};

// Service-side latency metadata attached to every estimate (the solver side is
// Estimate::latency: measurement time, solve time, tau, lag, refined epochs).
struct ServiceTimes {
  std::int64_t receive_utc_ns = 0;   // server received the batch that produced it (UTC ns)
  std::int64_t produced_utc_ns = 0;  // estimate produced (UTC ns)
  double queue_s = 0.0;              // receive -> worker start (monotonic), s
  double process_s = 0.0;            // worker start -> estimate produced (monotonic), s
};

struct EstimateOut {
  Estimate estimate;
  ServiceTimes times;
};

struct IngestAck {
  std::string vehicle_id;
  std::uint64_t seq = 0;
  bool duplicate = false;            // a retry: acknowledged before, not applied again
  std::size_t imu_accepted = 0, gnss_accepted = 0;
  std::vector<Rejection> rejected;   // this batch's rejections and deferred estimator ones
  std::size_t buffered = 0;          // samples held in the reorder window after this batch
  bool finished = false;
  std::optional<EstimateOut> current;
  std::vector<EstimateOut> smoothed; // smoothed estimates released by this batch
};

enum class TrajectoryKind { kRealtime, kSmoothed };

}  // namespace rtfgo::server

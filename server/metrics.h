// Service metrics (lock-free counters, fixed-bucket histograms) and their
// Prometheus text exposition (format 0.0.4). Gauges (sessions, queue depths)
// are passed in at scrape time by the service.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "server/service_types.h"

namespace rtfgo::server {

class Histogram {
 public:
  static constexpr std::array<double, 14> kBoundsS = {1e-5, 5e-5, 1e-4, 2.5e-4, 5e-4, 1e-3, 2.5e-3,
                                                       5e-3, 1e-2, 2e-2, 5e-2, 0.1,  0.5,    1.0};
  void observe(double v_s);
  // Appends "# TYPE", _bucket{le=...}, _sum, _count lines.
  void write(const std::string& name, const std::string& help, std::string* out) const;
  std::uint64_t count() const { return count_.load(std::memory_order_relaxed); }
  double sumS() const { return static_cast<double>(sum_ns_.load(std::memory_order_relaxed)) * 1e-9; }

 private:
  std::array<std::atomic<std::uint64_t>, kBoundsS.size() + 1> buckets_{};
  std::atomic<std::uint64_t> count_{0};
  std::atomic<std::uint64_t> sum_ns_{0};
};

struct Metrics {
  std::atomic<std::uint64_t> sessions_created{0}, sessions_deleted{0}, sessions_idle_closed{0};
  std::atomic<std::uint64_t> sessions_claimed{0};  // taken over from a shared store (another server's before)
  std::atomic<std::uint64_t> batches_applied{0}, batches_duplicate{0}, batches_rejected{0};
  std::atomic<std::uint64_t> imu_in{0}, gnss_in{0}, imu_rejected{0}, gnss_rejected{0};
  std::array<std::atomic<std::uint64_t>, kErrorKindCount> errors{};  // by ErrorKind
  Histogram solve_time, update_time, queue_time, ingest_latency;  // s

  void countError(ErrorKind kind) { errors[static_cast<std::size_t>(kind)].fetch_add(1); }

  struct Gauges {
    std::size_t sessions = 0;
    std::vector<std::size_t> worker_queue_depth;  // per worker, tasks
    std::size_t queued_samples = 0;               // over all sessions
    std::size_t trajectory_points = 0;            // stored estimates over all sessions
    std::size_t trajectory_points_cap = 0;        // max_trajectory_points_total
    bool ready = true;
  };
  std::string prometheus(const Gauges& gauges) const;
};

}  // namespace rtfgo::server

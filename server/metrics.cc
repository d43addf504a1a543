#include "server/metrics.h"

#include <cmath>
#include <cstdio>

namespace rtfgo::server {

void Histogram::observe(double v_s) {
  if (!std::isfinite(v_s) || v_s < 0.0) v_s = 0.0;
  std::size_t k = 0;
  while (k < kBoundsS.size() && v_s > kBoundsS[k]) ++k;
  buckets_[k].fetch_add(1, std::memory_order_relaxed);
  count_.fetch_add(1, std::memory_order_relaxed);
  sum_ns_.fetch_add(static_cast<std::uint64_t>(std::llround(v_s * 1e9)), std::memory_order_relaxed);
}

void Histogram::write(const std::string& name, const std::string& help, std::string* out) const {
  char line[256];
  *out += "# HELP " + name + " " + help + "\n# TYPE " + name + " histogram\n";
  std::uint64_t cum = 0;
  for (std::size_t k = 0; k <= kBoundsS.size(); ++k) {
    cum += buckets_[k].load(std::memory_order_relaxed);
    if (k < kBoundsS.size()) {
      std::snprintf(line, sizeof line, "%s_bucket{le=\"%g\"} %llu\n", name.c_str(), kBoundsS[k],
                    static_cast<unsigned long long>(cum));
    } else {
      std::snprintf(line, sizeof line, "%s_bucket{le=\"+Inf\"} %llu\n", name.c_str(),
                    static_cast<unsigned long long>(cum));
    }
    *out += line;
  }
  std::snprintf(line, sizeof line, "%s_sum %.9f\n%s_count %llu\n", name.c_str(),
                static_cast<double>(sum_ns_.load()) * 1e-9, name.c_str(),
                static_cast<unsigned long long>(count_.load()));
  *out += line;
}

namespace {
void counter(std::string* out, const char* name, const char* help, std::uint64_t v, const char* labels = nullptr,
             bool header = true) {
  if (header) *out += std::string("# HELP ") + name + " " + help + "\n# TYPE " + name + " counter\n";
  *out += std::string(name) + (labels ? labels : "") + " " + std::to_string(v) + "\n";
}
void gauge(std::string* out, const char* name, const char* help, double v) {
  char line[64];
  std::snprintf(line, sizeof line, "%.17g", v);
  *out += std::string("# HELP ") + name + " " + help + "\n# TYPE " + name + " gauge\n" + name + " " + line + "\n";
}
}  // namespace

std::string Metrics::prometheus(const Gauges& g) const {
  std::string out;
  gauge(&out, "rtfgo_sessions", "Open sessions.", static_cast<double>(g.sessions));
  gauge(&out, "rtfgo_trajectory_points", "Stored estimates over all sessions (both kinds).",
        static_cast<double>(g.trajectory_points));
  gauge(&out, "rtfgo_trajectory_points_cap", "max_trajectory_points_total.", static_cast<double>(g.trajectory_points_cap));
  gauge(&out, "rtfgo_ready", "1 if the server accepts data.", g.ready ? 1.0 : 0.0);
  gauge(&out, "rtfgo_queued_samples", "Samples accepted and not yet processed, all sessions.",
        static_cast<double>(g.queued_samples));
  out += "# HELP rtfgo_worker_queue_depth Tasks queued per session worker.\n# TYPE rtfgo_worker_queue_depth gauge\n";
  for (std::size_t w = 0; w < g.worker_queue_depth.size(); ++w) {
    out += "rtfgo_worker_queue_depth{worker=\"" + std::to_string(w) + "\"} " +
           std::to_string(g.worker_queue_depth[w]) + "\n";
  }
  counter(&out, "rtfgo_sessions_created_total", "Sessions created.", sessions_created.load());
  counter(&out, "rtfgo_sessions_deleted_total", "Sessions deleted by request.", sessions_deleted.load());
  counter(&out, "rtfgo_sessions_claimed_total", "Open sessions taken over from the shared store.",
          sessions_claimed.load());
  counter(&out, "rtfgo_sessions_idle_closed_total", "Sessions closed by the idle timeout.",
          sessions_idle_closed.load());
  counter(&out, "rtfgo_batches_total", "Ingest batches by outcome.", batches_applied.load(),
          "{outcome=\"applied\"}");
  counter(&out, "rtfgo_batches_total", "", batches_duplicate.load(), "{outcome=\"duplicate\"}", false);
  counter(&out, "rtfgo_batches_total", "", batches_rejected.load(), "{outcome=\"rejected\"}", false);
  counter(&out, "rtfgo_samples_in_total", "Samples accepted into sessions.", imu_in.load(), "{stream=\"imu\"}");
  counter(&out, "rtfgo_samples_in_total", "", gnss_in.load(), "{stream=\"gnss\"}", false);
  counter(&out, "rtfgo_samples_rejected_total", "Samples rejected (late, duplicate, estimator).",
          imu_rejected.load(), "{stream=\"imu\"}");
  counter(&out, "rtfgo_samples_rejected_total", "", gnss_rejected.load(), "{stream=\"gnss\"}", false);
  for (std::size_t k = 0; k < errors.size(); ++k) {
    const std::string labels = std::string("{code=\"") + errorCode(static_cast<ErrorKind>(k)) + "\"}";
    counter(&out, "rtfgo_errors_total", "Requests answered with an error, by code.", errors[k].load(),
            labels.c_str(), k == 0);
  }
  solve_time.write("rtfgo_solve_time_seconds", "Ceres solve time per smoother update.", &out);
  update_time.write("rtfgo_update_time_seconds", "Whole smoother update (build, solve, marginalize).", &out);
  queue_time.write("rtfgo_queue_time_seconds", "Batch receive to worker start.", &out);
  ingest_latency.write("rtfgo_ingest_latency_seconds", "Batch receive to estimate produced (end to end in server).",
                       &out);
  return out;
}

}  // namespace rtfgo::server

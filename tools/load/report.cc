// rtfgo-load's output: one JSON object per run (or per ramp), and a text summary.
#include <nlohmann/json.hpp>

#include <cstdio>
#include <sstream>

#include "tools/load/load.h"

namespace rtfgo::load {
namespace {

nlohmann::json pctJson(const Percentiles& p) {
  return {{"p50", p.p50_ms}, {"p90", p.p90_ms}, {"p99", p.p99_ms}, {"max", p.max_ms}, {"n", p.n}};
}

std::string pctText(const Percentiles& p) {
  char b[160];
  std::snprintf(b, sizeof b, "p50 %.2f ms, p90 %.2f ms, p99 %.2f ms, max %.2f ms (n = %zu)", p.p50_ms, p.p90_ms,
                p.p99_ms, p.max_ms, p.n);
  return b;
}

nlohmann::json resultObject(const LoadResult& r) {
  const LoadConfig& c = r.config;
  nlohmann::json j;
  j["transport"] = c.transport == Transport::kHttp ? "http" : "dds";
  j["target"] = c.url.empty() ? "spawned" : c.url;
  j["isolated_netns"] = c.isolated;
  j["sessions"] = c.sessions;
  j["duration_s"] = c.duration_s;
  j["imu_rate_hz"] = c.imu_rate_hz;
  j["batch_rate_hz"] = c.batch_rate_hz;
  j["gnss_rate_hz"] = c.gnss_rate_hz;
  j["gnss_phase"] = c.gnss_phase == GnssPhase::kSpread ? "spread" : "aligned";
  j["data"] = c.dataset_dir.empty() ? "simulated" : c.dataset_dir;
  if (c.transport == Transport::kHttp) j["connections"] = c.connection_per_vehicle ? "per_vehicle" : "per_thread";
  if (c.transport == Transport::kDds) {
    j["dds_reader"] = c.dds_listener ? "listener" : "waitset";
    if (c.url.empty()) j["server_dds_ingest"] = c.server_dds_ingest_on_receive ? "on-receive" : "thread";
  }
  j["wall_s"] = r.wall_s;
  j["batches_sent"] = r.batches_sent;
  j["batches_acked"] = r.batches_acked;
  j["batches_refused"] = r.batches_refused;
  j["lost"] = r.lost;
  j["samples_sent"] = r.samples_sent;
  j["samples_accepted"] = r.samples_accepted;
  j["samples_rejected"] = r.samples_rejected;
  j["lost_samples"] = r.lostSamples();
  j["duplicates"] = r.duplicates;
  j["estimates"] = r.estimates;
  j["errors"] = r.errors;
  j["errors_by_kind"] = r.errors_by_kind;
  j["first_error"] = r.first_error;
  const double wall = r.wall_s > 0.0 ? r.wall_s : 1.0;
  j["throughput"] = {{"batches_per_s", static_cast<double>(r.batches_acked) / wall},
                     {"samples_per_s", static_cast<double>(r.samples_accepted) / wall}};
  j["ingest_latency_ms"] = pctJson(r.ingest);
  j["estimate_latency_ms"] = pctJson(r.estimate);
  j["send_lag_ms"] = pctJson(r.send_lag);
  if (r.estimate_tail.n > 0) {
    const TailBreakdown& t = r.estimate_tail;
    j["estimate_tail_ms"] = {{"n", t.n},           {"with_fix", t.with_fix},    {"mean", t.total_ms},
                             {"send_lag", t.send_lag_ms}, {"queue", t.queue_ms}, {"process", t.process_ms},
                             {"transport", t.transport_ms}};
  }
  j["sends_late"] = r.sends_late;
  if (r.server_samples_accepted >= 0) {
    j["server"] = {{"samples_accepted", r.server_samples_accepted},
                   {"updates", r.server_updates},
                   {"solve_mean_ms", r.server_solve_mean_ms},
                   {"queue_mean_ms", r.server_queue_mean_ms}};
  }
  if (r.store) {
    j["store"] = {{"rows", r.store_rows}, {"bytes", r.store_bytes}, {"commits", r.store_commits},
                  {"rows_per_s", static_cast<double>(r.store_rows) / std::max(1e-9, r.wall_s)},
                  {"mb_per_s", 1e-6 * static_cast<double>(r.store_bytes) / std::max(1e-9, r.wall_s)}};
  }
  return j;
}

}  // namespace

std::string resultJson(const LoadResult& r) { return resultObject(r).dump(); }

std::string rampJson(const RampResult& r, const RampConfig& ramp) {
  nlohmann::json j = r.best_trial >= 0 ? resultObject(r.trials[static_cast<std::size_t>(r.best_trial)])
                                       : nlohmann::json::object();
  if (r.best_trial < 0) j["sessions"] = 0;
  nlohmann::json trials = nlohmann::json::array();
  for (std::size_t i = 0; i < r.trials.size(); ++i) {
    const LoadResult& t = r.trials[i];
    trials.push_back({{"sessions", t.config.sessions},
                      {"passed", static_cast<bool>(r.passed[i])},
                      {"ingest_p99_ms", t.ingest.p99_ms},
                      {"estimate_p99_ms", t.estimate.p99_ms},
                      {"errors", t.errors},
                      {"lost", t.lost},
                      {"lost_samples", t.lostSamples()}});
  }
  j["ramp"] = {{"target_p99_ms", ramp.target_p99_ms},
               {"metric", ramp.use_estimate ? "estimate" : "ingest"},
               {"max_sessions_meeting_target", r.best_sessions},
               {"trials", trials}};
  return j.dump();
}

std::string resultText(const LoadResult& r) {
  const LoadConfig& c = r.config;
  std::ostringstream o;
  const double wall = r.wall_s > 0.0 ? r.wall_s : 1.0;
  o << "rtfgo-load: " << c.sessions << " sessions over " << (c.transport == Transport::kHttp ? "HTTP" : "DDS")
    << " (" << (c.url.empty() ? "spawned in-process server" : c.url) << (c.isolated ? ", private network namespace" : "")
    << (c.transport == Transport::kHttp ? (c.connection_per_vehicle ? ", a connection per vehicle" : ", a connection per sending thread") : "")
    << (c.transport == Transport::kDds ? (c.dds_listener ? ", replies by listener" : ", replies by waitset thread") : "")
    << (c.transport == Transport::kDds && c.url.empty()
            ? (c.server_dds_ingest_on_receive ? ", server ingest on receive" : ", server ingest on its thread")
            : "")
    << "), " << c.duration_s << " s, ";
  if (c.dataset_dir.empty()) {
    o << "simulated IMU " << c.imu_rate_hz << " Hz in " << c.batch_rate_hz << " Hz batches, GNSS " << c.gnss_rate_hz
      << " Hz";
  } else {
    o << "dataset " << c.dataset_dir << " (its own rates) in " << c.batch_rate_hz << " Hz batches, vehicle i "
      << c.dataset_offset_s << " s * i later";
  }
  o << ", fixes " << (c.gnss_phase == GnssPhase::kSpread ? "spread over the second" : "aligned")
    << "\n";
  o << "batches: sent " << r.batches_sent << ", acked " << r.batches_acked << ", refused " << r.batches_refused
    << ", lost (no reply) " << r.lost << "; " << static_cast<double>(r.batches_acked) / wall << " batches/s, "
    << static_cast<double>(r.samples_accepted) / wall << " samples/s\n";
  o << "samples: sent " << r.samples_sent << ", accepted " << r.samples_accepted << ", rejected " << r.samples_rejected
    << " -> not accepted " << r.lostSamples() << "\n";
  o << "errors: " << r.errors;
  for (const auto& [k, n] : r.errors_by_kind) o << " " << k << "=" << n;
  if (!r.first_error.empty()) o << " (first: " << r.first_error << ")";
  o << "\n";
  o << "ingest latency (send -> ack): " << pctText(r.ingest) << "\n";
  o << "sample-to-estimate (scheduled send -> current estimate): " << pctText(r.estimate) << "\n";
  o << "send lag (actual - scheduled send): " << pctText(r.send_lag) << ", " << r.sends_late << " sends > 10 ms late\n";
  if (r.estimate_tail.n > 0) {
    const TailBreakdown& t = r.estimate_tail;
    char b[256];
    std::snprintf(b, sizeof b,
                  "slowest 1 %% (n = %zu, %zu with a fix; mean %.2f ms): send lag %.2f, server queue %.2f, "
                  "processing %.2f, transport %.2f ms\n",
                  t.n, t.with_fix, t.total_ms, t.send_lag_ms, t.queue_ms, t.process_ms, t.transport_ms);
    o << b;
  }
  if (r.server_samples_accepted >= 0) {
    o << "server: samples accepted " << r.server_samples_accepted << ", " << r.server_updates
      << " smoother updates, mean solve " << r.server_solve_mean_ms << " ms, mean queue wait "
      << r.server_queue_mean_ms << " ms\n";
  }
  if (r.store) {
    const double s = std::max(1e-9, r.wall_s);
    o << "store: " << r.store_rows << " batches (" << 1e-6 * static_cast<double>(r.store_bytes) << " MB) in "
      << r.store_commits << " commits: " << static_cast<double>(r.store_rows) / s << " rows/s, "
      << 1e-6 * static_cast<double>(r.store_bytes) / s << " MB/s\n";
  }
  return o.str();
}

}  // namespace rtfgo::load

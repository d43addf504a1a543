// rtfgo-load: the load tester of rtfgo-server. N concurrent vehicles
// stream IMU batches and GNSS fixes at configured rates, in real time, for a
// bounded duration, over HTTP (POST /measurements) or DDS (ImuBatch/GnssBatch
// topics), to an in-process server (spawned) or an external one (loopback only
// unless allow_remote). It measures ingest latency (send -> acknowledgement),
// sample-to-estimate latency (the batch's scheduled time, i.e. when its newest
// sample became available, -> the current estimate covering it arrives; free
// of coordinated omission), errors by kind and loss (sent vs acknowledged).
//
// Phase model (GnssPhase): vehicle i of N sends its batches at
// i/N * (1 / batch_rate) after each batch tick (sends spread over the batch
// period). kSpread also starts vehicle i's data i/N of a GNSS period later, so
// its fixes fall at i/N of the second: the server sees N/s fixes spread evenly.
// kAligned gives every vehicle the same data phase: all N fixes of a GNSS
// epoch reach the server inside one batch period (the worst case of receivers
// fixing on the same GPS second).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "rtfgo/status.h"

namespace rtfgo::load {

enum class Transport { kHttp, kDds };
enum class GnssPhase { kSpread, kAligned };

struct LoadConfig {
  Transport transport = Transport::kHttp;
  std::string url;                  // external server "http://HOST:PORT"; "" = spawn one in-process
  bool allow_remote = false;        // permit a non-loopback host / DDS interface
  int dds_domain = 0;
  std::string dds_interface = "lo", dds_peer = "127.0.0.1";
  bool isolated = false;            // set by the caller: running in a private network namespace

  int sessions = 10;
  double duration_s = 10.0;         // wall seconds of sending
  double imu_rate_hz = 100.0;
  double batch_rate_hz = 10.0;      // IMU batches per second (imu_rate / batch_rate samples each)
  double gnss_rate_hz = 1.0;
  GnssPhase gnss_phase = GnssPhase::kSpread;

  // Data: simulated vehicles (variants distinct trajectories, cycled), or a
  // dataset folder replayed with vehicle i starting i * dataset_offset_s later in it.
  int variants = 4;
  std::uint64_t seed = 1;
  std::string dataset_dir, gnss_path;
  double dataset_offset_s = 7.0;
  std::string estimator_config;     // estimator JSON for the sessions ("" = matched to the data)
  double max_solve_time_s = 0.05;   // smoother wall-time cap per update (production cap)
  double late_tolerance_s = 0.0;    // reorder window asked for each session

  int client_threads = 0;           // HTTP sending threads; 0 = min(sessions, max(8, sessions / 10))
  bool connection_per_vehicle = false;  // HTTP: a keep-alive connection per vehicle (else per sending thread)
  int workers = 0;                  // spawned server's workers; 0 = the server's default (2 x cores)
  // DDS: acks and estimates taken by a data-available listener on the thread
  // delivering them (true), or by a reader thread woken through a waitset.
  bool dds_listener = true;
  bool server_dds_ingest_on_receive = true;  // spawned server's dds_ingest_on_receive
  // Spawned server's session store (server/sqlite_store.h): "" = memory only;
  // the durability cost is the difference between the two.
  std::string data_dir;
  std::string store_synchronous = "full";  // "full" | "normal"
  double drain_timeout_s = 5.0;     // wait for outstanding acks after the last send
  std::string vehicle_prefix;       // "" = "load<pid>"
};

struct Percentiles {
  double p50_ms = 0.0, p90_ms = 0.0, p99_ms = 0.0, max_ms = 0.0;
  std::size_t n = 0;
};
Percentiles percentiles(std::vector<double> values_s);

// Where the slowest sample-to-estimate latencies (those >= the p99) went, as
// means over those batches, ms: the generator's send lag, the server's queue
// (receive -> worker start) and processing, and the rest (transport both
// ways: send -> server receive, estimate written -> arrived). Queue and
// processing come from the estimate's latency fields (DDS); n = 0 if unknown.
struct LatencyParts {
  double send_lag_s, queue_s, process_s;  // queue/process < 0: unknown
  bool with_fix;                          // a batch with a GNSS fix
};
struct TailBreakdown {
  std::size_t n = 0, with_fix = 0;        // batches in the tail, of which carried a fix
  double total_ms = 0.0, send_lag_ms = 0.0, queue_ms = 0.0, process_ms = 0.0, transport_ms = 0.0;
};
TailBreakdown tailBreakdown(const std::vector<double>& latency_s, const std::vector<LatencyParts>& parts);

struct LoadResult {
  LoadConfig config;
  double wall_s = 0.0;              // first scheduled send -> last reply (or drain timeout)
  std::uint64_t batches_sent = 0, batches_acked = 0, batches_refused = 0, lost = 0;
  std::uint64_t samples_sent = 0, samples_accepted = 0, samples_rejected = 0, duplicates = 0;
  std::uint64_t estimates = 0;      // current estimates received
  std::uint64_t errors = 0;         // refused batches + transport/write errors
  std::map<std::string, std::uint64_t> errors_by_kind;  // "http_503", "transport", "dds_write", ...
  std::string first_error;
  Percentiles ingest, estimate, send_lag;  // send_lag: actual send - scheduled send
  TailBreakdown estimate_tail;      // the sample-to-estimate latencies >= p99, split up
  std::uint64_t sends_late = 0;     // sends more than 10 ms behind schedule
  // Spawned server only (-1 otherwise): samples its sessions accepted, its metrics.
  long long server_samples_accepted = -1;
  double server_solve_mean_ms = 0.0, server_queue_mean_ms = 0.0;
  std::uint64_t server_updates = 0;
  std::string server_metrics_text;  // spawned server's Prometheus text at the end
  // Spawned server with a store: what it wrote during the run.
  bool store = false;
  std::uint64_t store_rows = 0, store_bytes = 0, store_commits = 0;

  long long lostSamples() const {
    return static_cast<long long>(samples_sent) - static_cast<long long>(samples_accepted);
  }
};

// Runs one load test. Bad configuration, an unreachable server or a refused
// non-loopback target come back as a Status.
Result<LoadResult> runLoad(const LoadConfig& config);

// Ramp: runs trials with growing session counts (start, *factor up to
// max_sessions, then bisection to ~10 %) and finds the largest count whose
// p99 (estimate latency if use_estimate, else ingest) is <= target_p99_ms with
// no error and no loss.
struct RampConfig {
  int start_sessions = 50, max_sessions = 4000;
  double factor = 1.5;
  double target_p99_ms = 20.0;
  bool use_estimate = true;
};
struct RampResult {
  std::vector<LoadResult> trials;
  std::vector<bool> passed;
  int best_sessions = 0;            // 0 = none met the target
  int best_trial = -1;
};
Result<RampResult> runRamp(const LoadConfig& base, const RampConfig& ramp, bool progress);

// Per-batch cost of one vehicle's batches: bare Estimator vs Service::ingest
// (no transport), medians; overhead = service - direct (target <= 50 us).
struct OverheadResult {
  std::size_t batches = 0;
  double direct_median_us = 0.0, service_median_us = 0.0;
};
Result<OverheadResult> measureOverhead(const LoadConfig& config);

// One JSON object (sessions, batches_sent, batches_acked, errors, lost,
// ingest_latency_ms, estimate_latency_ms {p50,p90,p99,max}, ...).
std::string resultJson(const LoadResult& r);
std::string rampJson(const RampResult& r, const RampConfig& ramp);
std::string resultText(const LoadResult& r);

// Validates the config (rates, counts, loopback policy).
Status validate(const LoadConfig& c);
// True for 127.0.0.0/8, ::1 and "localhost".
bool isLoopbackHost(const std::string& host);

}  // namespace rtfgo::load

// rtfgo-load: load tester of rtfgo-server (see load.h for what it measures and
// the phase model). Exit: 0 = the run had no error and no loss (ramp: some
// count met the target), 1 = errors/loss (or none met it), 2 = usage or setup
// error, 3 = --require-netns and no private network namespace is permitted.
#include <net/if.h>
#include <sched.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <string>

#include "tools/common/netns.h"
#include "tools/load/load.h"

namespace {

const char* kUsage = R"(usage: rtfgo-load [--url http://HOST:PORT | --spawn-server] [--http | --dds] [options]

N concurrent vehicles streaming to rtfgo-server (loopback only by default)

  --url http://HOST:PORT  external server (HTTP API; with --dds: sessions are created over it)
  --spawn-server          in-process server (the default when no --url is given)
  --http | --dds          transport (default HTTP: POST /measurements; DDS: ImuBatch/GnssBatch topics)
  --sessions N            concurrent vehicles (10)
  --duration S            seconds of sending (10); the run then drains acks (--drain-timeout 5)
  --imu-rate HZ           simulated IMU rate (100)
  --batch-rate HZ         IMU batches per second per vehicle (10)
  --gnss-rate HZ          simulated GNSS rate (1)
  --gnss-phase spread|aligned
                          spread (default): vehicle i's fixes at i/N of the second;
                          aligned: every fix of an epoch inside one batch period (worst case)
  --dataset DIR [--gnss FILE] [--dataset-offset S]
                          replay a dataset folder instead, vehicle i starting i*S s later in it (7)
  --config FILE           estimator JSON for the sessions (default: matched to the data)
  --variants K --seed N   distinct simulated trajectories (4), seed (1)
  --late-tolerance S      sessions' reorder window (0: immediate estimates)
  --max-solve-time S      smoother wall-time cap per update (0.05)
  --client-threads N      HTTP sending threads (min(N, max(8, N/10)))
  --connection-per-vehicle  HTTP: one keep-alive connection per vehicle (default: one per sending
                          thread, shared by its vehicles as behind a gateway; same offered load)
  --workers N             spawned server's worker threads (0 = the server's default, 2 x cores)
  --dds-reader listener|waitset
                          DDS: acks/estimates taken by a listener on the delivering thread (default)
                          or by a reader thread woken through a waitset (a wake-up per sample)
  --server-dds-ingest on-receive|thread
                          spawned server's dds_ingest_on_receive (default on-receive) or its
                          waitset thread with every batch via a worker (the former path)
  --dds-domain N --dds-interface IF --dds-peer ADDR   DDS network (lo, 127.0.0.1)
  --allow-remote          permit a non-loopback --url host or DDS interface
  --no-netns              spawned DDS: stay on the host loopback (default: private netns when permitted)
  --require-netns         spawned DDS: exit 3 if no private network namespace is permitted
  --ramp                  find the largest session count meeting --target-p99-ms (20)
  --ramp-start N --ramp-max N --ramp-factor F --ramp-metric estimate|ingest
  --overhead              only the server's per-batch overhead over the bare estimator (no transport)
  --json                  print one JSON object; --quiet: nothing but errors
  --metrics-out FILE      spawned server's /metrics text at the end
  --data-dir DIR          spawned server's session store (default: memory only)
  --store-synchronous full|normal   its fsync policy (default full)
  --help                  this text

Defaults in parentheses; rates in Hz, durations and times in s (S), latencies in ms.
Exit codes: 0 every sample acknowledged and no request failed (--ramp: a session
count met the target; or --help); 1 errors or lost samples (counted in the report),
or --ramp found none; 2 bad command line, or the run could not start (the message
says why); 3 --require-netns without a permitted private network namespace.
)";

bool number(const char* s, double* out) {
  char* end = nullptr;
  *out = std::strtod(s, &end);
  return end != s && *end == '\0';
}

}  // namespace

int main(int argc, char** argv) {
  using namespace rtfgo::load;
  LoadConfig c;
  RampConfig ramp;
  bool json = false, quiet = false, do_ramp = false, spawn_flag = false, netns = true, require_netns = false;
  bool domain_given = false, overhead = false;
  std::string metrics_out;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](double* out) {
      if (i + 1 >= argc || !number(argv[i + 1], out)) {
        std::fprintf(stderr, "rtfgo-load: %s needs a number\n", a.c_str());
        std::exit(2);
      }
      ++i;
    };
    auto text = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "rtfgo-load: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    double v = 0.0;
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (a == "--url") c.url = text();
    else if (a == "--spawn-server") spawn_flag = true;
    else if (a == "--http") c.transport = Transport::kHttp;
    else if (a == "--dds") c.transport = Transport::kDds;
    else if (a == "--sessions") { value(&v); c.sessions = static_cast<int>(v); }
    else if (a == "--duration") value(&c.duration_s);
    else if (a == "--imu-rate") value(&c.imu_rate_hz);
    else if (a == "--batch-rate") value(&c.batch_rate_hz);
    else if (a == "--gnss-rate") value(&c.gnss_rate_hz);
    else if (a == "--gnss-phase") {
      const std::string p = text();
      if (p != "spread" && p != "aligned") {
        std::fprintf(stderr, "rtfgo-load: --gnss-phase spread|aligned\n");
        return 2;
      }
      c.gnss_phase = p == "spread" ? GnssPhase::kSpread : GnssPhase::kAligned;
    } else if (a == "--dataset") c.dataset_dir = text();
    else if (a == "--gnss") c.gnss_path = text();
    else if (a == "--dataset-offset") value(&c.dataset_offset_s);
    else if (a == "--config") c.estimator_config = text();
    else if (a == "--variants") { value(&v); c.variants = static_cast<int>(v); }
    else if (a == "--seed") { value(&v); c.seed = static_cast<std::uint64_t>(v); }
    else if (a == "--late-tolerance") value(&c.late_tolerance_s);
    else if (a == "--max-solve-time") value(&c.max_solve_time_s);
    else if (a == "--client-threads") { value(&v); c.client_threads = static_cast<int>(v); }
    else if (a == "--connection-per-vehicle") c.connection_per_vehicle = true;
    else if (a == "--workers") { value(&v); c.workers = static_cast<int>(v); }
    else if (a == "--dds-reader") {
      const std::string m = text();
      if (m != "listener" && m != "waitset") {
        std::fprintf(stderr, "rtfgo-load: --dds-reader listener|waitset\n");
        return 2;
      }
      c.dds_listener = m == "listener";
    } else if (a == "--server-dds-ingest") {
      const std::string m = text();
      if (m != "on-receive" && m != "thread") {
        std::fprintf(stderr, "rtfgo-load: --server-dds-ingest on-receive|thread\n");
        return 2;
      }
      c.server_dds_ingest_on_receive = m == "on-receive";
    }
    else if (a == "--drain-timeout") value(&c.drain_timeout_s);
    else if (a == "--dds-domain") { value(&v); c.dds_domain = static_cast<int>(v); domain_given = true; }
    else if (a == "--dds-interface") c.dds_interface = text();
    else if (a == "--dds-peer") c.dds_peer = text();
    else if (a == "--allow-remote") c.allow_remote = true;
    else if (a == "--no-netns") netns = false;
    else if (a == "--require-netns") require_netns = true;
    else if (a == "--ramp") do_ramp = true;
    else if (a == "--target-p99-ms") value(&ramp.target_p99_ms);
    else if (a == "--ramp-start") { value(&v); ramp.start_sessions = static_cast<int>(v); }
    else if (a == "--ramp-max") { value(&v); ramp.max_sessions = static_cast<int>(v); }
    else if (a == "--ramp-factor") value(&ramp.factor);
    else if (a == "--ramp-metric") ramp.use_estimate = text() != "ingest";
    else if (a == "--overhead") overhead = true;
    else if (a == "--json") json = true;
    else if (a == "--quiet") quiet = true;
    else if (a == "--metrics-out") metrics_out = text();
    else if (a == "--data-dir") c.data_dir = text();
    else if (a == "--store-synchronous") c.store_synchronous = text();
    else {
      std::fprintf(stderr, "rtfgo-load: unknown option '%s' (--help)\n", a.c_str());
      return 2;
    }
  }
  if (spawn_flag && !c.url.empty()) {
    std::fprintf(stderr, "rtfgo-load: --spawn-server and --url exclude each other\n");
    return 2;
  }
  if (const rtfgo::Status s = validate(c); !s.ok()) {
    std::fprintf(stderr, "rtfgo-load: %s\n", s.message().c_str());
    return 2;
  }
  if (overhead) {
    rtfgo::Result<OverheadResult> o = measureOverhead(c);
    if (!o.ok()) {
      std::fprintf(stderr, "rtfgo-load: %s\n", o.status().toString().c_str());
      return 2;
    }
    const OverheadResult& v = o.value();
    if (json) {
      std::printf("{\"batches\": %zu, \"direct_median_us\": %.2f, \"service_median_us\": %.2f, \"overhead_us\": %.2f}\n",
                  v.batches, v.direct_median_us, v.service_median_us, v.service_median_us - v.direct_median_us);
    } else {
      std::printf("per-batch cost (%zu batches of one vehicle): estimator direct median %.1f us, Service::ingest "
                  "median %.1f us -> service overhead %.1f us\n",
                  v.batches, v.direct_median_us, v.service_median_us, v.service_median_us - v.direct_median_us);
    }
    return 0;
  }
  // A spawned DDS server and its clients talk inside a private network
  // namespace when the kernel lets us (first, before any thread starts).
  if (c.transport == Transport::kDds && c.url.empty() && netns)
    c.isolated = rtfgo::tools::enterPrivateNetworkNamespace();
  if (require_netns && !c.isolated) {
    std::fprintf(stderr, "rtfgo-load: no private network namespace permitted (unshare(CLONE_NEWNET))\n");
    return 3;
  }
  // On the shared host loopback, a per-process domain keeps parallel runs apart.
  if (c.transport == Transport::kDds && !c.isolated && !domain_given && c.url.empty()) {
    c.dds_domain = 200 + static_cast<int>(getpid() % 30);
  }
  if (do_ramp) {
    if (ramp.start_sessions == 50 && c.sessions != 10) ramp.start_sessions = c.sessions;
    rtfgo::Result<RampResult> r = runRamp(c, ramp, !quiet && !json);
    if (!r.ok()) {
      std::fprintf(stderr, "rtfgo-load: %s\n", r.status().toString().c_str());
      return 2;
    }
    if (json) std::printf("%s\n", rampJson(r.value(), ramp).c_str());
    else if (!quiet) {
      std::printf("largest session count meeting p99 <= %.1f ms (%s latency), no error, no loss: %d\n",
                  ramp.target_p99_ms, ramp.use_estimate ? "sample-to-estimate" : "ingest", r.value().best_sessions);
      if (r.value().best_trial >= 0) {
        std::printf("%s", resultText(r.value().trials[static_cast<std::size_t>(r.value().best_trial)]).c_str());
      }
    }
    return r.value().best_sessions > 0 ? 0 : 1;
  }
  rtfgo::Result<LoadResult> r = runLoad(c);
  if (!r.ok()) {
    std::fprintf(stderr, "rtfgo-load: %s\n", r.status().toString().c_str());
    return 2;
  }
  if (!metrics_out.empty()) std::ofstream(metrics_out) << r.value().server_metrics_text;
  if (json) std::printf("%s\n", resultJson(r.value()).c_str());
  else if (!quiet) std::printf("%s", resultText(r.value()).c_str());
  return r.value().errors == 0 && r.value().lost == 0 && r.value().lostSamples() == 0 ? 0 : 1;
}

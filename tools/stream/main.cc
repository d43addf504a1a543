// rtfgo-stream: streams a dataset folder to rtfgo-server as one vehicle and,
// with truth present, prints rtfgo-replay's metrics table for the real-time and
// smoothed trajectories (and the GNSS input). See --help and tools/stream/args.cc.
#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "eval/table.h"
#include "tools/common/metrics_json.h"
#include "tools/stream/args.h"
#include "tools/stream/plots.h"
#include "tools/stream/progress.h"
#include "tools/stream/stream.h"

namespace {

double percentileMs(std::vector<double> v_s, double p) {
  if (v_s.empty()) return 0.0;
  std::sort(v_s.begin(), v_s.end());
  const double idx = p * static_cast<double>(v_s.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(idx);
  const std::size_t hi = std::min(lo + 1, v_s.size() - 1);
  return 1e3 * (v_s[lo] + (idx - static_cast<double>(lo)) * (v_s[hi] - v_s[lo]));
}

nlohmann::json resultJson(const rtfgo::stream::CliOptions& o, const rtfgo::stream::StreamResult& res,
                          const std::vector<std::string>& plots) {
  const rtfgo::stream::StreamConfig& c = o.stream;
  auto finite = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json("inf"); };
  nlohmann::json j;
  j["url"] = c.url;
  j["dataset"] = c.dataset_dir;
  j["gnss"] = c.gnss_path;
  j["vehicle_id"] = c.vehicle_id;
  j["speed"] = c.speed;
  j["batch_rate_hz"] = c.batch_rate_hz;
  j["tau"] = res.options.smoothing_latency;
  j["lag_s"] = finite(res.options.lag_s);
  j["max_propagation_s"] = res.options.max_propagation_s;
  j["batches"] = res.batches;
  j["imu_sent"] = res.imu_sent;
  j["gnss_sent"] = res.gnss_sent;
  j["imu_accepted"] = res.imu_accepted;
  j["gnss_accepted"] = res.gnss_accepted;
  j["rejected"] = res.rejected;
  j["duplicates"] = res.duplicates;
  j["retries"] = res.retries;
  j["resumed_after_seq"] = res.resumed_after_seq;
  j["wall_time_s"] = res.wall_time_s;
  j["ingest_latency_ms"] = {{"p50", percentileMs(res.ingest_latency_s, 0.5)},
                            {"p90", percentileMs(res.ingest_latency_s, 0.9)},
                            {"p99", percentileMs(res.ingest_latency_s, 0.99)},
                            {"max", percentileMs(res.ingest_latency_s, 1.0)}};
  j["realtime_estimates"] = res.realtime.size();
  j["smoothed_estimates"] = res.smoothed.size();
  j["realtime_segments"] = rtfgo::tools::metricsJson(res.realtime_metrics);
  j["smoothed_segments"] = rtfgo::tools::metricsJson(res.smoothed_metrics);
  j["gnss_segments"] = rtfgo::tools::metricsJson(res.gnss_metrics);
  j["files"] = res.files_written;
  j["plots"] = plots;
  return j;
}

void printText(const rtfgo::stream::CliOptions& o, const rtfgo::stream::StreamResult& res,
               const std::vector<std::string>& plots) {
  const rtfgo::stream::StreamConfig& c = o.stream;
  std::printf("rtfgo-stream: %zu batches, %zu IMU samples, %zu GNSS fixes sent to %s in %.2f s "
              "(%zu rejected, %zu duplicates, %llu retries)\n",
              res.batches, res.imu_sent, res.gnss_sent, c.url.c_str(), res.wall_time_s, res.rejected,
              res.duplicates, static_cast<unsigned long long>(res.retries));
  std::printf("ingest latency (request to acknowledgement): p50 %.2f ms, p99 %.2f ms, max %.2f ms\n",
              percentileMs(res.ingest_latency_s, 0.5), percentileMs(res.ingest_latency_s, 0.99),
              percentileMs(res.ingest_latency_s, 1.0));
  std::printf("trajectories: %zu real-time, %zu smoothed estimates (tau %d, lag %.1f s, propagation cap %.1f s)\n",
              res.realtime.size(), res.smoothed.size(), res.options.smoothing_latency, res.options.lag_s,
              res.options.max_propagation_s);
  for (const std::string& f : res.files_written) std::printf("wrote %s\n", f.c_str());
  for (const std::string& f : plots) std::printf("wrote %s\n", f.c_str());
  if (res.truth.empty()) {
    std::printf("no truth.csv in %s: no accuracy table\n", c.dataset_dir.c_str());
    return;
  }
  std::printf("\n%s\n", rtfgo::eval::formatMetricsTable(res.realtime_metrics, c.dataset_dir + " (real time)").c_str());
  std::printf("%s\n", rtfgo::eval::formatMetricsTable(res.smoothed_metrics, c.dataset_dir + " (smoothed)").c_str());
  std::printf("%s", rtfgo::eval::formatMetricsTable(res.gnss_metrics, c.dataset_dir + " (GNSS input)").c_str());
  // Whether each claimed covariance covers its error (as rtfgo-replay prints it).
  const std::pair<const char*, const std::vector<rtfgo::eval::SegmentMetrics>*> integrity[] = {
      {"real time", &res.realtime_metrics}, {"smoothed", &res.smoothed_metrics}, {"GNSS input", &res.gnss_metrics}};
  for (const auto& [what, metrics] : integrity) {
    const std::string t = rtfgo::eval::formatIntegrityTable(*metrics);
    if (!t.empty()) std::printf("\nintegrity (%s):\n%s", what, t.c_str());
  }
}

}  // namespace

int main(int argc, char** argv) {
  rtfgo::Result<rtfgo::stream::CliOptions> parsed =
      rtfgo::stream::parseArgs(std::vector<std::string>(argv + 1, argv + argc));
  if (!parsed.ok()) {
    std::fprintf(stderr, "rtfgo-stream: %s\n", parsed.status().message().c_str());
    return 2;
  }
  const rtfgo::stream::CliOptions& o = parsed.value();
  if (o.help) {
    std::fputs(rtfgo::stream::usageText(), stdout);
    return 0;
  }
  const rtfgo::stream::ProgressMode mode = o.quiet                ? rtfgo::stream::ProgressMode::kOff
                                           : isatty(STDERR_FILENO) ? rtfgo::stream::ProgressMode::kBar
                                                                   : rtfgo::stream::ProgressMode::kLines;
  winsize ws{};
  const int columns = ioctl(STDERR_FILENO, TIOCGWINSZ, &ws) == 0 ? ws.ws_col : 0;
  rtfgo::stream::ProgressPrinter printer(&std::cerr, mode, columns);
  rtfgo::Result<rtfgo::stream::StreamResult> r =
      rtfgo::stream::runStream(o.stream, [&printer](const rtfgo::stream::StreamProgress& p) { printer(p); });
  if (!r.ok()) {
    const bool exists = !o.stream.resume && r.status().message().find("exists") != std::string::npos;
    std::fprintf(stderr, "rtfgo-stream: %s%s\n", r.status().toString().c_str(),
                 exists ? " (continue it with --resume)" : "");
    return 1;
  }
  const rtfgo::stream::StreamResult& res = r.value();
  if (res.stopped_early) {  // --stop-after: the session stays open, to be resumed
    std::printf("rtfgo-stream: stopped after %zu batches (session %s left open; continue with --resume)\n",
                res.batches, o.stream.vehicle_id.c_str());
    return 0;
  }
  if (res.resumed_after_seq > 0) {
    std::fprintf(stderr, "rtfgo-stream: resumed session %s after seq %llu\n", o.stream.vehicle_id.c_str(),
                 static_cast<unsigned long long>(res.resumed_after_seq));
  }
  std::vector<std::string> plots;
  int rc = 0;
  if (!o.plot_dir.empty()) {
    std::string title = o.stream.dataset_dir;
    while (title.size() > 1 && title.back() == '/') title.pop_back();
    title = title.substr(title.find_last_of('/') + 1);  // the dataset's folder name
    rtfgo::Result<std::vector<std::string>> p = rtfgo::stream::writeStreamPlots(o.plot_dir, res, title);
    if (p.ok()) {
      plots = p.value();
    } else {
      std::fprintf(stderr, "rtfgo-stream: --plot: %s\n", p.status().toString().c_str());
      rc = 1;
    }
  }
  if (o.json) {
    std::cout << resultJson(o, res, plots).dump(2) << "\n";
  } else {
    printText(o, res, plots);
  }
  return rc;
}

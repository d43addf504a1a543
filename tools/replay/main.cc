// rtfgo-replay: run the RTFGO estimator over a dataset folder and print its accuracy.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>

#include "io/estimate_writers.h"
#include "tools/common/metrics_json.h"
#include "tools/replay/replay.h"

namespace {

const char* kUsage = R"(usage: rtfgo-replay --dataset DIR [options]

Runs the rtfgo estimator in-process over a dataset folder (imu.csv, gnss*.pos or NMEA,
truth.csv, dataset.json) and, with truth present, prints per segment: availability,
3D/horizontal/vertical RMSE and A(theta) on the 1 Hz truth grid.

  --dataset DIR          dataset folder (required)
  --gnss FILE            GNSS input (RTKLIB .pos or NMEA); default DIR/gnss.pos
  --rinex-obs FILE       tightly coupled: RINEX 3 observations instead of fixes (needs --rinex-nav)
  --rinex-nav FILE       RINEX navigation file (GPS, BeiDou, Galileo); repeat for several
  --config FILE          estimator config JSON (default: built-in defaults = config/estimator.json)
  --tau N                smoothing latency, GNSS epochs (0 = real time: IMU-propagated outputs)
  --lag S                marginalization lag, s ('inf' = keep everything)
  --max-propagation S    IMU-only propagation cap after the last accepted fix, s
  --output-rate HZ       real-time output rate, Hz (default 10)
  --batch                tau max, lag inf, node outputs only (the paper's batch RTFGO)
  --output-point NAME    truth_point (default) | gnss_antenna | imu
  --antenna-point NAME   where the GNSS antenna is: gnss_antenna (default: dataset.json's lever
                         arm) | truth_point | imu, for a lever arm the data do not confirm
  --imu-preset NAME      IMU grade preset over the config: consumer | industrial | tactical | navigation
                         (config/imu-presets/; the explicit flags below still override it)
  --noise-set NAME       IMU noise: 'config' (default) or a dataset.json set, e.g. imu_noise_published
  --out FILE.pos         write the scored trajectory as RTKLIB .pos
  --csv FILE.csv         write it as CSV with covariance, status and latency
  --log FILE.csv         write every update (time, fix accepted or why not, NIS, reset and
                         why, robust window) as CSV: the decisions behind the trajectory
  --json                 print one JSON object (metrics, timing) instead of tables
  --verbose              print the effective estimator options (to stderr) first
  --help                 this text

Exit codes: 0 replayed (or --help); 1 the dataset, the config or an output file
failed (the message names it); 2 bad command line.
)";

bool parseDouble(const std::string& s, double* out) {
  if (s == "inf" || s == "Infinity") {
    *out = std::numeric_limits<double>::infinity();
    return true;
  }
  char* end = nullptr;
  *out = std::strtod(s.c_str(), &end);
  return end && *end == '\0' && !s.empty();
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double idx = p * static_cast<double>(v.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(idx);
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (idx - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

// One CSV row per update; text fields are quoted (reasons carry commas).
bool writeUpdateLog(const std::string& path, const std::vector<rtfgo::UpdateSummary>& updates) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) return false;
  auto quoted = [](std::string s) {
    for (char& c : s) if (c == '"') c = '\'';
    return "\"" + s + "\"";
  };
  std::fprintf(f, "t_gps_s,from_gnss,fix_accepted,nis,noise_scale,status,reset,robust_window,window_size,iterations,"
                  "rejection_reason,reset_reason\n");
  for (const rtfgo::UpdateSummary& u : updates) {
    std::fprintf(f, "%.3f,%d,%d,%.4g,%.4g,%s,%d,%d,%d,%d,%s,%s\n", rtfgo::nsToSeconds(u.t_ns), u.from_gnss ? 1 : 0,
                 u.fix_accepted ? 1 : 0, u.nis, u.gnss_noise_scale, rtfgo::toString(u.status), u.reset ? 1 : 0, u.robust_window ? 1 : 0,
                 u.window_size, u.iterations, quoted(u.rejection_reason).c_str(), quoted(u.reset_reason).c_str());
  }
  return std::fclose(f) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  rtfgo::replay::ReplayConfig cfg;
  std::string out_pos, out_csv, out_log;
  bool json = false, verbose = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto need = [&](const char* name) -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "rtfgo-replay: %s needs a value\n", name);
        std::exit(2);
      }
      return argv[++i];
    };
    double d = 0.0;
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (a == "--dataset") {
      cfg.dataset_dir = need("--dataset");
    } else if (a == "--gnss") {
      cfg.gnss_path = need("--gnss");
    } else if (a == "--rinex-obs") {
      cfg.rinex_obs_path = need("--rinex-obs");
    } else if (a == "--rinex-nav") {
      cfg.rinex_nav_paths.push_back(need("--rinex-nav"));
    } else if (a == "--config") {
      cfg.config_path = need("--config");
    } else if (a == "--tau") {
      const std::string v = need("--tau");
      if (v == "max") {
        cfg.tau = std::numeric_limits<int>::max();
      } else if (parseDouble(v, &d) && d >= 0 && d == static_cast<int>(d)) {
        cfg.tau = static_cast<int>(d);
      } else {
        std::fprintf(stderr, "rtfgo-replay: --tau wants a non-negative integer or 'max'\n");
        return 2;
      }
    } else if (a == "--lag" || a == "--max-propagation" || a == "--output-rate") {
      const std::string v = need(a.c_str());
      if (!parseDouble(v, &d)) {
        std::fprintf(stderr, "rtfgo-replay: %s wants a number, got '%s'\n", a.c_str(), v.c_str());
        return 2;
      }
      if (a == "--lag") cfg.lag_s = d;
      if (a == "--max-propagation") cfg.max_propagation_s = d;
      if (a == "--output-rate") cfg.output_rate_hz = d;
    } else if (a == "--batch") {
      cfg.batch = true;
    } else if (a == "--output-point") {
      cfg.output_point = need("--output-point");
    } else if (a == "--antenna-point") {
      cfg.antenna_point = need("--antenna-point");
    } else if (a == "--imu-preset") {
      cfg.imu_preset = need("--imu-preset");
    } else if (a == "--noise-set") {
      cfg.noise_set = need("--noise-set");
    } else if (a == "--out") {
      out_pos = need("--out");
    } else if (a == "--csv") {
      out_csv = need("--csv");
    } else if (a == "--log") {
      out_log = need("--log");
    } else if (a == "--json") {
      json = true;
    } else if (a == "--verbose") {
      verbose = true;
    } else if (a == "--quiet") {
      // Accepted for scripts written against older versions; the dump is opt-in (--verbose).
    } else {
      std::fprintf(stderr, "rtfgo-replay: unknown argument '%s' (see --help)\n", a.c_str());
      return 2;
    }
  }
  if (cfg.dataset_dir.empty()) {
    std::fputs(kUsage, stderr);
    return 2;
  }
  if (!(cfg.output_rate_hz > 0.0 && cfg.output_rate_hz <= 1000.0)) {
    std::fprintf(stderr, "rtfgo-replay: --output-rate must be in (0, 1000] Hz\n");
    return 2;
  }

  rtfgo::Result<rtfgo::replay::ReplayResult> r = rtfgo::replay::runReplay(cfg);
  if (!r.ok()) {
    std::fprintf(stderr, "rtfgo-replay: %s\n", r.status().toString().c_str());
    return 1;
  }
  const rtfgo::replay::ReplayResult& res = r.value();
  if (verbose && !json) std::fprintf(stderr, "options:\n%s\n", res.options.toString().c_str());
  for (const std::string& w : res.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  if (!out_pos.empty()) {
    rtfgo::Status s = rtfgo::io::writeRtklibPos(out_pos, res.outputs, "rtfgo-replay " + cfg.dataset_dir);
    if (!s.ok()) std::fprintf(stderr, "rtfgo-replay: %s\n", s.toString().c_str());
  }
  if (!out_csv.empty()) {
    rtfgo::Status s = rtfgo::io::writeEstimatesCsv(out_csv, res.outputs);
    if (!s.ok()) std::fprintf(stderr, "rtfgo-replay: %s\n", s.toString().c_str());
  }
  if (!out_log.empty() && !writeUpdateLog(out_log, res.updates)) {
    std::fprintf(stderr, "rtfgo-replay: cannot write %s\n", out_log.c_str());
  }
  const double mean_ms = res.update_times_s.empty() ? 0.0 :
      1e3 * std::accumulate(res.update_times_s.begin(), res.update_times_s.end(), 0.0) / res.update_times_s.size();
  if (json) {
    nlohmann::json j;
    j["dataset"] = cfg.dataset_dir;
    j["gnss"] = cfg.gnss_path;
    j["tau"] = res.options.smoothing_latency;
    j["lag_s"] = std::isfinite(res.options.lag_s) ? nlohmann::json(res.options.lag_s) : nlohmann::json("inf");
    j["max_propagation_s"] = res.options.max_propagation_s;
    j["batch"] = cfg.batch;
    j["imu_samples"] = res.imu_samples;
    j["gnss_fixes"] = res.gnss_fixes;
    j["gnss_gated"] = res.gnss_gated;
    j["resets"] = res.resets;
    j["batch_refinements"] = res.refinements;
    j["batch_refine_iterations"] = res.refine_iterations;
    j["batch_refinements_failed"] = res.refinements_failed;
    j["robust_window_updates"] = res.robust_window_updates;
    j["update_time_sums_s"] = {{"build", res.build_time_s}, {"solve", res.solve_time_s},
                               {"marginalization", res.marginalization_time_s}};
    j["solver_iterations"] = res.solver_iterations;
    j["lever_arm_m"] = {res.lever_arm_m.x(), res.lever_arm_m.y(), res.lever_arm_m.z()};
    const Eigen::Vector3d mount_deg = res.mount_correction_rad * (180.0 / M_PI);
    j["mount_correction_deg"] = {mount_deg.x(), mount_deg.y(), mount_deg.z()};
    j["time_offset_s"] = res.time_offset_s;
    j["nhc_point_m"] = {res.nhc_point_m.x(), res.nhc_point_m.y(), res.nhc_point_m.z()};
    j["outputs"] = res.outputs.size();
    j["wall_time_s"] = res.wall_time_s;
    j["update_ms"] = {{"mean", mean_ms}, {"median", 1e3 * percentile(res.update_times_s, 0.5)},
                      {"p99", 1e3 * percentile(res.update_times_s, 0.99)}};
    j["segments"] = rtfgo::tools::metricsJson(res.metrics);
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::printf("rtfgo-replay: %zu IMU samples, %zu GNSS fixes (%zu gated, %zu resets), %zu outputs\n",
              res.imu_samples, res.gnss_fixes, res.gnss_gated, res.resets, res.outputs.size());
  if (res.refinements + res.refinements_failed > 0) {
    std::printf("batch refinement (Cauchy %.2f): %zu windows, %zu iterations, %zu failed (Huber solution kept)\n",
                res.options.batch_refine_cauchy_scale, res.refinements, res.refine_iterations, res.refinements_failed);
  }
  if (res.robust_window_updates > 0) {
    std::printf("robust window (up to %.0f s, Cauchy %.2f): %zu updates\n", res.options.robust_window_s,
                res.options.batch_refine_cauchy_scale, res.robust_window_updates);
  }
  std::printf("estimator wall time %.3f s; GNSS-epoch update mean %.3f ms, median %.3f ms, p99 %.3f ms\n",
              res.wall_time_s, mean_ms, 1e3 * percentile(res.update_times_s, 0.5),
              1e3 * percentile(res.update_times_s, 0.99));
  const double n_upd = std::max<double>(1.0, static_cast<double>(res.update_times_s.size()));
  std::printf("per update: build %.3f ms, solve %.3f ms (%.1f iterations), marginalization %.3f ms\n",
              1e3 * res.build_time_s / n_upd, 1e3 * res.solve_time_s / n_upd, res.solver_iterations / n_upd,
              1e3 * res.marginalization_time_s / n_upd);
  if (!res.metrics.empty()) {
    std::printf("%s", rtfgo::eval::formatMetricsTable(res.metrics, cfg.dataset_dir).c_str());
    const std::string integrity = rtfgo::eval::formatIntegrityTable(res.metrics);
    if (!integrity.empty()) std::printf("\n%s", integrity.c_str());
  }
  return 0;
}

#include "tools/experiments/runs.h"

#include <algorithm>
#include <atomic>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <numeric>
#include <sstream>
#include <thread>

#include "eval/metrics.h"
#include "eval/trajectory.h"
#include "io/dataset.h"
#include "io/truth_csv.h"

namespace rtfgo::experiments {
namespace {

double percentileMs(std::vector<double> v_s, double pct) {
  return v_s.empty() ? NAN : 1e3 * eval::percentileLinear(std::move(v_s), pct);
}

bool isValid(const Estimate& e) {
  return e.status == EstimateStatus::kFused || e.status == EstimateStatus::kPropagating;
}

RunOutcome runOne(const replay::ReplayConfig& config, const DatasetTruth& truth, bool fused_only) {
  RunOutcome out;
  Result<replay::ReplayResult> r = replay::runReplay(config);
  if (!r.ok()) {
    out.error = r.status().toString();
    return out;
  }
  const replay::ReplayResult& res = r.value();
  out.ok = true;
  out.options = res.options;
  out.wall_time_s = res.wall_time_s;
  out.gnss_gated = res.gnss_gated;
  out.resets = res.resets;
  out.outputs = res.outputs.size();
  const std::vector<double>& t = res.update_times_s;
  out.update_mean_ms = t.empty() ? NAN : 1e3 * std::accumulate(t.begin(), t.end(), 0.0) / static_cast<double>(t.size());
  out.update_median_ms = percentileMs(t, 50.0);
  out.update_p99_ms = percentileMs(t, 99.0);
  std::vector<eval::EstimatePoint> est;
  for (const Estimate& e : res.outputs) {
    // fused_only drops smoothed/final outage nodes; real-time outputs already obey the cap.
    if (!isValid(e) || (fused_only && e.kind != EstimateKind::kCurrent && e.status != EstimateStatus::kFused)) continue;
    // The claimed sigma (diagonal, as every interface reports it) scores the integrity.
    est.push_back({e.t_ns, e.lat_deg, e.lon_deg, e.h_m, e.cov_p_m2.diagonal().cwiseMax(0.0).cwiseSqrt()});
    out.output_state_cost.emplace_back(e.t_ns, e.latency.state_cost);
  }
  out.scored = score(truth, est);
  return out;
}

}  // namespace

const std::vector<double>& curveThresholdsM() {
  static const std::vector<double> kTheta = {0.2, 0.3, 0.5, 0.7, 1, 1.5, 2, 3, 5, 7, 10, 15,
                                             20, 30, 50, 70, 100, 150, 200, 300, 500, 1000};
  return kTheta;
}

Result<DatasetTruth> loadDatasetTruth(const std::string& dir, const std::vector<std::string>& segment_names) {
  Result<io::DatasetInfo> info = io::readDatasetJson(dir);
  if (!info.ok()) return info.status();
  Result<std::vector<io::TruthSample>> truth = io::readTruthCsv(dir + "/truth.csv");
  if (!truth.ok()) return truth.status();
  if (truth.value().empty()) return Status(StatusCode::kNotFound, dir + "/truth.csv has no rows");
  DatasetTruth d;
  for (const io::TruthSample& s : truth.value()) d.truth.push_back({s.t_ns, s.lat_deg, s.lon_deg, s.h_m});
  for (const io::Segment& s : info.value().segments) {
    if (!segment_names.empty() &&
        std::find(segment_names.begin(), segment_names.end(), s.name) == segment_names.end()) {
      continue;
    }
    eval::SegmentSpec spec;
    spec.name = s.name;
    for (const auto& w : s.windows) spec.windows.push_back({w.first, w.second});
    d.segments.push_back(spec);
  }
  if (d.segments.empty()) d.segments.push_back({"whole", {}});
  return d;
}

Scored score(const DatasetTruth& truth, const std::vector<eval::EstimatePoint>& est) {
  eval::MetricsOptions mo;
  mo.truth_1hz = true;
  mo.thresholds_m = curveThresholdsM();
  Scored s;
  s.metrics = eval::evaluate(truth.truth, est, truth.segments, mo);
  s.errors = eval::epochErrors(truth.truth, est, mo);
  return s;
}

std::string runKey(const replay::ReplayConfig& c, bool fused_only) {
  std::ostringstream k;
  k.precision(17);
  k << c.dataset_dir << "|" << c.gnss_path << "|" << c.rinex_obs_path << "|" << c.config_path << "|tau=" << (c.tau ? std::to_string(*c.tau) : "-")
    << "|lag=" << (c.lag_s ? *c.lag_s : -1.0) << "|cap=" << (c.max_propagation_s ? *c.max_propagation_s : -1.0)
    << "|batch=" << c.batch << "|rate=" << c.output_rate_hz << "|" << c.output_point << "|" << c.noise_set << (fused_only ? "|fused-only" : "");
  return k.str();
}

std::string RunCache::request(const replay::ReplayConfig& config, const DatasetTruth* truth, bool fused_only) {
  assert(truth != nullptr);
  const std::string key = runKey(config, fused_only);
  if (runs_.find(key) == runs_.end()) runs_[key] = Entry{config, truth, fused_only, false, {}};
  return key;
}

void RunCache::execute(int jobs, bool quiet) {
  std::vector<Entry*> todo;
  for (auto& [key, e] : runs_) {
    if (!e.done) todo.push_back(&e);
  }
  std::atomic<std::size_t> next{0};
  std::mutex print_mutex;
  std::size_t finished = 0;
  auto worker = [&]() {
    for (std::size_t i = next++; i < todo.size(); i = next++) {
      Entry& e = *todo[i];
      e.outcome = runOne(e.config, *e.truth, e.fused_only);
      e.done = true;
      std::lock_guard<std::mutex> lock(print_mutex);
      ++finished;
      if (!quiet) {
        std::fprintf(stderr, "[%zu/%zu] %s: %s (%.1f s)\n", finished, todo.size(), runKey(e.config, e.fused_only).c_str(),
                     e.outcome.ok ? "ok" : e.outcome.error.c_str(), e.outcome.wall_time_s);
      }
    }
  };
  const int n = std::max(1, std::min<int>(jobs, static_cast<int>(todo.size())));
  std::vector<std::thread> threads;
  for (int k = 1; k < n; ++k) threads.emplace_back(worker);
  worker();
  for (std::thread& t : threads) t.join();
}

const RunOutcome& RunCache::get(const std::string& key) const {
  auto it = runs_.find(key);
  assert(it != runs_.end() && it->second.done);
  return it->second.outcome;
}

}  // namespace rtfgo::experiments

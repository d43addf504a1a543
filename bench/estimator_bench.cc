// Whole-estimator benchmarks: one GNSS-epoch update (add node, solve,
// marginalize) at several lags, and the full real-time replay, on the
// UrbanNav-HK-Medium-Urban-1 F9P data (the paper's run) from ../shared/data;
// and the tightly coupled update (issue 17's target: ~15 satellites at a 10 s lag,
// median <= 0.3 ms, p99 <= 1 ms) on a simulated 300 s urban drive with GPS + BeiDou,
// the 15 highest satellites each epoch, real time.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdlib>
#include <limits>
#include <string>

#include "rtfgo/estimator.h"
#include "sim/satellites.h"
#include "sim/simulator.h"
#include "tools/replay/replay.h"

namespace {

std::string sharedData() {
  const char* env = std::getenv("RTFGO_SHARED_DATA");
  return env ? env : std::string(RTFGO_SOURCE_DIR) + "/../shared/data";
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
}

// Args: lag in s (0 = infinite); solver (1 = chain solver, the default; 0 =
// ceres::Solve). Counters: per-update median / p90 / p99 / max / mean in ms,
// and where the time goes: solver iterations and build / solve /
// marginalization time per GNSS-epoch update (sums over all updates, outage
// nodes included, divided by the GNSS-epoch updates).
void BM_UrbanNavUpdate(benchmark::State& state) {
  rtfgo::replay::ReplayConfig c;
  c.dataset_dir = sharedData() + "/urbannav-hk-mu1";
  c.config_path = std::string(RTFGO_SOURCE_DIR) + "/config/estimator.json";
  c.lag_s = state.range(0) > 0 ? static_cast<double>(state.range(0)) : std::numeric_limits<double>::infinity();
  c.tau = 0;
  if (state.range(1) == 0) c.config_overrides_json = R"({"chain_solver": false})";
  std::vector<double> all;
  double wall = 0.0, build = 0.0, solve = 0.0, marg = 0.0, iterations = 0.0;
  for (auto _ : state) {
    auto r = rtfgo::replay::runReplay(c);
    if (!r.ok()) {
      state.SkipWithError(r.status().toString().c_str());
      return;
    }
    all.insert(all.end(), r.value().update_times_s.begin(), r.value().update_times_s.end());
    wall += r.value().wall_time_s;
    build += r.value().build_time_s;
    solve += r.value().solve_time_s;
    marg += r.value().marginalization_time_s;
    iterations += static_cast<double>(r.value().solver_iterations);
  }
  const double n_updates = static_cast<double>(std::max<std::size_t>(1, all.size()));
  double mean = 0.0;
  for (double t : all) mean += t;
  mean /= std::max<std::size_t>(1, all.size());
  state.counters["update_median_ms"] = 1e3 * percentile(all, 0.5);
  state.counters["update_p99_ms"] = 1e3 * percentile(all, 0.99);
  state.counters["update_p90_ms"] = 1e3 * percentile(all, 0.9);
  state.counters["update_max_ms"] = 1e3 * percentile(all, 1.0);
  state.counters["update_mean_ms"] = 1e3 * mean;
  state.counters["iterations_mean"] = iterations / n_updates;
  state.counters["build_mean_ms"] = 1e3 * build / n_updates;
  state.counters["solve_mean_ms"] = 1e3 * solve / n_updates;
  state.counters["marg_mean_ms"] = 1e3 * marg / n_updates;
  state.counters["replay_wall_s"] = wall / static_cast<double>(state.iterations());
}
BENCHMARK(BM_UrbanNavUpdate)
    ->ArgsProduct({{10, 30, 50}, {1, 0}})
    ->ArgNames({"lag_s", "chain"})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2);

void BM_TightUpdate(benchmark::State& state) {
  rtfgo::sim::SimOptions so;
  so.motion = rtfgo::sim::Motion::kUrbanDrive;
  so.duration_s = 300.0;
  const rtfgo::sim::SimData d = rtfgo::sim::simulate(so);
  rtfgo::sim::SatelliteSimOptions ss;
  ss.beidou = true;
  ss.canyon_s = {{0.0, so.duration_s + 1.0}};
  ss.max_visible = static_cast<int>(state.range(0));
  const std::vector<rtfgo::sim::SatelliteEpochTruth> epochs = rtfgo::sim::simulateSatellites(d, ss);
  rtfgo::EstimatorOptions o;
  o.imu = so.imu_noise;
  o.l_b_ant_m = so.l_b_ant;
  o.R_v_b = d.R_v_b;
  o.lag_s = 10.0;
  std::vector<double> times;
  for (auto _ : state) {
    auto est = rtfgo::Estimator::create(o);
    if (!est.ok()) {
      state.SkipWithError(est.status().toString().c_str());
      return;
    }
    std::size_t k = 0;
    for (const rtfgo::ImuSample& s : d.imu) {
      (void)est.value()->addImu(s);
      for (; k < epochs.size() && epochs[k].t_ns <= s.t_ns; ++k) {
        auto r = est.value()->addSatellites(rtfgo::gnss::SatelliteEpoch{epochs[k].t_ns, epochs[k].sats});
        if (!r.ok()) continue;
        for (const rtfgo::UpdateSummary& u : r.value()) {
          if (u.from_gnss && u.satellites_used > 0) times.push_back(u.total_time_s);
        }
      }
    }
  }
  state.counters["update_median_ms"] = 1e3 * percentile(times, 0.5);
  state.counters["update_p99_ms"] = 1e3 * percentile(times, 0.99);
  state.counters["updates"] = static_cast<double>(times.size());
}
BENCHMARK(BM_TightUpdate)->Arg(15)->ArgName("satellites")->Unit(benchmark::kMillisecond)->Iterations(2);

}  // namespace

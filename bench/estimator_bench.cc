// Whole-estimator benchmarks: one GNSS-epoch update (add node, solve,
// marginalize) at several lags, and the full real-time replay, on the
// UrbanNav-HK-Medium-Urban-1 F9P data (the paper's run) from ../shared/data.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdlib>
#include <limits>
#include <string>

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

}  // namespace

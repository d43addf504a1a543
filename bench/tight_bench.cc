// Tightly coupled update cost (issue 17's target: one GNSS-epoch update with ~15
// satellites at a 10 s lag, median <= 0.3 ms, p99 <= 1 ms): a simulated 300 s urban
// drive with GPS + BeiDou, the 15 highest satellites each epoch, real time.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <vector>

#include "rtfgo/estimator.h"
#include "sim/satellites.h"
#include "sim/simulator.h"

namespace {

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
}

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

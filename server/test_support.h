// Helpers shared by the server tests and the load benchmark (header-only;
// needs rtfgo::sim): simulated streams cut into ingest batches, and the
// in-process reference run (rtfgo-replay's feeding order).
#pragma once

#include <memory>
#include <vector>

#include "rtfgo/estimator.h"
#include "server/service_types.h"
#include "sim/simulator.h"

namespace rtfgo::server::testing {

inline sim::SimOptions urbanSim(std::uint64_t seed, double duration_s) {
  sim::SimOptions so;
  so.motion = sim::Motion::kUrbanDrive;
  so.duration_s = duration_s;
  so.seed = seed;
  so.imu_noise.accel_white_mps2_sqrthz = 5e-3;
  so.imu_noise.gyro_bias_prior_radps = 3e-3;
  so.imu_noise.accel_bias_prior_mps2 = 0.1;
  return so;
}

// Estimator options matching the simulator; no wall-time cap (deterministic).
inline EstimatorOptions matchedOptions(const sim::SimData& d) {
  EstimatorOptions o;
  o.imu = d.options.imu_noise;
  o.l_b_ant_m = d.options.l_b_ant;
  o.R_v_b = d.R_v_b;
  o.gnss_cov_scale = 1.0;
  o.lag_s = 5.0;
  o.smoothing_latency = 2;
  o.max_solve_time_s = 10.0;
  return o;
}

// Consecutive batches of imu_per_batch IMU samples, each with the fixes up to
// its last IMU time; seq = 1, 2, ...
inline std::vector<IngestBatch> makeBatches(const sim::SimData& d, std::size_t imu_per_batch) {
  std::vector<IngestBatch> out;
  std::size_t g = 0;
  for (std::size_t i = 0; i < d.imu.size(); i += imu_per_batch) {
    IngestBatch b;
    b.seq = out.size() + 1;
    const std::size_t end = std::min(d.imu.size(), i + imu_per_batch);
    b.imu.assign(d.imu.begin() + static_cast<std::ptrdiff_t>(i), d.imu.begin() + static_cast<std::ptrdiff_t>(end));
    for (; g < d.gnss.size() && d.gnss[g].t_ns <= b.imu.back().t_ns; ++g) b.gnss.push_back(d.gnss[g]);
    out.push_back(std::move(b));
  }
  return out;
}

// In-process run in rtfgo-replay's order; returns every smoothed estimate
// (including those released by finish()).
inline std::vector<Estimate> referenceSmoothed(const sim::SimData& d, const EstimatorOptions& o) {
  std::vector<Estimate> out;
  Result<std::unique_ptr<Estimator>> est = Estimator::create(o);
  if (!est.ok()) return out;
  Estimator& e = *est.value();
  std::size_t g = 0;
  for (const ImuSample& s : d.imu) {
    (void)e.addImu(s);
    for (; g < d.gnss.size() && d.gnss[g].t_ns <= s.t_ns; ++g) (void)e.addGnss(d.gnss[g]);
    for (Estimate& x : e.takeSmoothed()) out.push_back(x);
  }
  e.finish();
  for (Estimate& x : e.takeSmoothed()) out.push_back(x);
  return out;
}

}  // namespace rtfgo::server::testing

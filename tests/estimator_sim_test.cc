// The estimator against the simulator (known truth): consistency, lag vs batch,
// outliers, outage behaviour, smoothing latency.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <random>

#include "rtfgo/estimator.h"
#include "sim/simulator.h"
#include "tests/support/sim_noise.h"

namespace rtfgo {
namespace {

// The estimator's world frame is anchored at its first fix, the simulator's at
// its origin: compare positions through WGS84.
inline Eigen::Vector3d posInSim(const sim::SimData& d, const Estimate& e) {
  return d.frame.toEnu(e.lat_deg, e.lon_deg, e.h_m);
}

EstimatorOptions matchedOptions(const sim::SimData& d) {
  EstimatorOptions o;
  o.imu = d.options.imu_noise;
  o.l_b_ant_m = d.options.l_b_ant;
  o.R_v_b = d.R_v_b;
  o.gnss_cov_scale = 1.0;    // the simulator reports its true sigmas
  o.nhc = false;             // the simulated body slips freely? keep the model exact
  o.zupt = true;
  o.max_solve_time_s = 10.0;  // no wall-clock cap: the accuracy must not depend on the machine's speed
  return o;
}

struct SimRun {
  std::vector<Estimate> fused;      // current estimate at each GNSS epoch, after the update
  std::vector<Estimate> smoothed;
  std::vector<Estimate> finals;
  std::vector<UpdateSummary> summaries;
  Estimator::Counters counters;
};

SimRun runSim(const sim::SimData& d, const EstimatorOptions& o) {
  SimRun r;
  auto est = Estimator::create(o);
  EXPECT_TRUE(est.ok()) << est.status().toString();
  std::size_t g = 0;
  for (const ImuSample& s : d.imu) {
    auto a = est.value()->addImu(s);
    EXPECT_TRUE(a.ok());
    for (; g < d.gnss.size() && d.gnss[g].t_ns <= s.t_ns; ++g) {
      auto b = est.value()->addGnss(d.gnss[g]);
      EXPECT_TRUE(b.ok());
      for (const UpdateSummary& u : b.value()) r.summaries.push_back(u);
      Estimate e = est.value()->current(d.gnss[g].t_ns);
      if (e.status == EstimateStatus::kFused) r.fused.push_back(e);
    }
    for (Estimate& e : est.value()->takeSmoothed()) r.smoothed.push_back(e);
  }
  est.value()->finish();
  for (Estimate& e : est.value()->takeSmoothed()) r.smoothed.push_back(e);
  r.finals = est.value()->finalStates();
  r.counters = est.value()->counters();
  return r;
}

double rmsePosition(const sim::SimData& d, const std::vector<Estimate>& es, TimeNs after_ns = 0) {
  double s = 0.0;
  int n = 0;
  for (const Estimate& e : es) {
    if (e.t_ns < after_ns) continue;
    s += (posInSim(d, e) - d.truthAt(e.t_ns).p_w_b).squaredNorm();
    ++n;
  }
  return n ? std::sqrt(s / n) : std::numeric_limits<double>::infinity();
}

sim::SimOptions urbanDrive(std::uint64_t seed, double duration_s = 90.0) {
  sim::SimOptions so;
  so.motion = sim::Motion::kUrbanDrive;
  so.duration_s = duration_s;
  so.seed = seed;
  so.imu_noise = test::simMemsNoise();
  return so;
}

// An urban drive whose receiver drifts away at v_enu_mps from start_s to end_s after
// the first IMU sample (its own filter coasting), back to the truth from then on;
// `clean` is the same drive with its fixes untouched.
struct RampScenario {
  sim::SimData d, clean;
  TimeNs t_a = 0, t_b = 0;  // ramp start, end
};
RampScenario receiverRamp(std::uint64_t seed, double duration_s, double start_s, double end_s,
                          const Eigen::Vector3d& v_enu_mps) {
  RampScenario r;
  r.d = sim::simulate(urbanDrive(seed, duration_s));
  r.clean = r.d;
  const TimeNs t0 = r.d.imu.front().t_ns;
  r.t_a = t0 + secondsToNs(start_s);
  r.t_b = t0 + secondsToNs(end_s);
  for (GnssFix& f : r.d.gnss) {
    if (f.t_ns < r.t_a || f.t_ns >= r.t_b) continue;
    Eigen::Vector3d p = r.d.frame.toEnu(f.lat_deg, f.lon_deg, f.h_m);
    p += v_enu_mps * nsToSeconds(f.t_ns - r.t_a);
    r.d.frame.toLlh(p, &f.lat_deg, &f.lon_deg, &f.h_m);
  }
  return r;
}

// Position NEES at the last epoch of independent runs follows chi^2(3 N) / N.
TEST(EstimatorSim, PositionNeesInsideChi2Bounds) {
  constexpr int kRuns = 12;
  double nees_sum = 0.0;
  for (int k = 0; k < kRuns; ++k) {
    sim::SimData d = sim::simulate(urbanDrive(100 + k, 60.0));
    EstimatorOptions o = matchedOptions(d);
    o.output_consider_gnss_error = false;  // the smoother's own covariance: the simulated errors are white
    SimRun r = runSim(d, o);
    ASSERT_FALSE(r.fused.empty());
    const Estimate& e = r.fused.back();
    const Eigen::Vector3d err = posInSim(d, e) - d.truthAt(e.t_ns).p_w_b;
    nees_sum += err.dot(e.cov_p_m2.ldlt().solve(err));
  }
  const double mean = nees_sum / kRuns;
  // chi^2(36)/12 two-sided 99 %: [17.9/12, 61.6/12] = [1.49, 5.13]; widened for linearization.
  EXPECT_GT(mean, 0.8);
  EXPECT_LT(mean, 7.0);
}

// Fixed-lag smoothing converges to the batch solution as the lag grows: the
// marginalization priors carry the information of the removed states.
TEST(EstimatorSim, FusionBeatsGnssAndLongLagMatchesBatch) {
  sim::SimData d = sim::simulate(urbanDrive(7, 80.0));
  EstimatorOptions o = matchedOptions(d);
  o.batch_refine_cauchy_scale = 0.0;  // the same loss in both (a fixed lag is never refined)
  o.lag_s = std::numeric_limits<double>::infinity();
  o.smoothing_latency = std::numeric_limits<int>::max();
  SimRun batch = runSim(d, o);
  const TimeNs t_skip = d.imu.front().t_ns + 10 * kNsPerS;
  const double batch_rmse = rmsePosition(d, batch.finals, t_skip);
  double gnss_s = 0.0;  // GNSS-only error for reference
  for (const GnssFix& f : d.gnss) {
    const Eigen::Vector3d z = d.frame.toEnu(f.lat_deg, f.lon_deg, f.h_m);
    const sim::TruthState t = d.truthAt(f.t_ns);
    gnss_s += (z - (t.p_w_b + t.q_w_b * d.options.l_b_ant)).squaredNorm();
  }
  const double gnss_rmse = std::sqrt(gnss_s / d.gnss.size());
  EXPECT_LT(batch_rmse, 0.4 * gnss_rmse);

  std::vector<double> diffs;
  for (double lag_s : {10.0, 30.0, 60.0}) {
    o.lag_s = lag_s;
    o.smoothing_latency = 0;
    SimRun fixed = runSim(d, o);
    ASSERT_EQ(fixed.finals.size(), batch.finals.size());
    double diff = 0.0;
    for (std::size_t k = 0; k < batch.finals.size(); ++k) {
      ASSERT_EQ(fixed.finals[k].state_id, batch.finals[k].state_id);
      diff += (fixed.finals[k].p_w_b - batch.finals[k].p_w_b).squaredNorm();
    }
    diffs.push_back(std::sqrt(diff / batch.finals.size()));
    const double rt_rmse = rmsePosition(d, fixed.fused, t_skip);
    std::printf("lag %.0f s: real time %.3f m, finals vs batch %.3f m (batch %.3f m, GNSS %.3f m)\n", lag_s, rt_rmse,
                diffs.back(), batch_rmse, gnss_rmse);
    EXPECT_LT(rt_rmse, gnss_rmse);
    EXPECT_LE(batch_rmse, rt_rmse);
  }
  EXPECT_LT(diffs[1], diffs[0]);
  EXPECT_LT(diffs[2], diffs[1]);
  EXPECT_LT(diffs[2], 0.1 * batch_rmse);
}

TEST(EstimatorSim, OutliersAreGated) {
  sim::SimOptions so = urbanDrive(11, 90.0);
  so.outlier_prob = 0.1;
  so.outlier_mag_m = 40.0;
  sim::SimData d = sim::simulate(so);
  int injected = 0;
  for (bool b : d.gnss_is_outlier) injected += b;
  ASSERT_GT(injected, 3);
  EstimatorOptions o = matchedOptions(d);
  SimRun gated = runSim(d, o);
  o.gnss_chi2_gate = 0.0;  // plain: no screening at all
  o.gnss_step_gate = 0.0;
  o.gnss_loss = RobustLoss::kNone;
  SimRun plain = runSim(d, o);
  EXPECT_GE(gated.counters.gnss_gated, injected * 8 / 10);
  EXPECT_LE(gated.counters.gnss_gated, injected + 5);  // few clean fixes rejected
  const TimeNs t0 = d.imu.front().t_ns + 10 * kNsPerS;
  EXPECT_LT(rmsePosition(d, gated.fused, t0), 0.5 * rmsePosition(d, plain.fused, t0));
}

TEST(EstimatorSim, SmoothingLatencyReleasesRefinedStates) {
  sim::SimData d = sim::simulate(urbanDrive(5, 60.0));
  EstimatorOptions o = matchedOptions(d);
  o.smoothing_latency = 3;
  SimRun r = runSim(d, o);
  ASSERT_GT(r.smoothed.size(), 30u);
  double cost_sum = 0.0;
  for (std::size_t k = 0; k + 3 < r.smoothed.size(); ++k) {
    EXPECT_GE(r.smoothed[k].latency.refined_epochs, 3);
    // The state's own cost: finite, non-negative, and of the order of its
    // residual count (matched noise: E[½|r|²] = m/2, ~ 15 + 15 + 3 + ... rows).
    EXPECT_TRUE(std::isfinite(r.smoothed[k].latency.state_cost));
    EXPECT_GE(r.smoothed[k].latency.state_cost, 0.0);
    cost_sum += r.smoothed[k].latency.state_cost;
  }
  const double mean_cost = cost_sum / static_cast<double>(r.smoothed.size() - 3);
  EXPECT_GT(mean_cost, 1.0);
  EXPECT_LT(mean_cost, 100.0);
  const TimeNs t0 = d.imu.front().t_ns + 10 * kNsPerS;
  EXPECT_LT(rmsePosition(d, r.smoothed, t0), rmsePosition(d, r.fused, t0));
}

TEST(EstimatorSim, OutagePropagatesThenStops) {
  sim::SimOptions so = urbanDrive(3, 80.0);
  so.outages_s = {{40.0, 55.0}};
  sim::SimData d = sim::simulate(so);
  EstimatorOptions o = matchedOptions(d);
  o.max_propagation_s = 4.0;
  auto est = Estimator::create(o);
  ASSERT_TRUE(est.ok());
  std::size_t g = 0;
  const TimeNs t_start = d.imu.front().t_ns;
  int propagating = 0, no_solution = 0, fused_after = 0, nees_n = 0;
  double nees_sum = 0.0;
  for (const ImuSample& s : d.imu) {
    ASSERT_TRUE(est.value()->addImu(s).ok());
    for (; g < d.gnss.size() && d.gnss[g].t_ns <= s.t_ns; ++g) ASSERT_TRUE(est.value()->addGnss(d.gnss[g]).ok());
    const double t_rel = nsToSeconds(s.t_ns - t_start);
    if (std::fmod(t_rel, 0.5) > 0.011) continue;
    const Estimate e = est.value()->current(s.t_ns);
    if (t_rel > 40.5 && t_rel < 43.5) propagating += e.status == EstimateStatus::kPropagating;
    if (t_rel > 44.5 && t_rel < 54.5) no_solution += e.status == EstimateStatus::kNoSolution;
    if (t_rel > 57.0) fused_after += e.status != EstimateStatus::kNoSolution;
    if (t_rel > 40.5 && t_rel < 43.5) {
      // IMU-only drift stays inside what the propagated covariance admits.
      const Eigen::Vector3d err = posInSim(d, e) - d.truthAt(s.t_ns).p_w_b;
      nees_sum += err.dot(e.cov_p_m2.ldlt().solve(err));
      ++nees_n;
      EXPECT_LT(err.norm(), 10.0) << "t=" << t_rel;
    }
  }
  EXPECT_GE(propagating, 5);
  ASSERT_GT(nees_n, 0);
  EXPECT_LT(nees_sum / nees_n, 3.0 * 3.0);  // mean 3-dof NEES well below 3x its expectation
  EXPECT_GE(no_solution, 18);
  EXPECT_GT(fused_after, 30);
}

// A receiver whose own filter coasts away (the M8T pattern): from 40 s to 52 s the
// fixes drift east at 6 m/s (72 m), each step inside the absolute gate, then snap back
// (12 s: longer, and this IMU alone can no longer tell a 6 m/s drift from its own). The
// step test rejects the ramp and the estimate stays on the IMU; without it the
// smoother follows the drift (and re-anchors onto it).
TEST(EstimatorSim, DriftingReceiverIsRejectedByTheStepTest) {
  sim::SimOptions so = urbanDrive(21, 100.0);
  // Receiver solutions are smooth (their own filter): a white 1 m noise is no model of
  // fix-to-fix changes; 0.3 m keeps the steps inside gnss_step_sigma_h_m.
  so.gnss_sigma_h_m = 0.3;
  so.gnss_sigma_v_m = 0.6;
  sim::SimData d = sim::simulate(so);
  const TimeNs t0 = d.imu.front().t_ns;
  const TimeNs t_a = t0 + 40 * kNsPerS, t_b = t0 + 52 * kNsPerS;
  int drifted = 0;
  for (GnssFix& f : d.gnss) {
    if (f.t_ns < t_a || f.t_ns >= t_b) continue;
    Eigen::Vector3d p = d.frame.toEnu(f.lat_deg, f.lon_deg, f.h_m);
    p.x() += 6.0 * nsToSeconds(f.t_ns - t_a);
    d.frame.toLlh(p, &f.lat_deg, &f.lon_deg, &f.h_m);
    ++drifted;
  }
  ASSERT_GE(drifted, 12);
  auto maxError = [&](const SimRun& r) {
    double m = 0.0;
    for (const Estimate& e : r.fused) {
      if (e.t_ns >= t_a) m = std::max(m, (posInSim(d, e) - d.truthAt(e.t_ns).p_w_b).norm());
    }
    return m;
  };
  EstimatorOptions o = matchedOptions(d);
  o.gnss_step_gate = 16.27;
  o.gnss_step_sigma_h_m = 1.0;
  o.gnss_step_sigma_u_m = 2.0;
  const SimRun screened = runSim(d, o);
  o.gnss_step_gate = 0.0;
  const SimRun checked = runSim(d, o);  // the step test only checks re-anchors (the default)
  o.gnss_reanchor_step_gate = 0.0;
  const SimRun plain = runSim(d, o);
  std::printf("6 m/s drift: max error %.2f m step gate, %.2f m re-anchor check only, %.2f m neither\n", maxError(screened),
              maxError(checked), maxError(plain));
  EXPECT_GE(screened.counters.gnss_gated, drifted * 8 / 10);
  EXPECT_LT(maxError(screened), 8.0);
  EXPECT_GT(maxError(plain), 3.0 * maxError(screened));
  // Without the check the drift re-anchors the window at a drifted fix.
  EXPECT_GT(plain.counters.resets, checked.counters.resets);
  EXPECT_LT(maxError(checked), 0.5 * maxError(plain));
  // Clean fixes are not what the step test throws away.
  EXPECT_LE(screened.counters.gnss_gated, drifted + 5);
}

// A receiver that keeps stating 1 m while its errors grow to 6 m (a street canyon:
// ~36x optimistic from 40 s on). Taken at its word, fixes fail the chi^2 gate, runs
// of them re-anchor the window at a noisy fix and the estimate jumps with the
// receiver. The online noise scale (gnss_noise_scale.h) learns the factor from the
// innovations and weights the fixes by what they are worth.
TEST(EstimatorSim, AnOptimisticReceiverIsDownWeighted) {
  sim::SimOptions so = urbanDrive(23, 150.0);
  sim::SimData d = sim::simulate(so);
  const TimeNs t0 = d.imu.front().t_ns;
  const TimeNs t_bad = t0 + 40 * kNsPerS, after = t0 + 70 * kNsPerS;  // past the learning
  std::mt19937 rng(29);
  std::normal_distribution<double> n01;
  for (GnssFix& f : d.gnss) {
    if (f.t_ns < t_bad) continue;
    Eigen::Vector3d p = d.frame.toEnu(f.lat_deg, f.lon_deg, f.h_m);
    p += Eigen::Vector3d(6.0 * n01(rng), 6.0 * n01(rng), 12.0 * n01(rng));
    d.frame.toLlh(p, &f.lat_deg, &f.lon_deg, &f.h_m);  // the reported sd stays 1 m / 2 m
  }
  EstimatorOptions o = matchedOptions(d);
  o.gnss_noise_scale_time_s = 0.0;
  o.gnss_reanchor_step_gate = 0.0;  // plain: runs of gate failures re-anchor
  const SimRun plain = runSim(d, o);
  o.gnss_reanchor_step_gate = EstimatorOptions{}.gnss_reanchor_step_gate;
  o.gnss_noise_scale_time_s = 15.0;
  const SimRun scaled = runSim(d, o);
  const double rmse_plain = rmsePosition(d, plain.fused, after), rmse_scaled = rmsePosition(d, scaled.fused, after);
  std::printf("optimistic receiver (6 m stated as 1 m): RMSE %.2f m plain (%d resets, %d gated), %.2f m with the noise scale (%d resets, %d gated)\n",
              rmse_plain, static_cast<int>(plain.counters.resets), static_cast<int>(plain.counters.gnss_gated), rmse_scaled,
              static_cast<int>(scaled.counters.resets), static_cast<int>(scaled.counters.gnss_gated));
  EXPECT_LT(rmse_scaled, 0.5 * rmse_plain);
  EXPECT_LT(rmse_scaled, 10.0);  // the receiver: 6 / 6 / 12 m per axis, 14.7 m 3-D
  EXPECT_LE(scaled.counters.resets, plain.counters.resets);
  // The reported sigma grows with the learnt factor: the estimate is not overconfident.
  ASSERT_FALSE(scaled.fused.empty());
  EXPECT_GT(std::sqrt(scaled.fused.back().cov_p_m2(0, 0)), 1.0);
}

}  // namespace
}  // namespace rtfgo

namespace rtfgo {
namespace {

// A 50 s GNSS outage (longer than reanchor_outage_s). The evidence decides what
// follows, not the elapsed time: with the IMU as good as its noise model says, the
// first fix after it lies within the prediction's covariance and is fused as any
// other (no reset); with an IMU whose biases wander 100 times faster than the model
// says, the prediction is far outside its covariance, and the session starts cold at
// the first fixes instead of re-anchoring one fix onto a dead-reckoned velocity. Both
// are back on the truth within a few seconds (the first 15 s after the outage; later
// the IMU that is 100 times worse than modelled is still that).
struct OutageEnd {
  int cold = 0, reanchored = 0;
  double first_fused_after_s = std::numeric_limits<double>::infinity();
  double max_err_m = 0.0;
};

OutageEnd runOutage(const sim::SimData& d, const EstimatorOptions& o, TimeNs t_back) {
  const SimRun r = runSim(d, o);
  OutageEnd out;
  for (const UpdateSummary& u : r.summaries) {
    if (u.reset_reason.find("cold start") != std::string::npos) ++out.cold;
    if (u.reset_reason.find("re-anchored") != std::string::npos) ++out.reanchored;
  }
  for (const Estimate& e : r.fused) {
    if (e.t_ns < t_back) continue;
    out.first_fused_after_s = std::min(out.first_fused_after_s, nsToSeconds(e.t_ns - t_back));
    if (e.t_ns > t_back + 15 * kNsPerS) continue;
    out.max_err_m = std::max(out.max_err_m, (posInSim(d, e) - d.truthAt(e.t_ns).p_w_b).norm());
  }
  return out;
}

TEST(EstimatorSim, AfterALongOutageTheEvidenceDecides) {
  sim::SimOptions so = urbanDrive(21, 150.0);
  so.outages_s = {{50.0, 100.0}};
  const sim::SimData good = sim::simulate(so);
  const EstimatorOptions o = matchedOptions(good);
  ASSERT_LT(o.reanchor_outage_s, 50.0);
  const TimeNs t_back = good.imu.front().t_ns + 100 * kNsPerS;
  const OutageEnd g = runOutage(good, o, t_back);
  EXPECT_EQ(g.cold, 0);
  EXPECT_EQ(g.reanchored, 0);
  EXPECT_LE(g.first_fused_after_s, 1.5);  // the first fix after the outage
  EXPECT_LT(g.max_err_m, 8.0);

  so.imu_noise.accel_bias_rw_mps3_sqrthz *= 100.0;
  so.imu_noise.gyro_bias_rw_radps2_sqrthz *= 100.0;
  const sim::SimData bad = sim::simulate(so);
  const OutageEnd b = runOutage(bad, o, t_back);  // the estimator keeps the optimistic model
  EXPECT_EQ(b.cold, 1);
  EXPECT_EQ(b.reanchored, 0);
  EXPECT_LE(b.first_fused_after_s, 8.0);
  EXPECT_LT(b.max_err_m, 8.0);
  std::printf("after a 50 s outage: matched IMU fused after %.1f s (max error %.2f m); "
              "IMU 100x worse than modelled: %d cold start, fused after %.1f s (max error %.2f m)\n",
              g.first_fused_after_s, g.max_err_m, b.cold, b.first_fused_after_s, b.max_err_m);
}

// The simulator can put the Earth rate into the gyro: uncompensated, its horizontal
// part tilts the attitude (gravity leaks into the horizontal, error ~ g ω t³ / 6, ~3 m
// after 30 s); with earth_rotation on the estimator removes it.
TEST(EstimatorSim, EarthRotationCompensation) {
  sim::SimOptions so;
  so.motion = sim::Motion::kFigureEight;
  so.duration_s = 85.0;
  so.seed = 17;
  so.imu_errors = false;  // an ideal IMU: the Earth rate is the only error
  so.earth_rate = true;
  so.gnss_sigma_h_m = 0.05;
  so.gnss_sigma_v_m = 0.1;
  so.outages_s = {{50.0, 80.0}};
  sim::SimData d = sim::simulate(so);
  EstimatorOptions o = matchedOptions(d);
  o.imu.gyro_white_radps_sqrthz = 1e-4;
  o.imu.accel_white_mps2_sqrthz = 1e-3;
  o.imu.gyro_bias_rw_radps2_sqrthz = 1e-7;
  o.imu.accel_bias_rw_mps3_sqrthz = 1e-6;
  o.imu.gyro_bias_prior_radps = 1e-5;  // the estimator may not absorb the Earth rate as a bias
  o.imu.accel_bias_prior_mps2 = 1e-3;
  o.max_propagation_s = 40.0;
  o.reanchor_outage_s = 60.0;
  auto errorAtOutageEnd = [&](const EstimatorOptions& opt) {
    auto est = Estimator::create(opt);
    EXPECT_TRUE(est.ok());
    const TimeNs t_end = d.imu.front().t_ns + 79 * kNsPerS;
    std::size_t g = 0;
    for (const ImuSample& s : d.imu) {
      EXPECT_TRUE(est.value()->addImu(s).ok());
      for (; g < d.gnss.size() && d.gnss[g].t_ns <= s.t_ns; ++g) est.value()->addGnss(d.gnss[g]);
      if (s.t_ns >= t_end) {
        const Estimate e = est.value()->current(s.t_ns);
        EXPECT_EQ(e.status, EstimateStatus::kPropagating);
        return (posInSim(d, e) - d.truthAt(s.t_ns).p_w_b).norm();
      }
    }
    return std::numeric_limits<double>::infinity();
  };
  const double plain = errorAtOutageEnd(o);
  o.earth_rotation = true;
  const double comp = errorAtOutageEnd(o);
  std::printf("after 29 s without GNSS: %.3f m uncompensated, %.3f m with Earth-rate compensation\n", plain, comp);
  EXPECT_GT(plain, 1.0);
  EXPECT_LT(comp, 0.5 * plain);
}

// A smooth pull-away from a stop is as quiet for the IMU as standing: the urban
// drive at 2.4 m/s ramps 0 -> 2.4 m/s over [76, 84) s (0.3 m/s^2 on average, a
// quintic smoothstep from zero acceleration), |f| stays within 0.02 m/s^2 of g and
// the gyro is quiet (straight road). ZUPT must release as the vehicle pulls away: the old detector
// (quiet IMU + slow state + slow IMU prediction) kept firing once it had pinned the
// velocity at zero (0.3 m/s^2 is only 0.3 m/s after a 1 s node interval), which
// biased the along-track velocity by -0.16 m/s on average over [78, 84] s (seeds
// 1-8; -0.54 m/s for seed 2), against -0.00 m/s now and +0.06 m/s without ZUPT.
// And ZUPT must still hold the velocity at zero at the end of the stop [66, 76)
// (without ZUPT the GNSS noise leaves up to 0.3-0.4 m/s there).
TEST(EstimatorSim, ZuptReleasesOnASmoothPullAway) {
  double along_sum_mps = 0.0;
  int n_pull = 0;
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    sim::SimOptions so = urbanDrive(seed, 86.0);
    so.speed_mps = 2.4;
    const sim::SimData d = sim::simulate(so);
    EstimatorOptions o = matchedOptions(d);
    const SimRun r = runSim(d, o);
    const TimeNs t0 = d.imu.front().t_ns;
    int n_stop = 0;
    for (const Estimate& e : r.fused) {
      const double t = nsToSeconds(e.t_ns - t0);
      const Eigen::Vector3d v_true = d.truthAt(e.t_ns).v_w;
      if (t > 71.5 && t < 76.0) {
        EXPECT_LT(e.v_w.head<2>().norm(), 0.1) << "seed " << seed << " t " << t;
        ++n_stop;
      }
      if (t > 77.5 && t < 84.5) {
        along_sum_mps += (e.v_w - v_true).dot(v_true.normalized());
        ++n_pull;
      }
    }
    EXPECT_GE(n_stop, 4) << "seed " << seed;
  }
  ASSERT_GE(n_pull, 8 * 6);
  const double along_mean_mps = along_sum_mps / n_pull;
  std::printf("mean along-track velocity error while pulling away: %+.3f m/s\n", along_mean_mps);
  EXPECT_GT(along_mean_mps, -0.08);
}

}  // namespace
}  // namespace rtfgo

namespace rtfgo {
namespace {

// Batch refinement (batch_refine_cauchy_scale): a receiver that ramps away at 0.5 m/s
// for 15 s (a coasting receiver filter, as the M8T's, slowed down to stay inside the
// chi^2 gate), stating its usual 1 m. The Huber batch follows the ramp partly; the
// Cauchy re-solve of the whole trajectory sees the IMU disprove it and drops those
// fixes (the per-fix floor batch_refine_min_scale_m, 0.2 m, is below these 1 m sigmas).
// The price is efficiency on honest fixes: at c = 0.5 sigma (this simulator
// states true sigmas, gnss_cov_scale 1) the Cauchy weight of a 1-sigma residual is
// 0.2, batch RMSE on clean fixes +25 % (c 0.7: +13 %, c 1.0: +5 %; ramp 0.86 / 1.00 / 1.33 m).
TEST(EstimatorSim, BatchRefinementIgnoresADriftingReceiver) {
  const RampScenario sc = receiverRamp(31, 120.0, 50.0, 65.0, Eigen::Vector3d(0.4, 0.3, 0.0));
  const sim::SimData& d = sc.d;
  const sim::SimData& clean = sc.clean;
  const TimeNs t_a = sc.t_a, t_b = sc.t_b;
  auto rampRmse = [&](const sim::SimData& data, const SimRun& r) {
    double s = 0.0;
    int n = 0;
    for (const Estimate& e : r.finals) {
      if (e.t_ns < t_a || e.t_ns >= t_b + 5 * kNsPerS) continue;
      s += (posInSim(data, e) - data.truthAt(e.t_ns).p_w_b).squaredNorm();
      ++n;
    }
    return n ? std::sqrt(s / n) : std::numeric_limits<double>::infinity();
  };
  EstimatorOptions o = matchedOptions(d);
  o.lag_s = std::numeric_limits<double>::infinity();
  o.smoothing_latency = std::numeric_limits<int>::max();
  o.batch_refine_cauchy_scale = 0.0;
  const SimRun huber = runSim(d, o);
  const SimRun huber_clean = runSim(clean, o);
  o.batch_refine_cauchy_scale = 0.5;
  const SimRun refined = runSim(d, o);
  const SimRun refined_clean = runSim(clean, o);
  EXPECT_EQ(huber.counters.refinements, 0);
  EXPECT_GE(refined.counters.refinements, 1);
  EXPECT_EQ(refined.counters.refinements_failed, 0);
  const double e_huber = rampRmse(d, huber), e_refined = rampRmse(d, refined);
  const double c_huber = rmsePosition(clean, huber_clean.finals), c_refined = rmsePosition(clean, refined_clean.finals);
  std::printf("0.5 m/s receiver ramp, batch: RMSE over the ramp %.2f m Huber, %.2f m refined; clean fixes %.3f / %.3f m\n",
              e_huber, e_refined, c_huber, c_refined);
  EXPECT_LT(e_refined, 0.5 * e_huber);
  EXPECT_LT(c_refined, 1.4 * c_huber);
  // A per-fix floor on the scale far above the ramp (100 m) leaves nothing to cut.
  o.batch_refine_min_scale_m = 100.0;
  EXPECT_GT(rampRmse(d, runSim(d, o)), 0.8 * e_huber);
  o.batch_refine_min_scale_m = EstimatorOptions{}.batch_refine_min_scale_m;
  // No robust loss configured: none in the refinement either.
  o.gnss_loss = RobustLoss::kNone;
  EXPECT_EQ(runSim(d, o).counters.refinements, 0);
  o.gnss_loss = RobustLoss::kHuber;
  // Fixed lag: no refinement (its window cannot revisit what it marginalized).
  o.lag_s = 10.0;
  o.smoothing_latency = 0;
  EXPECT_EQ(runSim(d, o).counters.refinements, 0);
}

// Real time: a receiver that ramps away at 1.5 m/s for a minute and snaps back (the
// M8T's habit on UrbanNav; slow enough to pass the chi^2 gate fix by fix) outvotes the
// IMU inside a 10 s Huber window. The robust window keeps the minutes before the ramp
// and re-solves with the Cauchy loss, so the IMU trajectory wins. Honest fixes are
// rarely disputed, and when they are the per-fix floor of 5 m leaves their metre-level
// residuals alone.
TEST(EstimatorSim, RobustWindowResistsAReceiverRampInRealTime) {
  const RampScenario sc = receiverRamp(37, 330.0, 120.0, 180.0, Eigen::Vector3d(1.2, 0.9, 0.0));
  const sim::SimData& d = sc.d;
  const sim::SimData& clean = sc.clean;
  const TimeNs t0 = d.imu.front().t_ns;
  const TimeNs t_a = sc.t_a, t_b = sc.t_b;
  auto rmse = [](const sim::SimData& data, const std::vector<Estimate>& est, TimeNs a, TimeNs b) {
    double s = 0.0;
    int n = 0;
    for (const Estimate& e : est) {
      if (e.t_ns < a || e.t_ns >= b) continue;
      s += (posInSim(data, e) - data.truthAt(e.t_ns).p_w_b).squaredNorm();
      ++n;
    }
    return n ? std::sqrt(s / n) : std::numeric_limits<double>::infinity();
  };
  EstimatorOptions on = matchedOptions(d);
  on.nhc = true;  // a car, as the default config: the simulated drive does not slip sideways
  // A 60 s robust window (default 200 s), so that this run sees it fill, marginalize
  // ramp fixes with their Cauchy weight, and drop back to the lag once they have left.
  on.robust_window_s = 60.0;
  EstimatorOptions off = on;
  off.robust_window_s = 0.0;
  const SimRun r_on = runSim(d, on), r_off = runSim(d, off);
  const SimRun c_on = runSim(clean, on), c_off = runSim(clean, off);
  const TimeNs t_end = t_b + 30 * kNsPerS, t_last = d.imu.back().t_ns;
  const double e_on = rmse(d, r_on.fused, t_a, t_end), e_off = rmse(d, r_off.fused, t_a, t_end);
  const double f_on = rmse(d, r_on.finals, t_a, t_end);
  const double k_on = rmse(clean, c_on.fused, t0, t_last), k_off = rmse(clean, c_off.fused, t0, t_last);
  std::printf("receiver ramp, real time: RMSE over ramp + 30 s %.2f m robust window (finals %.2f m), %.2f m plain lag; "
              "clean %.3f / %.3f m; robust updates %lld ramp, %lld clean\n",
              e_on, f_on, e_off, k_on, k_off, static_cast<long long>(r_on.counters.robust_window_updates),
              static_cast<long long>(c_on.counters.robust_window_updates));
  EXPECT_EQ(r_off.counters.robust_window_updates, 0);
  EXPECT_GT(r_on.counters.robust_window_updates, 0);
  EXPECT_LT(e_on, 0.5 * e_off);
  // The states that left the window are no worse than the real-time ones: the ramp did
  // not come back through the marginalization prior.
  EXPECT_LT(f_on, e_on);
  EXPECT_LT(k_on, 1.2 * k_off);
  // Honest fixes (true sigmas) are rarely disputed at p = 0.999: the window stays short.
  EXPECT_LT(c_on.counters.robust_window_updates, static_cast<std::int64_t>(c_on.summaries.size() / 20));
  // While active the window is held beyond the lag (window sizes in nodes, one per
  // GNSS epoch here), every such update says so, and at the end it is back to the lag.
  const double nodes_per_s = d.options.gnss_rate_hz;
  double held_s = 0.0;
  for (const UpdateSummary& u : r_on.summaries) {
    if (!u.robust_window) continue;
    EXPECT_TRUE(u.refine_applied);
    held_s = std::max(held_s, u.window_size / nodes_per_s);
  }
  EXPECT_GT(held_s, 0.8 * on.robust_window_s);
  ASSERT_FALSE(r_on.summaries.empty());
  EXPECT_FALSE(r_on.summaries.back().robust_window);
  EXPECT_LE(r_on.summaries.back().window_size / nodes_per_s, on.lag_s + 2.0);
  // No robust loss configured, or a batch: no robust window.
  EstimatorOptions none = on;
  none.gnss_loss = RobustLoss::kNone;
  EXPECT_EQ(runSim(d, none).counters.robust_window_updates, 0);
  EstimatorOptions batch = on;
  batch.lag_s = std::numeric_limits<double>::infinity();
  batch.smoothing_latency = std::numeric_limits<int>::max();
  EXPECT_EQ(runSim(d, batch).counters.robust_window_updates, 0);
}

}  // namespace
}  // namespace rtfgo

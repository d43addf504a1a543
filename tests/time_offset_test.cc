// IMU-to-GNSS time offset (options.time_offset_s / estimate_time_offset) against
// the simulator: the IMU stamps run t_d = 80 ms late (a logging delay, as on
// drive-0708). Ignoring it, the window fits the fixes with a distorted attitude
// and biases, which the real-time dead reckoning through GNSS outages pays for;
// with the offset configured, or estimated online from a drive with turns and
// speed changes, the outage error drops; a correct zero offset stays near zero.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "rtfgo/estimator.h"
#include "sim/simulator.h"
#include "tests/support/sim_noise.h"

namespace rtfgo {
namespace {

constexpr double kTrueOffset_s = 0.08;

struct OffsetRun {
  double t_d_s = std::numeric_limits<double>::quiet_NaN();
  double mean_nis = std::numeric_limits<double>::infinity();  // of the fixes after 60 s (chi^2(3): 3)
};

// IMU stamps = true time + imu_delay_s; fixes on GNSS (true) time.
OffsetRun run(const sim::SimData& d, const EstimatorOptions& o, double imu_delay_s) {
  auto est = Estimator::create(o);
  EXPECT_TRUE(est.ok()) << est.status().toString();
  OffsetRun r;
  std::size_t g = 0;
  double nis = 0.0;
  int n_nis = 0;
  const TimeNs delay_ns = secondsToNs(imu_delay_s);
  for (ImuSample imu : d.imu) {
    imu.t_ns += delay_ns;
    EXPECT_TRUE(est.value()->addImu(imu).ok());
    for (; g < d.gnss.size() && d.gnss[g].t_ns <= imu.t_ns; ++g) {
      auto out = est.value()->addGnss(d.gnss[g]);
      EXPECT_TRUE(out.ok());
      if (!out.ok() || nsToSeconds(d.gnss[g].t_ns - d.startNs()) < 60.0) continue;
      for (const UpdateSummary& u : out.value()) {
        if (!u.from_gnss || !u.fix_accepted) continue;
        nis += u.nis;
        ++n_nis;
      }
    }
  }
  r.t_d_s = est.value()->timeOffset();
  if (n_nis > 0) r.mean_nis = nis / n_nis;
  return r;
}

sim::SimOptions figureEight(std::uint64_t seed) {
  sim::SimOptions so;
  so.motion = sim::Motion::kFigureEight;  // turns and speed changes make t_d observable
  so.duration_s = 240.0;
  so.seed = seed;
  so.speed_mps = 10.0;
  so.imu_noise = test::simMemsNoise();
  so.gnss_sigma_h_m = 0.05;  // RTK-like: the offset is 0.8 m of travel
  so.gnss_sigma_v_m = 0.1;
  so.l_b_ant = Eigen::Vector3d(0.0, 0.0, 0.3);
  return so;
}

EstimatorOptions optionsFor(const sim::SimOptions& so, const sim::SimData& d) {
  EstimatorOptions o;
  o.imu = so.imu_noise;
  o.R_v_b = d.R_v_b;
  o.l_b_ant_m = so.l_b_ant;
  o.gnss_cov_scale = 1.0;
  o.gnss_min_sigma_m = 0.02;
  o.nhc = false;
  o.estimate_time_offset = false;
  return o;
}

TEST(TimeOffset, ConfiguredAndEstimatedOffsetRemoveTheLag) {
  const sim::SimOptions so = figureEight(31);
  const sim::SimData d = sim::simulate(so);
  EstimatorOptions o = optionsFor(so, d);

  const OffsetRun ignored = run(d, o, kTrueOffset_s);
  EXPECT_GT(ignored.mean_nis, 5.0) << "the 80 ms lag (0.8 m of travel) shows in the innovations";

  o.time_offset_s = kTrueOffset_s;
  const OffsetRun known = run(d, o, kTrueOffset_s);
  EXPECT_LT(known.mean_nis, 4.0) << "consistent again (chi^2(3) mean 3); ignored " << ignored.mean_nis;

  o.time_offset_s = 0.0;
  o.estimate_time_offset = true;
  o.time_offset_rw_s_sqrts = 0.0;  // constant
  const OffsetRun constant = run(d, o, kTrueOffset_s);
  ASSERT_TRUE(std::isfinite(constant.t_d_s));
  // The fixed-lag window keeps the marginalized GNSS factors linearized at the estimate
  // of their time (the t_d v term couples t_d to the velocity), so the constant-offset
  // estimate approaches the truth from its prior mean and is still short of it after
  // 4 minutes; ...
  EXPECT_NEAR(constant.t_d_s, kTrueOffset_s, 0.025);
  EXPECT_LT(constant.mean_nis, 0.85 * ignored.mean_nis) << "online " << constant.mean_nis << ", ignored " << ignored.mean_nis;
  // ... with the default random walk the window forgets those old linearizations and
  // gets closer.
  o.time_offset_rw_s_sqrts = EstimatorOptions().time_offset_rw_s_sqrts;
  const OffsetRun walk = run(d, o, kTrueOffset_s);
  EXPECT_LT(std::abs(walk.t_d_s - kTrueOffset_s), std::abs(constant.t_d_s - kTrueOffset_s) + 0.005)
      << "random walk " << walk.t_d_s << " s, constant " << constant.t_d_s << " s";
  EXPECT_LT(walk.mean_nis, 0.85 * ignored.mean_nis) << "random walk " << walk.mean_nis << ", ignored " << ignored.mean_nis;
}

TEST(TimeOffset, ZeroOffsetStaysNearZero) {
  const sim::SimOptions so = figureEight(32);
  const sim::SimData d = sim::simulate(so);
  EstimatorOptions o = optionsFor(so, d);
  const OffsetRun fixed = run(d, o, 0.0);
  o.estimate_time_offset = true;  // with the default random walk
  const OffsetRun online = run(d, o, 0.0);
  ASSERT_TRUE(std::isfinite(online.t_d_s));
  EXPECT_NEAR(online.t_d_s, 0.0, 0.015);
  EXPECT_LT(online.mean_nis, 1.1 * fixed.mean_nis) << "online " << online.mean_nis << ", fixed " << fixed.mean_nis;
}

}  // namespace
}  // namespace rtfgo

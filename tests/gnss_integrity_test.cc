// The output covariance against a receiver whose error persists from fix to fix (a
// slowly varying bias of several metres, reported honestly in each fix's covariance):
// the smoother, weighing its fixes as independent, claims far less error than it has
// unless the output keeps the receiver's share (output_consider_gnss_error).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>

#include "rtfgo/estimator.h"
#include "sim/simulator.h"
#include "tests/support/sim_noise.h"

namespace rtfgo {
namespace {

constexpr double kMisleadingNees = 11.34;  // chi2(3, 0.99)

// A 240 s urban drive; every fix carries bias(t) = (3 sin(2πt/170), 3 cos(2πt/230),
// 5 sin(2πt/310)) m on top of the simulator's white noise, and reports the white
// variance plus the bias's (A²/2 per axis).
sim::SimData biasedDrive(std::uint64_t seed) {
  sim::SimOptions so;
  so.motion = sim::Motion::kUrbanDrive;
  so.duration_s = 240.0;
  so.seed = seed;
  so.imu_noise = test::simMemsNoise();
  sim::SimData d = sim::simulate(so);
  const TimeNs t0 = d.imu.front().t_ns;
  const Eigen::Vector3d amp(3.0, 3.0, 5.0);
  for (GnssFix& f : d.gnss) {
    const double t = nsToSeconds(f.t_ns - t0);
    const Eigen::Vector3d b(amp.x() * std::sin(2 * M_PI * t / 170.0), amp.y() * std::cos(2 * M_PI * t / 230.0),
                            amp.z() * std::sin(2 * M_PI * t / 310.0));
    Eigen::Vector3d p = d.frame.toEnu(f.lat_deg, f.lon_deg, f.h_m);
    d.frame.toLlh(p + b, &f.lat_deg, &f.lon_deg, &f.h_m);
    f.cov_enu_m2.diagonal() += 0.5 * amp.cwiseProduct(amp);
  }
  return d;
}

// % of the fused real-time estimates after the first 30 s whose NEES (per axis, as
// the evaluator scores it) exceeds chi2(3, 0.99).
double misleadingPct(const sim::SimData& d, bool consider) {
  EstimatorOptions o;
  o.imu = d.options.imu_noise;
  o.l_b_ant_m = d.options.l_b_ant;
  o.R_v_b = d.R_v_b;
  o.nhc = false;
  o.output_consider_gnss_error = consider;
  auto est = Estimator::create(o);
  EXPECT_TRUE(est.ok());
  std::size_t g = 0;
  int n = 0, misleading = 0;
  const TimeNs t_skip = d.imu.front().t_ns + 30 * kNsPerS;
  for (const ImuSample& s : d.imu) {
    EXPECT_TRUE(est.value()->addImu(s).ok());
    for (; g < d.gnss.size() && d.gnss[g].t_ns <= s.t_ns; ++g) {
      EXPECT_TRUE(est.value()->addGnss(d.gnss[g]).ok());
      const Estimate e = est.value()->current(d.gnss[g].t_ns);
      if (e.status != EstimateStatus::kFused || e.t_ns < t_skip) continue;
      const Eigen::Vector3d err = d.frame.toEnu(e.lat_deg, e.lon_deg, e.h_m) - d.truthAt(e.t_ns).p_w_b;
      const double nees = err.cwiseQuotient(e.cov_p_m2.diagonal().cwiseSqrt()).squaredNorm();
      ++n;
      if (nees > kMisleadingNees) ++misleading;
    }
  }
  EXPECT_GT(n, 150);
  return n ? 100.0 * misleading / n : 100.0;
}

TEST(GnssIntegrity, AConsiderTermCoversAPersistentReceiverError) {
  for (std::uint64_t seed : {3u, 4u}) {
    const sim::SimData d = biasedDrive(seed);
    const double without = misleadingPct(d, false);
    const double with = misleadingPct(d, true);
    RecordProperty("misleading_pct_seed" + std::to_string(seed), std::to_string(without) + " -> " + std::to_string(with));
    EXPECT_GT(without, 20.0) << "seed " << seed;  // the smoother alone is misleading
    EXPECT_LE(with, 5.0) << "seed " << seed;
  }
}

// A 40 m receiver jump for 5 s in the middle of a clean drive: the fixes around it
// disagree with the state, the estimates say so (degraded) for EstimateIntegrity::
// kDegradedHold_s after the last of them and not elsewhere; the protection levels
// follow the claimed covariance and bound the error of every fused estimate.
TEST(GnssIntegrity, DegradedWhileFixesDisagreeAndProtectionLevelsBoundTheError) {
  sim::SimOptions so;
  so.motion = sim::Motion::kUrbanDrive;
  so.duration_s = 120.0;
  so.seed = 5;
  so.imu_noise = test::simMemsNoise();
  sim::SimData d = sim::simulate(so);
  const TimeNs t0 = d.imu.front().t_ns;
  const TimeNs jump_a = t0 + 60 * kNsPerS, jump_b = t0 + 65 * kNsPerS;
  for (GnssFix& f : d.gnss) {
    if (f.t_ns < jump_a || f.t_ns >= jump_b) continue;
    const Eigen::Vector3d p = d.frame.toEnu(f.lat_deg, f.lon_deg, f.h_m) + Eigen::Vector3d(40.0, 0.0, 0.0);
    d.frame.toLlh(p, &f.lat_deg, &f.lon_deg, &f.h_m);
  }
  EstimatorOptions o;
  o.imu = d.options.imu_noise;
  o.l_b_ant_m = d.options.l_b_ant;
  o.R_v_b = d.R_v_b;
  o.nhc = false;
  auto est = Estimator::create(o);
  ASSERT_TRUE(est.ok());
  std::size_t g = 0;
  int degraded_in = 0, degraded_out = 0, degraded_before = 0, checked = 0;
  const TimeNs hold = secondsToNs(EstimateIntegrity::kDegradedHold_s);
  for (const ImuSample& s : d.imu) {
    ASSERT_TRUE(est.value()->addImu(s).ok());
    for (; g < d.gnss.size() && d.gnss[g].t_ns <= s.t_ns; ++g) {
      ASSERT_TRUE(est.value()->addGnss(d.gnss[g]).ok());
      const Estimate e = est.value()->current(d.gnss[g].t_ns);
      if (!(e.status == EstimateStatus::kFused || e.status == EstimateStatus::kPropagating) || e.t_ns < t0 + 20 * kNsPerS)
        continue;
      const bool in = e.t_ns >= jump_a && e.t_ns < jump_b;
      if (in && e.integrity.degraded) ++degraded_in;
      if (e.t_ns > jump_b + hold && e.integrity.degraded) ++degraded_out;
      if (e.t_ns < jump_a && e.integrity.degraded) ++degraded_before;
      const Eigen::Matrix3d& P = e.cov_p_m2;
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(P.topLeftCorner<2, 2>());
      EXPECT_NEAR(e.integrity.protection_v_m, 5.33 * std::sqrt(P(2, 2)), 1e-9);
      EXPECT_NEAR(e.integrity.protection_h_m, 6.0 * std::sqrt(eig.eigenvalues().maxCoeff()), 1e-6);
      const Eigen::Vector3d err = d.frame.toEnu(e.lat_deg, e.lon_deg, e.h_m) - d.truthAt(e.t_ns).p_w_b;
      if (!in) {
        EXPECT_LT(err.head<2>().norm(), e.integrity.protection_h_m) << nsToSeconds(e.t_ns - t0);
        EXPECT_LT(std::abs(err.z()), e.integrity.protection_v_m) << nsToSeconds(e.t_ns - t0);
        ++checked;
      }
    }
  }
  // The states released later (final) carry the flag of their own time, not of the
  // release: none before the jump, some inside it.
  est.value()->finish();
  int final_before = 0, final_in = 0;
  for (const Estimate& e : est.value()->finalStates()) {
    if (e.t_ns < jump_a && e.integrity.degraded) ++final_before;
    if (e.t_ns >= jump_a && e.t_ns < jump_b && e.integrity.degraded) ++final_in;
  }
  EXPECT_EQ(final_before, 0);
  EXPECT_GE(final_in, 4);
  EXPECT_GE(degraded_in, 4);   // the jumped fixes are disputed as they come
  EXPECT_EQ(degraded_out, 0);  // and the flag clears once the fixes agree again
  EXPECT_EQ(degraded_before, 0);  // the clean drive before the jump is not flagged
  EXPECT_GT(checked, 80);
}

}  // namespace
}  // namespace rtfgo

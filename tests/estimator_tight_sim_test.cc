// Tightly coupled GNSS on the simulator (sim/satellites.h): the simulated
// pseudoranges and range rates agree with the factors' model at the truth, the
// single-epoch solution finds the antenna, and in an urban canyon where only three
// satellites are seen (no fix exists) the tightly coupled estimate beats the loosely
// coupled one, which only has the IMU there.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "estimator/factors/pseudorange_factor.h"
#include "estimator/factors/range_rate_factor.h"
#include "estimator/gnss_snapshot.h"
#include "rtfgo/estimator.h"
#include "sim/satellites.h"
#include "sim/simulator.h"
#include "tests/support/sim_noise.h"

namespace rtfgo {
namespace {

sim::SimData drive(std::uint64_t seed, double duration_s, std::vector<std::pair<double, double>> outages_s = {}) {
  sim::SimOptions so;
  so.motion = sim::Motion::kUrbanDrive;
  so.duration_s = duration_s;
  so.seed = seed;
  so.imu_noise = test::simMemsNoise();
  so.gnss_sigma_h_m = 1.5;
  so.gnss_sigma_v_m = 3.0;
  so.outages_s = std::move(outages_s);
  return sim::simulate(so);
}

TEST(SatelliteSim, MeasurementsMatchTheFactorModelAtTheTruth) {
  const sim::SimData d = drive(1, 60.0);
  sim::SatelliteSimOptions so;
  so.beidou = true;
  const std::vector<sim::SatelliteEpochTruth> epochs = sim::simulateSatellites(d, so);
  ASSERT_GT(epochs.size(), 50u);
  double pr2 = 0.0, rr2 = 0.0, snap_err = 0.0;
  int pr_rows = 0, rr_rows = 0, solved = 0;
  for (const sim::SatelliteEpochTruth& ep : epochs) {
    ASSERT_GE(ep.sats.size(), 8u);
    const sim::TruthState x = d.truthExactAt(ep.t_ns);
    const double pose[kPoseSize] = {x.p_w_b.x(), x.p_w_b.y(), x.p_w_b.z(), x.q_w_b.x(),
                                    x.q_w_b.y(), x.q_w_b.z(), x.q_w_b.w()};
    const double sb[kSpeedBiasSize] = {x.v_w.x(), x.v_w.y(), x.v_w.z(), 0, 0, 0, 0, 0, 0};
    std::vector<PseudorangeRow> pr;
    std::vector<RangeRateRow> rr;
    for (const gnss::SatelliteMeasurement& s : ep.sats) {
      pr.push_back(
          {d.frame.fromEcef(s.p_e_sat_m), correctedPseudorange(s), s.sigma_pr_m, static_cast<int>(s.sat.system)});
      rr.push_back({d.frame.fromEcef(s.p_e_sat_m), d.frame.R_w_e() * s.v_e_sat_mps,
                    s.range_rate_mps - s.sagnac_rate_mps + s.sat_clock_drift_mps, s.sigma_rr_mps});
    }
    // The body rate at the epoch for the lever-arm velocity term.
    const TimeNs dt = 1'000'000;
    const sim::TruthState xa = d.truthExactAt(ep.t_ns - dt), xb = d.truthExactAt(ep.t_ns + dt);
    const Eigen::AngleAxisd dq(xa.q_w_b.conjugate() * xb.q_w_b);
    const Eigen::Vector3d w_b = dq.axis() * dq.angle() / 2e-3;
    const PseudorangeFactor fp(pr, d.options.l_b_ant);
    const RangeRateFactor fr(rr, d.options.l_b_ant, w_b);
    Eigen::VectorXd r(fp.num_residuals()), q(fr.num_residuals());
    const double* pp[] = {pose};
    const double* pq[] = {pose, sb};
    ASSERT_TRUE(fp.Evaluate(pp, r.data(), nullptr));
    ASSERT_TRUE(fr.Evaluate(pq, q.data(), nullptr));
    pr2 += r.squaredNorm();
    pr_rows += r.size();
    rr2 += q.squaredNorm();
    rr_rows += q.size();
    const std::optional<SnapshotFix> s = solveSnapshot(ep.sats);
    if (s) {
      ++solved;
      snap_err += (s->p_e_m - ep.p_e_ant_m).norm();
    }
  }
  // White noise of the stated σ: the whitened residuals have unit variance.
  std::printf("pseudorange rms %.3f, range rate rms %.3f, snapshot mean error %.2f m (%d solved)\n",
              std::sqrt(pr2 / pr_rows), std::sqrt(rr2 / rr_rows), snap_err / std::max(solved, 1), solved);
  EXPECT_NEAR(std::sqrt(pr2 / pr_rows), 1.0, 0.1);
  EXPECT_NEAR(std::sqrt(rr2 / rr_rows), 1.0, 0.1);
  EXPECT_GE(solved, static_cast<int>(epochs.size()) * 95 / 100);
  EXPECT_LT(snap_err / std::max(solved, 1), 6.0);
}

struct Score {
  double rmse_h_m = std::numeric_limits<double>::infinity();
  int epochs = 0, missing = 0;
};

// Real-time horizontal error on the 1 Hz grid over [from_s, to_s).
template <class Feed>
Score runRealTime(const sim::SimData& d, const EstimatorOptions& o, double from_s, double to_s, Feed feed) {
  Score sc;
  auto est = Estimator::create(o);
  EXPECT_TRUE(est.ok());
  if (!est.ok()) return sc;
  const TimeNs t0 = d.imu.front().t_ns;
  TimeNs next_grid = t0 + secondsToNs(1.0);
  double s2 = 0.0;
  for (const ImuSample& s : d.imu) {
    EXPECT_TRUE(est.value()->addImu(s).ok());
    feed(*est.value(), s.t_ns);
    if (s.t_ns < next_grid) continue;
    next_grid += secondsToNs(1.0);
    const double t = nsToSeconds(s.t_ns - t0);
    if (t < from_s || t >= to_s) continue;
    const Estimate e = est.value()->current(s.t_ns);
    if (e.status != EstimateStatus::kFused && e.status != EstimateStatus::kPropagating) {
      ++sc.missing;
      continue;
    }
    const Eigen::Vector3d err = d.frame.toEnu(e.lat_deg, e.lon_deg, e.h_m) - d.truthAt(e.t_ns).p_w_b;
    s2 += err.head<2>().squaredNorm();
    ++sc.epochs;
  }
  if (sc.epochs > 0) sc.rmse_h_m = std::sqrt(s2 / sc.epochs);
  return sc;
}

EstimatorOptions optionsFor(const sim::SimData& d) {
  EstimatorOptions o;  // the defaults = config/estimator.json
  o.imu = d.options.imu_noise;
  o.l_b_ant_m = d.options.l_b_ant;
  o.R_v_b = d.R_v_b;
  return o;
}

// 60 s in a canyon with three GPS satellites in view: no fix (the loosely coupled
// input has an outage there), two pseudorange rows and two range-rate rows per epoch.
// The loosely coupled estimate stops after its propagation cap; allowed to propagate
// through the whole canyon, the IMU alone drifts. The tightly coupled one stays
// available and near the truth.
TEST(EstimatorTight, ThreeSatellitesInACanyonBeatTheImuAlone) {
  const std::pair<double, double> canyon = {60.0, 120.0};
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const sim::SimData d = drive(seed, 150.0, {canyon});
    sim::SatelliteSimOptions so;
    so.seed = seed;
    so.canyon_s = {canyon};
    so.max_visible = 3;
    const std::vector<sim::SatelliteEpochTruth> epochs = sim::simulateSatellites(d, so);
    const EstimatorOptions o = optionsFor(d);
    auto loosely = [&](const EstimatorOptions& opt) {
      std::size_t g = 0;
      return runRealTime(d, opt, canyon.first, canyon.second, [&](Estimator& est, TimeNs t) {
        for (; g < d.gnss.size() && d.gnss[g].t_ns <= t; ++g) EXPECT_TRUE(est.addGnss(d.gnss[g]).ok());
      });
    };
    const Score loose = loosely(o);
    EstimatorOptions o_imu = o;
    o_imu.max_propagation_s = 100.0;
    const Score imu_only = loosely(o_imu);
    std::size_t k = 0;
    const Score tight = runRealTime(d, o, canyon.first, canyon.second, [&](Estimator& est, TimeNs t) {
      for (; k < epochs.size() && epochs[k].t_ns <= t; ++k) {
        const auto r = est.addSatellites(gnss::SatelliteEpoch{epochs[k].t_ns, epochs[k].sats});
        EXPECT_TRUE(r.ok()) << r.status().message();
      }
    });
    std::printf(
        "seed %llu canyon, horizontal RMSE: loosely coupled %.2f m (%d epochs, %d missing), IMU through "
        "the canyon %.2f m (%d, %d), tightly coupled %.2f m (%d, %d)\n",
        static_cast<unsigned long long>(seed), loose.rmse_h_m, loose.epochs, loose.missing, imu_only.rmse_h_m,
        imu_only.epochs, imu_only.missing, tight.rmse_h_m, tight.epochs, tight.missing);
    EXPECT_GT(loose.missing, 40);
    EXPECT_EQ(tight.missing, 0);
    EXPECT_LT(tight.rmse_h_m, 2.0);
    EXPECT_LT(tight.rmse_h_m, 0.2 * imu_only.rmse_h_m);
  }
}

// NLOS: in a canyon of six satellites (GPS + BeiDou), runs of 5 s where a
// satellite's pseudorange carries +20..150 m start at 3 % of the satellite epochs.
// The per-satellite screen must keep the estimate near the truth and its
// covariance honest (NEES above χ²(3, 0.99) in at most 5 % of the epochs).
TEST(EstimatorTight, NlosBiasesAreScreenedAndTheCovarianceCoversTheError) {
  for (std::uint64_t seed : {1u, 2u}) {
    const sim::SimData d = drive(seed, 200.0);
    sim::SatelliteSimOptions so;
    so.seed = seed;
    so.beidou = true;
    so.canyon_s = {{40.0, 200.0}};
    so.max_visible = 6;
    so.nlos_prob = 0.03;
    const std::vector<sim::SatelliteEpochTruth> epochs = sim::simulateSatellites(d, so);
    int nlos = 0;
    auto est = Estimator::create(optionsFor(d));
    ASSERT_TRUE(est.ok());
    std::size_t k = 0;
    const TimeNs t0 = d.imu.front().t_ns;
    TimeNs next_grid = t0 + secondsToNs(1.0);
    double s2 = 0.0, max_m = 0.0;
    int n = 0, mis = 0, excluded = 0;
    for (const ImuSample& s : d.imu) {
      ASSERT_TRUE(est.value()->addImu(s).ok());
      for (; k < epochs.size() && epochs[k].t_ns <= s.t_ns; ++k) {
        for (double b : epochs[k].nlos_bias_m) nlos += b > 0.0;
        const auto r = est.value()->addSatellites(gnss::SatelliteEpoch{epochs[k].t_ns, epochs[k].sats});
        ASSERT_TRUE(r.ok());
        for (const UpdateSummary& u : r.value()) excluded += u.satellites_excluded;
      }
      if (s.t_ns < next_grid) continue;
      next_grid += secondsToNs(1.0);
      if (nsToSeconds(s.t_ns - t0) < 40.0) continue;
      const Estimate e = est.value()->current(s.t_ns);
      ASSERT_TRUE(e.status == EstimateStatus::kFused || e.status == EstimateStatus::kPropagating);
      const Eigen::Vector3d err = d.frame.toEnu(e.lat_deg, e.lon_deg, e.h_m) - d.truthAt(e.t_ns).p_w_b;
      s2 += err.squaredNorm();
      max_m = std::max(max_m, err.norm());
      ++n;
      if (err.cwiseQuotient(e.cov_p_m2.diagonal().cwiseSqrt()).squaredNorm() > 11.34) ++mis;
    }
    const double rmse = std::sqrt(s2 / std::max(n, 1));
    std::printf(
        "seed %llu NLOS canyon: %d NLOS satellite epochs, %d exclusions, 3D RMSE %.2f m, max %.2f m, "
        "misleading %.1f %%\n",
        static_cast<unsigned long long>(seed), nlos, excluded, rmse, max_m, 100.0 * mis / std::max(n, 1));
    EXPECT_GT(nlos, 50);
    EXPECT_GT(excluded, nlos / 2);  // the screen caught most NLOS satellite epochs
    EXPECT_LT(rmse, 3.0);
    EXPECT_LT(max_m, 10.0);
    EXPECT_LE(100.0 * mis / std::max(n, 1), 5.0);
  }
}

// Bad satellite epochs are refused with a reason and change nothing.
TEST(EstimatorTight, BadSatelliteEpochsAreRefused) {
  const sim::SimData d = drive(1, 20.0);
  const std::vector<sim::SatelliteEpochTruth> epochs = sim::simulateSatellites(d, sim::SatelliteSimOptions{});
  auto est = Estimator::create(optionsFor(d));
  ASSERT_TRUE(est.ok());
  gnss::SatelliteEpoch good{epochs[3].t_ns, epochs[3].sats};
  auto bad = good;
  bad.sats[0].pseudorange_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(est.value()->addSatellites(bad).status().code(), StatusCode::kInvalidArgument);
  bad = good;
  bad.sats[1].sigma_pr_m = 0.0;
  EXPECT_EQ(est.value()->addSatellites(bad).status().code(), StatusCode::kInvalidArgument);
  bad = good;
  bad.sats[2].sat = bad.sats[0].sat;
  EXPECT_EQ(est.value()->addSatellites(bad).status().code(), StatusCode::kInvalidArgument);
  bad = good;
  bad.sats[0].p_e_sat_m.x() = std::numeric_limits<double>::infinity();
  EXPECT_EQ(est.value()->addSatellites(bad).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(est.value()->counters().gnss_rejected_input, 4);
  ASSERT_TRUE(est.value()->addSatellites(good).ok());
  gnss::SatelliteEpoch older{epochs[2].t_ns, epochs[2].sats};
  EXPECT_EQ(est.value()->addSatellites(older).status().code(), StatusCode::kOutOfOrder);
  EXPECT_EQ(est.value()->addSatellites(good).status().code(), StatusCode::kOutOfOrder);
  gnss::SatelliteEpoch empty{epochs[4].t_ns, {}};
  EXPECT_TRUE(est.value()->addSatellites(empty).ok());  // an epoch with no satellite is valid: nothing seen
}

// After 90 s without any satellite the IMU-only state is tens of metres off; when
// the sky comes back the satellites must win within a few epochs, whether the
// screen accepts them against the grown covariance or the session starts again.
TEST(EstimatorTight, RecoversAfterALongBlackout) {
  for (std::uint64_t seed : {1u, 2u}) {
    const sim::SimData d = drive(seed, 220.0);
    sim::SatelliteSimOptions so;
    so.seed = seed;
    so.canyon_s = {{60.0, 150.0}};
    so.max_visible = 0;
    const std::vector<sim::SatelliteEpochTruth> epochs = sim::simulateSatellites(d, so);
    const Score after =
        runRealTime(d, optionsFor(d), 165.0, 220.0, [&, k = std::size_t{0}](Estimator& est, TimeNs t) mutable {
          for (; k < epochs.size() && epochs[k].t_ns <= t; ++k) {
            ASSERT_TRUE(est.addSatellites(gnss::SatelliteEpoch{epochs[k].t_ns, epochs[k].sats}).ok());
          }
        });
    std::printf("seed %llu, 15 s after a 90 s blackout: horizontal RMSE %.2f m (%d epochs, %d missing)\n",
                static_cast<unsigned long long>(seed), after.rmse_h_m, after.epochs, after.missing);
    EXPECT_EQ(after.missing, 0);
    EXPECT_LT(after.rmse_h_m, 3.0);
  }
}

}  // namespace
}  // namespace rtfgo

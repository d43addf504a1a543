// Bad input never crashes, gets a clear Status, and loses nothing: a stream with
// bad samples mixed in gives exactly the same estimates as the clean stream.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "rtfgo/estimator.h"
#include "sim/simulator.h"

namespace rtfgo {
namespace {

// The estimator's world frame is anchored at its first fix, the simulator's at
// its origin: compare positions through WGS84.
inline Eigen::Vector3d posInSim(const sim::SimData& d, const Estimate& e) {
  return d.frame.toEnu(e.lat_deg, e.lon_deg, e.h_m);
}

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

sim::SimData smallDrive(double duration_s = 30.0) {
  sim::SimOptions so;
  so.motion = sim::Motion::kFigureEight;  // turning: an IMU can tell it from rest
  so.duration_s = duration_s;
  so.seed = 21;
  return sim::simulate(so);
}

EstimatorOptions optionsFor(const sim::SimData& d) {
  EstimatorOptions o;
  o.imu = d.options.imu_noise;
  o.l_b_ant_m = d.options.l_b_ant;
  o.R_v_b = d.R_v_b;
  o.max_solve_time_s = 10.0;  // no wall-clock cap: runs must be bit-reproducible
  return o;
}

TEST(EstimatorInput, InvalidOptionsAreRejected) {
  EstimatorOptions o;
  o.lag_s = -1.0;
  EXPECT_FALSE(Estimator::create(o).ok());
  o = EstimatorOptions();
  o.imu.gyro_white_radps_sqrthz = kNaN;
  EXPECT_FALSE(Estimator::create(o).ok());
}

TEST(EstimatorInput, BadSamplesGetClearErrors) {
  sim::SimData d = smallDrive();
  auto est = Estimator::create(optionsFor(d));
  ASSERT_TRUE(est.ok());
  Estimator& e = *est.value();
  ASSERT_TRUE(e.addImu(d.imu[0]).ok());
  ImuSample bad = d.imu[1];
  bad.f_b.x() = kNaN;
  EXPECT_EQ(e.addImu(bad).status().code(), StatusCode::kInvalidArgument);
  bad = d.imu[1];
  bad.w_b.z() = kInf;
  EXPECT_EQ(e.addImu(bad).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(e.addImu(d.imu[0]).status().code(), StatusCode::kOutOfOrder);  // duplicate
  ASSERT_TRUE(e.addImu(d.imu[1]).ok());
  EXPECT_EQ(e.addImu(d.imu[0]).status().code(), StatusCode::kOutOfOrder);  // backwards

  GnssFix f = d.gnss[0];
  f.lat_deg = kNaN;
  EXPECT_EQ(e.addGnss(f).status().code(), StatusCode::kInvalidArgument);
  f = d.gnss[0];
  f.cov_enu_m2(1, 1) = 0.0;  // sigma = 0
  EXPECT_EQ(e.addGnss(f).status().code(), StatusCode::kInvalidArgument);
  f = d.gnss[0];
  f.cov_enu_m2(0, 0) = -1.0;
  EXPECT_EQ(e.addGnss(f).status().code(), StatusCode::kInvalidArgument);
  // No default covariance: a fix whose covariance was never set is refused, by name.
  f = d.gnss[0];
  f.cov_enu_m2 = GnssFix{}.cov_enu_m2;
  const Status unset = e.addGnss(f).status();
  EXPECT_EQ(unset.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(unset.message().find("cov_enu_m2 not set"), std::string::npos) << unset.message();
  ASSERT_TRUE(e.addGnss(d.gnss[0]).ok());
  EXPECT_EQ(e.addGnss(d.gnss[0]).status().code(), StatusCode::kOutOfOrder);
  EXPECT_EQ(e.counters().imu_rejected, 4);
  EXPECT_EQ(e.counters().gnss_rejected_input, 5);
}

TEST(EstimatorInput, BadSamplesChangeNothing) {
  sim::SimData d = smallDrive();
  auto clean = Estimator::create(optionsFor(d));
  auto dirty = Estimator::create(optionsFor(d));
  ASSERT_TRUE(clean.ok() && dirty.ok());
  std::size_t g = 0;
  for (std::size_t k = 0; k < d.imu.size(); ++k) {
    ASSERT_TRUE(clean.value()->addImu(d.imu[k]).ok());
    ASSERT_TRUE(dirty.value()->addImu(d.imu[k]).ok());
    if (k % 37 == 0) {  // garbage between good samples
      ImuSample bad = d.imu[k];
      bad.f_b.y() = kNaN;
      EXPECT_FALSE(dirty.value()->addImu(bad).ok());
      EXPECT_FALSE(dirty.value()->addImu(d.imu[k]).ok());
      GnssFix fbad = d.gnss[0];
      fbad.h_m = kInf;
      EXPECT_FALSE(dirty.value()->addGnss(fbad).ok());
    }
    for (; g < d.gnss.size() && d.gnss[g].t_ns <= d.imu[k].t_ns; ++g) {
      ASSERT_TRUE(clean.value()->addGnss(d.gnss[g]).ok());
      ASSERT_TRUE(dirty.value()->addGnss(d.gnss[g]).ok());
      if (g > 0) {
        EXPECT_FALSE(dirty.value()->addGnss(d.gnss[g - 1]).ok());  // stale retry
      }
    }
  }
  const Estimate a = clean.value()->current();
  const Estimate b = dirty.value()->current();
  ASSERT_EQ(a.status, b.status);
  // The bad input was not applied: same state to round-off (a NaN or a stale fix
  // that slipped in would move it by metres).
  EXPECT_LT((a.p_w_b - b.p_w_b).norm(), 1e-6);
  EXPECT_LT((a.v_w - b.v_w).norm(), 1e-6);
  EXPECT_EQ(clean.value()->counters().gnss_accepted, dirty.value()->counters().gnss_accepted);
}

TEST(EstimatorInput, HugeImuGapResetsInsteadOfPropagating) {
  sim::SimData d = smallDrive(30.0);
  auto est = Estimator::create(optionsFor(d));
  ASSERT_TRUE(est.ok());
  std::size_t g = 0;
  bool saw_reset = false;
  const TimeNs gap_start = d.imu.front().t_ns + 15 * kNsPerS, gap_end = gap_start + 3 * kNsPerS;
  for (const ImuSample& s : d.imu) {
    if (s.t_ns > gap_start && s.t_ns < gap_end) continue;  // 3 s of IMU missing
    auto r = est.value()->addImu(s);
    ASSERT_TRUE(r.ok());
    for (const UpdateSummary& u : r.value()) saw_reset |= u.reset;
    for (; g < d.gnss.size() && d.gnss[g].t_ns <= s.t_ns; ++g) {
      auto rg = est.value()->addGnss(d.gnss[g]);
      ASSERT_TRUE(rg.ok());
      for (const UpdateSummary& u : rg.value()) saw_reset |= u.reset;
    }
  }
  EXPECT_TRUE(saw_reset);
  EXPECT_GE(est.value()->counters().resets, 1);
  // It recovered: the final estimate is valid and close to the truth.
  const Estimate e = est.value()->current();
  EXPECT_NE(e.status, EstimateStatus::kNoSolution);
  EXPECT_LT((posInSim(d, e) - d.truthAt(e.t_ns).p_w_b).norm(), 10.0);  // re-converging 8 s after the restart
}

TEST(EstimatorInput, CurrentStaysReadableAfterFinish) {
  sim::SimData d = smallDrive();
  auto est = Estimator::create(optionsFor(d));
  ASSERT_TRUE(est.ok());
  std::size_t g = 0;
  for (const ImuSample& s : d.imu) {
    ASSERT_TRUE(est.value()->addImu(s).ok());
    for (; g < d.gnss.size() && d.gnss[g].t_ns <= s.t_ns; ++g) ASSERT_TRUE(est.value()->addGnss(d.gnss[g]).ok());
  }
  const Estimate before = est.value()->current();
  ASSERT_NE(before.status, EstimateStatus::kInitializing);
  est.value()->finish();
  const Estimate after = est.value()->current(before.t_ns);
  EXPECT_EQ(after.status, before.status);
  EXPECT_EQ(after.p_w_b, before.p_w_b);
  EXPECT_EQ(est.value()->current(before.t_ns + kNsPerS).status, EstimateStatus::kNoSolution);
  EXPECT_FALSE(est.value()->finalStates().empty());
}

TEST(EstimatorInput, NoDataNoCrash) {
  auto est = Estimator::create(EstimatorOptions());
  ASSERT_TRUE(est.ok());
  EXPECT_EQ(est.value()->current().status, EstimateStatus::kNoSolution);
  EXPECT_TRUE(est.value()->takeSmoothed().empty());
  est.value()->finish();
  EXPECT_TRUE(est.value()->finalStates().empty());
}

}  // namespace
}  // namespace rtfgo

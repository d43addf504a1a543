// Cold start without a given heading: static and moving starts.
#include <gtest/gtest.h>

#include <cmath>

#include "estimator/math/so3.h"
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

double yawErrorDeg(const Eigen::Quaterniond& q_est, const Eigen::Quaterniond& q_true) {
  // Heading of the body x axis in the world, compared.
  const Eigen::Vector3d a = q_est * Eigen::Vector3d::UnitX(), b = q_true * Eigen::Vector3d::UnitX();
  double d = std::atan2(a.y(), a.x()) - std::atan2(b.y(), b.x());
  while (d > M_PI) d -= 2 * M_PI;
  while (d < -M_PI) d += 2 * M_PI;
  return std::abs(d) * 180.0 / M_PI;
}

struct InitRun {
  double first_valid_s = -1.0;   // time of the first non-initializing estimate, s after start
  double yaw_err_deg_end = 1e9;
  double pos_err_m_end = 1e9;
  bool initializing_while_static = true;
};

// Noise of the simulated IMU (explicit, independent of the estimator defaults),
// with turn-on bias priors that cover the simulator's turn-on biases.
ImuNoise testNoise() { return test::simMemsNoise(); }

InitRun runInit(const sim::SimData& d, double static_until_s) {
  EstimatorOptions o;
  o.imu = d.options.imu_noise;
  o.l_b_ant_m = d.options.l_b_ant;
  o.R_v_b = d.R_v_b;
  auto est = Estimator::create(o);
  EXPECT_TRUE(est.ok());
  InitRun r;
  std::size_t g = 0;
  const TimeNs t0 = d.imu.front().t_ns;
  for (const ImuSample& s : d.imu) {
    EXPECT_TRUE(est.value()->addImu(s).ok());
    for (; g < d.gnss.size() && d.gnss[g].t_ns <= s.t_ns; ++g) {
      EXPECT_TRUE(est.value()->addGnss(d.gnss[g]).ok());
      const Estimate e = est.value()->current(d.gnss[g].t_ns);
      const double t = nsToSeconds(d.gnss[g].t_ns - t0);
      if (e.status != EstimateStatus::kInitializing && r.first_valid_s < 0) r.first_valid_s = t;
      if (t < static_until_s - 1.0 && e.status != EstimateStatus::kInitializing) r.initializing_while_static = false;
    }
  }
  const Estimate e = est.value()->current();
  const sim::TruthState t = d.truthAt(e.t_ns);
  r.yaw_err_deg_end = yawErrorDeg(e.q_w_b, t.q_w_b);
  r.pos_err_m_end = (posInSim(d, e) - t.p_w_b).norm();
  return r;
}

TEST(EstimatorInit, MovingStartConvergesWithinSeconds) {
  sim::SimOptions so;
  so.motion = sim::Motion::kFigureEight;  // moving from t = 0, turning both ways
  so.duration_s = 40.0;
  so.seed = 4;
  so.imu_noise = testNoise();
  const InitRun r = runInit(sim::simulate(so), 0.0);
  ASSERT_GE(r.first_valid_s, 0.0);
  EXPECT_LE(r.first_valid_s, 6.0);
  EXPECT_LT(r.yaw_err_deg_end, 3.0);
  EXPECT_LT(r.pos_err_m_end, 2.0);
}

TEST(EstimatorInit, StaticStartWaitsForMotion) {
  sim::SimOptions so;
  so.motion = sim::Motion::kUrbanDrive;  // starts still, then drives
  so.duration_s = 60.0;
  so.seed = 9;
  so.imu_noise = testNoise();
  sim::SimData d = sim::simulate(so);
  // Find when the simulated vehicle starts to move.
  double start_s = -1.0;
  for (const sim::TruthState& t : d.truth) {
    if (t.v_w.norm() > 0.5) {
      start_s = nsToSeconds(t.t_ns - d.truth.front().t_ns);
      break;
    }
  }
  ASSERT_GT(start_s, 2.0) << "the urban drive should start still";
  const InitRun r = runInit(d, start_s);
  EXPECT_TRUE(r.initializing_while_static);
  ASSERT_GE(r.first_valid_s, start_s);
  EXPECT_LE(r.first_valid_s, start_s + 12.0);  // pulling away slowly: ~2 m/s needed for a heading
  // Yaw is observable only through the turns (two in the first minute): a few degrees.
  EXPECT_LT(r.yaw_err_deg_end, 5.0);
  EXPECT_LT(r.pos_err_m_end, 2.0);
}

}  // namespace
}  // namespace rtfgo

// stationaryAt: the ZUPT decision of a new smoother node (zupt_decision.h).
#include "estimator/zupt_decision.h"

#include <gtest/gtest.h>

#include <cmath>

namespace rtfgo {
namespace {

constexpr double kG = 9.80665;
constexpr double kRate_hz = 100.0;

// Noise-free level IMU at 100 Hz over [0, 2] s: at rest, then accelerating along
// body x at accel_mps2 from t_move_s on.
ImuBuffer levelImu(double t_move_s, double accel_mps2) {
  ImuBuffer imu;
  for (int k = 0; k <= static_cast<int>(2.0 * kRate_hz); ++k) {
    const double t = k / kRate_hz;
    ImuSample s;
    s.t_ns = secondsToNs(t);
    s.f_b = Eigen::Vector3d(t > t_move_s ? accel_mps2 : 0.0, 0.0, kG);
    imu.push(s);
  }
  return imu;
}

struct Case {
  EstimatorOptions options;
  Eigen::Vector3d g_w = Eigen::Vector3d(0.0, 0.0, -kG);
  FixedLagSmoother smoother{options, EarthModel::flat(g_w)};
};

// Starts the smoother at t0 with velocity v_w and decides for a node at t1.
bool decide(const ImuBuffer& imu, const Eigen::Vector3d& v_w, double t0_s, double t1_s) {
  Case c;
  NavState x0;
  x0.t_ns = secondsToNs(t0_s);
  x0.v_w = v_w;
  c.smoother.initialize(x0, Matrix15d::Identity() * 1e-4, true, std::nullopt);
  auto pre = std::make_shared<Preintegration>(x0.b_a, x0.b_g, c.options.imu);
  imu.integrate(x0.t_ns, secondsToNs(t1_s), pre.get());
  return stationaryAt(c.smoother, imu, c.options, c.g_w, secondsToNs(t1_s), pre);
}

TEST(ZuptDecision, StandingStill) { EXPECT_TRUE(decide(levelImu(10.0, 0.0), Eigen::Vector3d::Zero(), 1.0, 1.5)); }

TEST(ZuptDecision, AFastNewestStateIsNotStandingEvenWithAQuietImu) {
  // Constant-velocity driving on a smooth road is as quiet as standing for the IMU.
  EXPECT_FALSE(decide(levelImu(10.0, 0.0), Eigen::Vector3d(1.0, 0.0, 0.0), 1.0, 1.5));
}

TEST(ZuptDecision, ASmoothPullAwayIsNotStanding) {
  // 0.6 m/s^2 from t = 1.0 s, node at 1.2 s: |f| ~ g and the gyro are quiet and the
  // predicted speed is 0.12 m/s, but the horizontal acceleration (mean 0.24 m/s^2
  // over the 0.5 s window) is above the threshold.
  const ImuBuffer imu = levelImu(1.0, 0.6);
  EXPECT_TRUE(imu.isStationary(secondsToNs(1.2), 0.5, 0.02, 0.3, 0.003, 0.03));
  EXPECT_FALSE(decide(imu, Eigen::Vector3d::Zero(), 1.0, 1.2));
}

}  // namespace
}  // namespace rtfgo

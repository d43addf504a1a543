// The Earth-fixed world frame (estimator/earth_model.h): normal gravity at the
// point, the Earth rate in the gyro and the Coriolis force, checked against the
// physics they stand for and against the simulator's full-physics IMU.
#include "estimator/earth_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "estimator/imu_buffer.h"
#include "estimator/preintegration.h"
#include "sim/simulator.h"

namespace rtfgo {
namespace {

constexpr double kLat0 = 22.30, kLon0 = 114.18, kH0 = 10.0;

TEST(EarthModel, FlatIsConstantGravityAndNoRotation) {
  const EarthModel m = EarthModel::flat(Eigen::Vector3d(0.0, 0.0, -9.78));
  EXPECT_FALSE(m.rotating());
  EXPECT_EQ(m.w_ie_w(), Eigen::Vector3d::Zero());
  EXPECT_EQ(m.gravityAt(Eigen::Vector3d(5000.0, -3000.0, 200.0)), Eigen::Vector3d(0.0, 0.0, -9.78));
}

// Normal gravity: at the origin straight down with the magnitude of normalGravity();
// 10 km east it leans back towards the origin by ~d/R; 100 m up it is weaker by the
// free-air gradient, ~3.086e-6 s^-2 per metre.
TEST(EarthModel, GravityIsNormalGravityAtThePoint) {
  const LocalFrame frame(kLat0, kLon0, kH0);
  const EarthModel m = EarthModel::wgs84(frame);
  ASSERT_TRUE(m.rotating());
  const double g0 = normalGravity(kLat0, kH0);
  const Eigen::Vector3d g_origin = m.gravityAt(Eigen::Vector3d::Zero());
  EXPECT_NEAR(g_origin.z(), -g0, 1e-6);
  EXPECT_LT(g_origin.head<2>().norm(), 1e-5 * g0);  // normal gravity is along the ellipsoid normal

  const double d_m = 10000.0, R_m = 6.378e6;
  const Eigen::Vector3d g_east = m.gravityAt(Eigen::Vector3d(d_m, 0.0, 0.0));
  EXPECT_LT(g_east.x(), 0.0);  // towards the origin (the Earth's centre is below it)
  EXPECT_NEAR(-g_east.x() / g0, d_m / R_m, 0.02 * d_m / R_m);

  const Eigen::Vector3d g_up = m.gravityAt(Eigen::Vector3d(0.0, 0.0, 100.0));
  EXPECT_NEAR(g_origin.norm() - g_up.norm(), 3.086e-6 * 100.0, 0.05 * 3.086e-4);
  // The magnitude agrees with normalGravity() at the point's own height.
  EXPECT_NEAR(g_up.norm(), normalGravity(kLat0, kH0 + 100.0), 1e-6);

  // One Earth rate, the WGS-84 value, about the axis through the poles.
  EXPECT_NEAR(m.w_ie_w().norm(), 7.292115e-5, 1e-10);
  EXPECT_NEAR(m.w_ie_w().y(), 7.292115e-5 * std::cos(kLat0 * M_PI / 180.0), 1e-10);
  EXPECT_DOUBLE_EQ(m.w_ie_w().x(), 0.0);
}

// Integrates the simulator's ideal IMU node by node (1 s intervals, as the smoother
// does in an outage) from the true initial state; returns the position and velocity
// error after duration_s against the simulator's truth.
struct IntegrationError {
  double p_m = 0.0, v_mps = 0.0;
};
IntegrationError integrateAgainstTruth(const sim::SimData& d, const EarthModel& earth, double duration_s) {
  ImuBuffer imu;
  for (const ImuSample& s : d.imu) imu.push(s);
  const sim::TruthState t0 = d.truthExactAt(d.imu.front().t_ns);
  NavState x;
  x.t_ns = t0.t_ns;
  x.q_w_b = t0.q_w_b;
  x.p_w_b = t0.p_w_b;
  x.v_w = t0.v_w;
  const int n = static_cast<int>(duration_s);
  for (int k = 0; k < n; ++k) {
    Preintegration pre(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), ImuNoise{});
    pre.setEarthRate(earth.earthRateBody(x.q_w_b.toRotationMatrix()));
    imu.integrate(x.t_ns, x.t_ns + kNsPerS, &pre);
    x = pre.predict(x, earth.gravityOver(x.p_w_b, x.v_w, pre.dt_s()), earth.w_ie_w());
  }
  const sim::TruthState t1 = d.truthExactAt(x.t_ns);
  return {(x.p_w_b - t1.p_w_b).norm(), (x.v_w - t1.v_w).norm()};
}

sim::SimData fullPhysicsDrive(sim::Motion motion, double imu_rate_hz) {
  sim::SimOptions so;
  so.motion = motion;
  so.duration_s = 61.0;
  so.speed_mps = 20.0;
  so.imu_rate_hz = imu_rate_hz;
  so.turn_radius_m = 150.0;
  so.imu_errors = false;  // noiseless: what is left is the model, not the sensor
  so.earth_rate = true;
  so.wgs84_gravity = true;
  so.origin_lat_deg = kLat0;
  so.origin_lon_deg = kLon0;
  so.origin_h_m = kH0;
  return sim::simulate(so);
}

// Issue 18's physics target: a noiseless IMU over 60 s at 20 m/s (1.2 km: gravity
// turns by 1.9e-4 rad, Coriolis ~2e-3 m/s^2) integrates to within 1 cm of the truth
// with the Earth model; the flat model, the MEMS one, is metres off.
TEST(EarthPhysics, NoiselessImuIntegratesToTheTruthOverAMinute) {
  const sim::SimData d = fullPhysicsDrive(sim::Motion::kStraight, 200.0);
  const IntegrationError full = integrateAgainstTruth(d, EarthModel::wgs84(d.frame), 60.0);
  const IntegrationError flat = integrateAgainstTruth(d, EarthModel::flat(d.g_w), 60.0);
  std::printf("straight 60 s at 20 m/s: Earth model %.4f m / %.5f m/s, flat model %.2f m / %.3f m/s\n", full.p_m,
              full.v_mps, flat.p_m, flat.v_mps);
  EXPECT_LT(full.p_m, 0.01);
  EXPECT_LT(full.v_mps, 1e-3);
  EXPECT_GT(flat.p_m, 1.0);
}

// In turns the preintegration's own discretization (Euler with the start-of-sample
// rotation, preintegration.h) adds an error of order dt |w| |a| that the Earth model
// cannot remove; it halves with the sample interval. The physics still removes what
// the flat model leaves.
TEST(EarthPhysics, InTurnsTheEarthModelRemovesAllButTheDiscretization) {
  const sim::SimData d200 = fullPhysicsDrive(sim::Motion::kFigureEight, 200.0);
  const sim::SimData d400 = fullPhysicsDrive(sim::Motion::kFigureEight, 400.0);
  const IntegrationError full200 = integrateAgainstTruth(d200, EarthModel::wgs84(d200.frame), 60.0);
  const IntegrationError full400 = integrateAgainstTruth(d400, EarthModel::wgs84(d400.frame), 60.0);
  const IntegrationError flat = integrateAgainstTruth(d200, EarthModel::flat(d200.g_w), 60.0);
  std::printf("figure eight 60 s at 20 m/s: Earth model %.4f m (200 Hz), %.4f m (400 Hz); flat %.2f m\n", full200.p_m,
              full400.p_m, flat.p_m);
  EXPECT_LT(full400.p_m, 0.6 * full200.p_m);  // discretization: first order in dt
  EXPECT_LT(full200.p_m, 0.1 * flat.p_m);
}

}  // namespace
}  // namespace rtfgo

// MountCalibration: the online boresight (pitch/yaw of R_v_b) from GNSS velocity
// directions, unit level and on the simulator with a mis-configured mount.
#include "estimator/mount_calibration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "estimator/math/so3.h"
#include "rtfgo/estimator.h"
#include "sim/simulator.h"

namespace rtfgo {
namespace {

constexpr double kDeg = M_PI / 180.0;

// Body frame = vehicle frame rotated by a small true mount error: the vehicle moves
// along its x axis, which in the body frame is R_true_v_bᵀ e_x.
TEST(MountCalibration, ConvergesToTheTrueBoresight) {
  const Eigen::Matrix3d R_true = so3::exp(Eigen::Vector3d(0.0, 0.8 * kDeg, -1.5 * kDeg));
  MountCalibration m(Eigen::Matrix3d::Identity(), 20.0);
  const Eigen::Vector3d v_b = R_true.transpose() * Eigen::Vector3d(10.0, 0.0, 0.0);
  for (int k = 0; k < 300; ++k) ASSERT_TRUE(m.observe(v_b, v_b, Eigen::Vector3d::Zero(), 1.0));
  const Eigen::Vector3d c = m.correction();
  EXPECT_NEAR(c.x(), 0.0, 1e-9);  // roll is not touched
  EXPECT_NEAR(c.y(), 0.8 * kDeg, 0.01 * kDeg);
  EXPECT_NEAR(c.z(), -1.5 * kDeg, 0.01 * kDeg);
  EXPECT_EQ(m.used(), 300);
}

TEST(MountCalibration, IgnoresSlowTurningJumpyAndLongSteps) {
  MountCalibration m(Eigen::Matrix3d::Identity(), 20.0);
  const Eigen::Vector3d v(10.0, 0.5, 0.2);
  EXPECT_FALSE(m.observe(Eigen::Vector3d(2.0, 0.1, 0.0), Eigen::Vector3d(2.0, 0.1, 0.0), Eigen::Vector3d::Zero(), 1.0));
  EXPECT_FALSE(m.observe(v, v, Eigen::Vector3d(0.0, 0.0, 0.3), 1.0));                 // turning
  EXPECT_FALSE(m.observe(v, v + Eigen::Vector3d(0.0, 1.0, 0.0), Eigen::Vector3d::Zero(), 1.0));  // a jump
  EXPECT_FALSE(m.observe(v, v, Eigen::Vector3d::Zero(), 3.0));                          // gap
  EXPECT_FALSE(m.observe(Eigen::Vector3d(NAN, 0, 0), v, Eigen::Vector3d::Zero(), 1.0));
  EXPECT_EQ(m.used(), 0);
  EXPECT_TRUE(m.correction().isZero());
}

// The IMU 0.8 m ahead of the rear axle (vehicle = body frame, FRD): in a turn at rate
// ω_z it slides sideways by v_y = −ω_z · x_N with x_N = −0.8 m. Noisy turns of both
// signs and rates (plus straight driving) move the point from its configured 0 there;
// with the estimate off it stays, and the turns are not used.
TEST(MountCalibration, FindsTheNonHolonomicPointFromTurns) {
  const double x_n_true = -0.8;
  MountCalibration m(Eigen::Matrix3d::Identity(), 60.0, Eigen::Vector3d::Zero(), true, true);
  MountCalibration off(Eigen::Matrix3d::Identity(), 60.0, Eigen::Vector3d::Zero(), true, false);
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.1);  // m/s, a 1 Hz GNSS velocity
  std::uniform_real_distribution<double> rate(0.12, 0.5);
  for (int k = 0; k < 200; ++k) {
    const double w_z = (k % 5 == 4) ? 0.0 : (k % 2 ? 1.0 : -1.0) * rate(rng);
    const Eigen::Vector3d w(0.0, 0.0, w_z);
    const Eigen::Vector3d v(10.0, -w_z * x_n_true + noise(rng), noise(rng));  // at mid-interval
    // The GNSS chord seen from the end of the interval: turned back by half the turn.
    const Eigen::Vector3d v_end = so3::exp(-0.5 * w) * v;
    EXPECT_TRUE(m.observe(v_end, v, w, 1.0));
    EXPECT_EQ(off.observe(v_end, v, w, 1.0), w_z == 0.0);
  }
  EXPECT_NEAR(m.pointOffset(), x_n_true, 0.05);
  EXPECT_NEAR(m.l_b_nhc().x(), x_n_true, 0.05);
  EXPECT_GE(m.turnsUsed(), 150);
  // The straight epochs saw the point's velocity: no yaw was invented from the slip.
  EXPECT_LT(std::abs(m.correction().z()), 0.2 * kDeg);
  EXPECT_EQ(off.pointOffset(), 0.0);
  EXPECT_EQ(off.turnsUsed(), 0);
}

TEST(MountCalibration, PointOffsetIsCapped) {
  MountCalibration m(Eigen::Matrix3d::Identity(), 10.0, Eigen::Vector3d::Zero(), true, true);
  const Eigen::Vector3d w(0.0, 0.0, 0.3);
  const Eigen::Vector3d v(10.0, 3.0, 0.0);  // 10 m of apparent offset
  for (int k = 0; k < 100; ++k) EXPECT_TRUE(m.observe(so3::exp(-0.5 * w) * v, v, w, 1.0));
  EXPECT_NEAR(m.pointOffset(), -MountCalibration::kMaxPointOffset_m, 1e-9);
}

TEST(MountCalibration, CorrectionIsCapped) {
  MountCalibration m(Eigen::Matrix3d::Identity(), 1.0);
  const Eigen::Vector3d v_b = so3::exp(Eigen::Vector3d(0.0, 0.0, 20.0 * kDeg)).transpose() * Eigen::Vector3d(10.0, 0, 0);
  for (int k = 0; k < 100; ++k) m.observe(v_b, v_b, Eigen::Vector3d::Zero(), 1.0);
  EXPECT_NEAR(m.correction().norm(), MountCalibration::kMaxCorrection_rad, 1e-9);
}

// A car on the simulator (its body velocity is exactly along the vehicle x axis) with
// a mount configured 0.6° off in pitch and 1.0° off in yaw: the estimator finds the
// pitch correction from the GNSS velocity directions while the NHC is on. The yaw part
// is weakly observable: the NHC turns the heading estimate by the mount's yaw error, so
// the GNSS direction seen in the body frame agrees with the wrong mount; only
// accelerations separate the two. It must not run away.
TEST(MountCalibration, EstimatorRecoversAMisconfiguredMount) {
  sim::SimOptions so;
  so.motion = sim::Motion::kUrbanDrive;
  so.duration_s = 240.0;
  so.seed = 31;
  so.gnss_sigma_h_m = 0.1;  // a receiver's smooth solution: its velocity is the direction
  so.gnss_sigma_v_m = 0.2;
  const sim::SimData d = sim::simulate(so);
  EstimatorOptions o;
  o.imu = so.imu_noise;
  o.l_b_ant_m = so.l_b_ant;
  o.gnss_cov_scale = 1.0;
  const Eigen::Vector3d err(0.0, 0.6 * kDeg, 1.0 * kDeg);
  o.R_v_b = so3::exp(err) * d.R_v_b;
  o.nhc = true;
  o.nhc_mount_calibration = true;
  o.nhc_mount_time_constant_s = 30.0;
  o.nhc_point_calibration = true;
  o.l_b_nhc_m = d.R_v_b.transpose() * Eigen::Vector3d(1.0, 0.0, 0.0);  // configured 1 m ahead: wrong
  auto est = Estimator::create(o);
  ASSERT_TRUE(est.ok());
  std::size_t g = 0;
  for (const ImuSample& s : d.imu) {
    ASSERT_TRUE(est.value()->addImu(s).ok());
    for (; g < d.gnss.size() && d.gnss[g].t_ns <= s.t_ns; ++g) ASSERT_TRUE(est.value()->addGnss(d.gnss[g]).ok());
  }
  const Eigen::Vector3d c = est.value()->mountCorrection();
  EXPECT_NEAR(c.y(), -err.y(), 0.2 * kDeg) << c.transpose() / kDeg;
  EXPECT_LT(std::abs(c.z() + err.z()), std::abs(err.z()) + 0.1 * kDeg) << c.transpose() / kDeg;
  EXPECT_NEAR(c.x(), 0.0, 0.05 * kDeg);
  // The simulated IMU is the non-holonomic point: the turns move the point configured
  // 1 m ahead back towards it (the prior weighs like ~12 s of turning, forgetting 30 s).
  EXPECT_LT(est.value()->nhcPoint().norm(), 0.85) << est.value()->nhcPoint().transpose();
  EXPECT_GT(est.value()->nhcPoint().dot(d.R_v_b.transpose() * Eigen::Vector3d::UnitX()), 0.0);
}

}  // namespace
}  // namespace rtfgo

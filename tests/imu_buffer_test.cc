// ImuBuffer's stationary tests: the IMU-only detector (isStationary) and the
// attitude-compensated horizontal acceleration (horizontalAccel) that ZUPT adds to it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>

#include "estimator/imu_buffer.h"
#include "estimator/math/so3.h"

namespace rtfgo {
namespace {

constexpr double kG = 9.80665;
constexpr double kRate_hz = 100.0;
// The estimator's defaults: white noise densities, detector thresholds, window.
constexpr double kGyroWhite = 0.003, kAccelWhite = 0.03;
constexpr double kGyroThr = 0.02, kAccelThr = 0.3, kWindow_s = 0.5;
constexpr double kZuptMaxAccel_mps2 = 0.15;  // estimator/zupt_decision.cc

// 100 Hz samples of a vehicle on a 2 deg slope, heading 30 deg: standing until
// t_move_s, then accelerating forward at accel_mps2 (along the slope). Engine
// vibration (25 Hz, 0.4 m/s^2 and 0.01 rad/s amplitude on every axis) plus white
// noise at the estimator's densities (unless !white), and a constant accel bias b_a.
struct Scene {
  Eigen::Quaterniond q_w_b;
  Eigen::Vector3d b_a = Eigen::Vector3d(0.04, -0.03, 0.05);
  Eigen::Vector3d g_w = Eigen::Vector3d(0.0, 0.0, -kG);
  ImuBuffer imu;
};

Scene makeScene(double duration_s, double t_move_s, double accel_mps2, std::uint64_t seed, bool white = true) {
  Scene s;
  s.q_w_b = Eigen::Quaterniond(Eigen::AngleAxisd(30.0 * M_PI / 180.0, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(-2.0 * M_PI / 180.0, Eigen::Vector3d::UnitY()));
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  const double sd_a = white ? kAccelWhite * std::sqrt(kRate_hz) : 0.0;
  const double sd_g = white ? kGyroWhite * std::sqrt(kRate_hz) : 0.0;
  const Eigen::Vector3d fwd_w = s.q_w_b * Eigen::Vector3d::UnitX();
  for (int k = 0; k <= static_cast<int>(duration_s * kRate_hz); ++k) {
    const double t = k / kRate_hz;
    const Eigen::Vector3d a_w = t > t_move_s ? Eigen::Vector3d(accel_mps2 * fwd_w) : Eigen::Vector3d::Zero();
    const double vib = std::sin(2.0 * M_PI * 25.0 * t + 0.3);
    ImuSample m;
    m.t_ns = secondsToNs(t);
    m.f_b = s.q_w_b.conjugate() * (a_w - s.g_w) + s.b_a + Eigen::Vector3d::Constant(0.4 * vib) +
            sd_a * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
    m.w_b = Eigen::Vector3d::Constant(0.01 * vib) + sd_g * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
    s.imu.push(m);
  }
  return s;
}

bool quiet(const Scene& s, TimeNs t_ns) {
  return s.imu.isStationary(t_ns, kWindow_s, kGyroThr, kAccelThr, kGyroWhite, kAccelWhite);
}

TEST(ImuBuffer, StandingWithVibrationIsStationaryWhateverTheTilt) {
  double max_a_h = 0.0;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const Scene s = makeScene(10.0, 1e9, 0.0, seed);
    for (double t = 1.0; t <= 10.0; t += 0.5) {
      const TimeNs t_ns = secondsToNs(t);
      EXPECT_TRUE(quiet(s, t_ns)) << t;
      // Gravity cancels through the slope's attitude: only noise is left (sd ~0.04).
      const double a_h = s.imu.horizontalAccel(t_ns, kWindow_s, s.q_w_b, s.b_a, s.g_w);
      EXPECT_GE(a_h, 0.0);
      EXPECT_LT(a_h, kZuptMaxAccel_mps2) << "seed " << seed << " t " << t;
      max_a_h = std::max(max_a_h, a_h);
    }
  }
  std::printf("standing: horizontal acceleration at most %.3f m/s^2\n", max_a_h);
}

TEST(ImuBuffer, SmoothPullAwayIsQuietButAccelerating) {
  // 0.3 m/s^2 from t = 2 s: |f| = sqrt(g^2 + a^2) moves by 5 mm/s^2 and the gyro reads
  // nothing, so the IMU-only detector still calls it stationary; the world-frame
  // acceleration sees 0.3 m/s^2 once the window holds only motion.
  const Scene s = makeScene(5.0, 2.0, 0.3, 7);
  for (double t = 2.5; t <= 5.0; t += 0.25) {
    const TimeNs t_ns = secondsToNs(t);
    EXPECT_TRUE(quiet(s, t_ns)) << t;
    const double a_h = s.imu.horizontalAccel(t_ns, kWindow_s, s.q_w_b, s.b_a, s.g_w);
    EXPECT_GT(a_h, kZuptMaxAccel_mps2) << t;
    EXPECT_NEAR(a_h, 0.3 * std::cos(2.0 * M_PI / 180.0), 0.1) << t;
  }
}

TEST(ImuBuffer, HorizontalAccelAtRestIsTheAttitudeError) {
  // Vibration only (no white noise): a wrong tilt of 0.5 deg shows as g * 0.5 deg =
  // 0.086 m/s^2 of fake acceleration, below the ZUPT threshold.
  const Scene s = makeScene(3.0, 1e9, 0.0, 1, false);
  const TimeNs t_ns = secondsToNs(2.0);
  EXPECT_LT(s.imu.horizontalAccel(t_ns, kWindow_s, s.q_w_b, s.b_a, s.g_w), 0.02);
  const Eigen::Quaterniond q_tilted = s.q_w_b * so3::expQ(Eigen::Vector3d(0.5 * M_PI / 180.0, 0.0, 0.0));
  const double a_h = s.imu.horizontalAccel(t_ns, kWindow_s, q_tilted, s.b_a, s.g_w);
  EXPECT_NEAR(a_h, kG * 0.5 * M_PI / 180.0, 0.02);
  EXPECT_LT(a_h, kZuptMaxAccel_mps2);
}

TEST(ImuBuffer, HorizontalAccelNeedsSamples) {
  ImuBuffer imu;
  EXPECT_LT(imu.horizontalAccel(secondsToNs(1.0), kWindow_s, Eigen::Quaterniond::Identity(),
                                Eigen::Vector3d::Zero(), Eigen::Vector3d(0.0, 0.0, -kG)),
            0.0);
}

// A steady turn is as quiet as standing for the rms test (UrbanNav: a 24 deg/s turn
// while the initializer averaged "stationary" gyro samples into a 0.005 rad/s wrong
// bias): the mean rate tells them apart; a gyro bias of the size the prior allows
// (0.0035 rad/s per axis) still reads as stationary.
TEST(ImuBuffer, SteadyTurnIsNotStationary) {
  for (double rate_dps : {0.0, 3.0, 9.0, 24.0}) {
    std::mt19937_64 rng(5);
    std::normal_distribution<double> n01(0.0, 1.0);
    ImuBuffer imu;
    const double sd_g = kGyroWhite * std::sqrt(kRate_hz), sd_a = kAccelWhite * std::sqrt(kRate_hz);
    const Eigen::Vector3d b_g(0.0035, -0.0035, 0.0035);
    for (int k = 0; k <= 200; ++k) {
      ImuSample m;
      m.t_ns = secondsToNs(k / kRate_hz);
      m.w_b = Eigen::Vector3d(0.0, 0.0, rate_dps * M_PI / 180.0) + b_g + sd_g * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
      m.f_b = Eigen::Vector3d(0.0, 0.0, kG) + sd_a * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
      imu.push(m);
    }
    const bool still = imu.isStationary(secondsToNs(2.0), kWindow_s, kGyroThr, kAccelThr, kGyroWhite, kAccelWhite);
    EXPECT_EQ(still, rate_dps == 0.0) << rate_dps << " deg/s";
  }
}

// A gyro bias above the threshold (0.054 rad/s, a poor MEMS) fails the mean test unless
// the bias estimate is given (ZUPT passes the smoother's b_g).
TEST(ImuBuffer, LargeGyroBiasNeedsItsEstimate) {
  std::mt19937_64 rng(6);
  std::normal_distribution<double> n01(0.0, 1.0);
  ImuBuffer imu;
  const double sd_g = kGyroWhite * std::sqrt(kRate_hz), sd_a = kAccelWhite * std::sqrt(kRate_hz);
  const Eigen::Vector3d b_g(0.05, 0.0, -0.02);
  for (int k = 0; k <= 200; ++k) {
    ImuSample m;
    m.t_ns = secondsToNs(k / kRate_hz);
    m.w_b = b_g + sd_g * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
    m.f_b = Eigen::Vector3d(0.0, 0.0, kG) + sd_a * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
    imu.push(m);
  }
  const TimeNs t = secondsToNs(2.0);
  EXPECT_FALSE(imu.isStationary(t, kWindow_s, kGyroThr, kAccelThr, kGyroWhite, kAccelWhite));
  EXPECT_TRUE(imu.isStationary(t, kWindow_s, kGyroThr, kAccelThr, kGyroWhite, kAccelWhite, b_g));
}

}  // namespace
}  // namespace rtfgo

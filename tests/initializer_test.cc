// Initializer (cold start) decisions on hand-made inputs: a quiet IMU (as on a
// smooth constant-speed drive, or at rest) with receiver fixes that show either
// an unambiguous track or a parked receiver's correlated drift.
#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <random>

#include "estimator/imu_buffer.h"
#include "estimator/initializer.h"

namespace rtfgo {
namespace {

const Eigen::Vector3d kG_w(0.0, 0.0, -9.8);

// A perfectly quiet IMU, level, body x forward (R_v_b = identity): what a car
// cruising on a smooth road and a parked car both look like to the accelerometer.
ImuBuffer quietImu(double duration_s, std::mt19937* rng) {
  std::normal_distribution<double> n(0.0, 1e-4);
  ImuBuffer imu;
  for (int k = 0; k <= static_cast<int>(duration_s * 100.0); ++k) {
    ImuSample s;
    s.t_ns = secondsToNs(0.01 * k);
    s.f_b = -kG_w + Eigen::Vector3d(n(*rng), n(*rng), n(*rng));
    s.w_b = Eigen::Vector3d(n(*rng), n(*rng), n(*rng));
    imu.push(s);
  }
  return imu;
}

// Feeds 1 Hz fixes on a straight east-going track of the given speed (receiver
// sigma 4.5 m horizontal, 7.5 m vertical) plus a slowly varying error common to
// neighbouring epochs; returns the time of the first initialization, if any.
std::optional<double> firstInit(double speed_mps, double drift_mps, int seconds) {
  std::mt19937 rng(3);
  const ImuBuffer imu = quietImu(seconds + 1.0, &rng);
  EstimatorOptions o;
  Initializer init(o, kG_w, Eigen::Vector3d::Zero());
  std::normal_distribution<double> n(0.0, 0.05);  // small white part; the rest is correlated
  for (int k = 1; k <= seconds; ++k) {
    InitFix f;
    f.t_ns = secondsToNs(k);
    f.z_w = Eigen::Vector3d((speed_mps + drift_mps) * k + n(rng), n(rng), n(rng));
    f.cov_w_m2 = Eigen::Vector3d(4.5 * 4.5, 4.5 * 4.5, 7.5 * 7.5).asDiagonal();
    auto r = init.addFix(f, imu);
    if (r) {
      // Yaw from the track: body x points east.
      const Eigen::Vector3d fwd_w = r->x0.q_w_b * Eigen::Vector3d::UnitX();
      EXPECT_NEAR(std::atan2(fwd_w.y(), fwd_w.x()), 0.0, 0.05);
      return static_cast<double>(k);
    }
  }
  return std::nullopt;
}

TEST(Initializer, QuietImuDoesNotVetoAnUnambiguousTrack) {
  // 11 m/s over a 4 s fit window = 44 m, ~7 sigma of the receiver's noise: the
  // IMU is quiet only because the road is smooth.
  const auto t = firstInit(11.0, 0.0, 12);
  ASSERT_TRUE(t.has_value()) << "a clear 11 m/s track never initialized";
  EXPECT_LE(*t, 6.0);
}

TEST(Initializer, QuietImuVetoesAParkedReceiversDrift) {
  // A parked receiver whose fixes drift 1.5 m/s in one direction (correlated
  // multipath): the fit's residual sigma is tiny, but against the receiver's
  // covariance the displacement is within noise, so the quiet IMU vetoes it.
  EXPECT_FALSE(firstInit(0.0, 1.5, 12).has_value());
}

TEST(Initializer, ModerateSpeedWithQuietImuWaits) {
  // 3 m/s = 12 m over the window: below 3 sigma of the receiver's noise, so a
  // quiet IMU still vetoes (the track could be drift).
  EXPECT_FALSE(firstInit(3.0, 0.0, 12).has_value());
}

// Three fixes 1 s apart on an 11 m/s east-going track (sigma 2 m horizontal, 5 m
// vertical), the newest 40 m north of it (a single-point blunder). The least-squares
// line bends by a third of the blunder: residuals (6.7, -13.3, 6.7) m, inside a test
// on the covariance trace (9 tr = 297 m²) but far outside the fixes' 2 m ellipses.
// The start must wait for fixes that agree, and then sit on the track.
TEST(Initializer, ABlunderAmongTheFirstFixesDoesNotStartTheSession) {
  std::mt19937 rng(5);
  const ImuBuffer imu = quietImu(12.0, &rng);
  EstimatorOptions o;
  Initializer init(o, kG_w, Eigen::Vector3d::Zero());
  const Eigen::Matrix3d cov = Eigen::Vector3d(4.0, 4.0, 25.0).asDiagonal();
  for (int k = 1; k <= 3; ++k) {
    InitFix f;
    f.t_ns = secondsToNs(k);
    f.z_w = Eigen::Vector3d(11.0 * k, k == 3 ? 40.0 : 0.0, 0.0);
    f.cov_w_m2 = cov;
    EXPECT_FALSE(init.addFix(f, imu).has_value()) << "started on a blunder at fix " << k;
  }
  std::optional<InitResult> r;
  int k = 4;
  for (; k <= 10 && !r; ++k) {
    InitFix f;
    f.t_ns = secondsToNs(k);
    f.z_w = Eigen::Vector3d(11.0 * k, 0.0, 0.0);
    f.cov_w_m2 = cov;
    r = init.addFix(f, imu);
  }
  ASSERT_TRUE(r.has_value()) << "clean fixes after the blunder never started the session";
  EXPECT_LE(k - 1, 8);  // once the blunder has left the 4 s fit window (fixes at most 4 s old are kept)
  EXPECT_LT(std::abs(r->x0.p_w_b.y()), 1.0);
  EXPECT_NEAR(r->x0.v_w.x(), 11.0, 0.5);
  EXPECT_LT(std::abs(r->x0.v_w.y()), 0.5);
}

// The oldest fix of a window has the most leverage on the fitted line: a 60 m height
// jump there pulls the line through itself (its own residual from the fit of all five
// is 24 m, chi^2 11.5 against its 5 m x sqrt(2) sigma: inside the 0.999 bound) and tilts
// the velocity by 12 m/s. Tested against the line through the other four it stands out
// (chi^2 29) and is left out. The Initializer is given the five fixes in turn and the
// result at the fifth is checked: with only three fixes (chi^2 12 for every one) the
// test has no power, and an Estimator would have started on the first result.
TEST(Initializer, AHighLeverageBlunderIsLeftOutOfTheStart) {
  std::mt19937 rng(7);
  const ImuBuffer imu = quietImu(12.0, &rng);
  EstimatorOptions o;
  Initializer init(o, kG_w, Eigen::Vector3d::Zero());
  const Eigen::Matrix3d cov = Eigen::Vector3d(8.0, 8.0, 50.0).asDiagonal();
  std::optional<InitResult> r;
  for (int k = 0; k <= 4; ++k) {
    InitFix f;
    f.t_ns = secondsToNs(1.0 + k);
    f.z_w = Eigen::Vector3d(11.0 * k, 0.0, k == 0 ? 60.0 : 0.0);
    f.cov_w_m2 = cov;
    r = init.addFix(f, imu);
    if (k < 4) r.reset();  // the first fixes may start it already; the test is the fifth
  }
  ASSERT_TRUE(r.has_value()) << "five fixes of a clear track did not start the session";
  EXPECT_NEAR(r->x0.v_w.x(), 11.0, 0.5);
  EXPECT_LT(std::abs(r->x0.v_w.z()), 0.5) << "the blunder tilted the initial velocity";
}

}  // namespace
}  // namespace rtfgo

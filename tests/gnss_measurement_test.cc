// gnssMeasurement / fixCovariance: a GNSS fix in the world frame with the
// covariance the estimator fuses it with (gain, per-axis floor, online scale).
#include "estimator/gnss_measurement.h"

#include <gtest/gtest.h>

namespace rtfgo {
namespace {

constexpr double kLat0 = 22.3, kLon0 = 114.2, kH0 = 10.0;

GnssFix fixAtOrigin() {
  GnssFix f;
  f.t_ns = secondsToNs(1.0);
  f.lat_deg = kLat0;
  f.lon_deg = kLon0;
  f.h_m = kH0;
  f.cov_enu_m2 = Eigen::Vector3d(4.0, 1.0, 1e-6).asDiagonal();  // the up axis below the floor
  return f;
}

TEST(GnssMeasurement, CovarianceIsScaledFlooredPerAxisThenScaledOnline) {
  EstimatorOptions o;
  o.gnss_cov_scale = 2.0;
  o.gnss_min_sigma_m = 0.5;
  const LocalFrame frame(kLat0, kLon0, kH0);
  const Eigen::Matrix3d C = fixCovariance(fixAtOrigin(), frame, o, 3.0);
  // At the origin R_w_enu = I: diag(2·4, 2·1, max(2e-6, 0.25)) × 3.
  EXPECT_NEAR(C(0, 0), 24.0, 1e-9);
  EXPECT_NEAR(C(1, 1), 6.0, 1e-9);
  EXPECT_NEAR(C(2, 2), 0.75, 1e-9);
  EXPECT_NEAR(C(0, 1), 0.0, 1e-9);
}

TEST(GnssMeasurement, PositionVelocityAndRateAtTheFix) {
  EstimatorOptions o;
  o.gnss_velocity_cov_scale = 2.0;
  const LocalFrame frame(kLat0, kLon0, kH0);
  ImuBuffer imu;
  for (int k = 0; k <= 2; ++k) {
    ImuSample s;
    s.t_ns = secondsToNs(0.5 * k);
    s.w_b = Eigen::Vector3d(0.0, 0.0, 0.1 * k);
    imu.push(s);
  }
  GnssFix f = fixAtOrigin();
  f.h_m = kH0 + 3.0;
  f.has_velocity = true;
  f.v_enu_mps = Eigen::Vector3d(1.0, 2.0, 0.0);
  f.cov_v_enu_m2ps2 = Eigen::Vector3d(0.01, 0.01, 1e-8).asDiagonal();
  const GnssMeasurement m = gnssMeasurement(f, frame, o, 1.0, imu);
  EXPECT_NEAR((m.z_w - Eigen::Vector3d(0.0, 0.0, 3.0)).norm(), 0.0, 1e-6);
  EXPECT_TRUE(m.cov_w_m2.isApprox(fixCovariance(f, frame, o, 1.0)));
  ASSERT_TRUE(m.has_velocity);
  EXPECT_NEAR((m.z_v_w - f.v_enu_mps).norm(), 0.0, 1e-9);
  EXPECT_NEAR(m.cov_v_w(0, 0), 0.02, 1e-9);
  EXPECT_NEAR(m.cov_v_w(2, 2), 1e-4, 1e-12);  // floored
  EXPECT_NEAR(m.w_b_radps.z(), 0.2, 1e-12);   // the IMU rate at t = 1 s
}

}  // namespace
}  // namespace rtfgo

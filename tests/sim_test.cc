// Tests of the simulator (sim/): the analytic trajectory is consistent
// (p, v, a, R, w_b are derivatives of each other, smooth), the ideal IMU
// integrates back to the truth, noise has the requested statistics, and the
// GNSS stream honours outages, outliers, lever arm and reported sigmas.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "estimator/math/so3.h"
#include "sim/simulator.h"

namespace rtfgo::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

SimOptions idealOptions(Motion motion, double duration_s) {
  SimOptions o;
  o.motion = motion;
  o.duration_s = duration_s;
  o.imu_errors = false;
  return o;
}

// Reference integrator: RK4 on (q, p, v) with the analytic ideal IMU,
// q̇ = ½ q ⊗ (0, w_b), ṗ = v, v̇ = R(q) f_b + g_w.
struct NavRk {
  Eigen::Matrix<double, 10, 1> x;  // q (x, y, z, w), p, v
};
Eigen::Matrix<double, 10, 1> navDerivative(const Trajectory& traj, const Eigen::Vector3d& g_w, double t_s,
                                           const Eigen::Matrix<double, 10, 1>& x) {
  const ImuReading imu = idealImu(traj.at(t_s), g_w);
  const Eigen::Quaterniond q = Eigen::Quaterniond(x.head<4>()).normalized();
  Eigen::Matrix<double, 10, 1> dx;
  dx.head<4>() = 0.5 * (q * Eigen::Quaterniond(0.0, imu.w_b.x(), imu.w_b.y(), imu.w_b.z())).coeffs();
  dx.segment<3>(4) = x.segment<3>(7);
  dx.segment<3>(7) = q * imu.f_b + g_w;
  return dx;
}

void expectRk4ReproducesTruth(const Trajectory& traj, const Eigen::Vector3d& g_w, double t0, double t1) {
  const Kinematics k0 = traj.at(t0), k1 = traj.at(t1);
  Eigen::Matrix<double, 10, 1> x;
  x << k0.q_w_b.coeffs(), k0.p_w_b, k0.v_w;
  const double h = 1e-3;
  const int n = static_cast<int>(std::lround((t1 - t0) / h));
  for (int i = 0; i < n; ++i) {
    const double t = t0 + i * h;
    const auto a = navDerivative(traj, g_w, t, x);
    const auto b = navDerivative(traj, g_w, t + 0.5 * h, x + 0.5 * h * a);
    const auto c = navDerivative(traj, g_w, t + 0.5 * h, x + 0.5 * h * b);
    const auto d = navDerivative(traj, g_w, t + h, x + h * c);
    x += h / 6.0 * (a + 2.0 * b + 2.0 * c + d);
    x.head<4>().normalize();
  }
  const Eigen::Quaterniond q(x.head<4>());
  EXPECT_LT((x.segment<3>(4) - k1.p_w_b).norm(), 1e-7) << toString(traj.options().motion) << " " << t0;
  EXPECT_LT((x.segment<3>(7) - k1.v_w).norm(), 1e-8) << toString(traj.options().motion) << " " << t0;
  EXPECT_LT(so3::logQ(k1.q_w_b.conjugate() * q).norm(), 1e-9) << toString(traj.options().motion) << " " << t0;
  EXPECT_GT((k1.p_w_b - k0.p_w_b).norm(), 10.0);  // it did move (no trivial pass)
}

TEST(SimTrajectory, AnalyticImuIntegratesBackToTruth) {
  const Eigen::Vector3d g_w(0.0, 0.0, -9.79);
  TrajectoryOptions o;
  o.motion = Motion::kUrbanDrive;
  const Trajectory urban(o);
  // Pull-away from the stop, left turn + hill, right turn, braking to the stop.
  for (double t0 : {3.0, 14.0, 48.0, 57.0, 84.0}) expectRk4ReproducesTruth(urban, g_w, t0, t0 + 10.0);
  o.motion = Motion::kFigureEight;
  expectRk4ReproducesTruth(Trajectory(o), g_w, 5.0, 15.0);
  o.motion = Motion::kCircle;
  expectRk4ReproducesTruth(Trajectory(o), g_w, 0.0, 10.0);
}

TEST(SimTrajectory, DerivativesMatchFiniteDifferences) {
  for (Motion m : {Motion::kUrbanDrive, Motion::kFigureEight, Motion::kCircle}) {
    TrajectoryOptions o;
    o.motion = m;
    const Trajectory traj(o);
    const double h = 1e-4;
    for (double t = 0.37; t < 120.0; t += 1.73) {
      const Kinematics k = traj.at(t), km = traj.at(t - h), kp = traj.at(t + h);
      EXPECT_LT(((kp.p_w_b - km.p_w_b) / (2 * h) - k.v_w).norm(), 1e-6) << toString(m) << " t=" << t;
      EXPECT_LT(((kp.v_w - km.v_w) / (2 * h) - k.a_w).norm(), 1e-6) << toString(m) << " t=" << t;
      const Eigen::Vector3d w_fd = so3::logQ(km.q_w_b.conjugate() * kp.q_w_b) / (2 * h);
      EXPECT_LT((w_fd - k.w_b).norm(), 1e-6) << toString(m) << " t=" << t;
      // Body velocity is (v, 0, 0): yaw/pitch follow the direction of travel.
      EXPECT_LT((k.R_w_b.transpose() * k.v_w - Eigen::Vector3d(k.speed_mps, 0, 0)).norm(), 1e-12);
    }
  }
}

TEST(SimTrajectory, AccelerationAndRateAreContinuous) {
  // C2 position / C1 attitude: over 1 ms steps a_w and w_b change by at most
  // jerk*dt; a kink (e.g. a yaw-rate step of 0.1 rad/s at 8 m/s) would jump by ~1 m/s^2.
  for (Motion m : {Motion::kUrbanDrive, Motion::kFigureEight}) {
    TrajectoryOptions o;
    o.motion = m;
    const Trajectory traj(o);
    Kinematics prev = traj.at(0.0);
    double max_da = 0.0, max_dw = 0.0;
    for (int i = 1; i <= 120000; ++i) {
      const Kinematics k = traj.at(i * 1e-3);
      max_da = std::max(max_da, (k.a_w - prev.a_w).norm());
      max_dw = std::max(max_dw, (k.w_b - prev.w_b).norm());
      prev = k;
    }
    EXPECT_LT(max_da, 1e-2) << toString(m);
    EXPECT_LT(max_dw, 2e-3) << toString(m);
    EXPECT_GT(max_da, 1e-5) << toString(m);  // not constant
  }
}

TEST(SimTrajectory, FigureEightClosesAndCircleKeepsRadius) {
  TrajectoryOptions o;
  o.motion = Motion::kFigureEight;
  const Trajectory eight(o);
  const double period = eight.figureEightPeriod_m();
  ASSERT_GT(period, 4.0 * o.turn_radius_m);
  EXPECT_LT(eight.positionAtArc(period).norm(), 1e-9);
  EXPECT_LT((eight.positionAtArc(2.0 * period + 7.0) - eight.positionAtArc(7.0)).norm(), 1e-9);
  EXPECT_NEAR(eight.curvatureProfile().integral(period), 0.0, 1e-12);        // heading back
  EXPECT_NEAR(eight.curvatureProfile().integral(0.5 * period), 1.5 * M_PI, 1e-9);  // 270° loop
  // The two straights cross at the start point (the centre of the eight).
  EXPECT_LT(eight.positionAtArc(0.5 * period).norm(), 1e-9);

  o.motion = Motion::kCircle;
  const Trajectory circle(o);
  const Eigen::Vector3d centre(-o.turn_radius_m * std::sin(o.yaw0_rad), o.turn_radius_m * std::cos(o.yaw0_rad), 0);
  for (double t = 0.0; t < 60.0; t += 3.1) {
    const Kinematics k = circle.at(t);
    EXPECT_NEAR((k.p_w_b - centre).norm(), o.turn_radius_m, 1e-9);
    EXPECT_NEAR(k.a_w.norm(), o.speed_mps * o.speed_mps / o.turn_radius_m, 1e-12);
    EXPECT_GT(k.roll_rad, 0.0);  // left turn leans right side down
  }
}

TEST(SimTrajectory, UrbanDriveStopsTurnsAndClimbs) {
  const SimData d = simulate(idealOptions(Motion::kUrbanDrive, 120.0));
  const Trajectory& traj = *d.trajectory;
  const double V = d.options.speed_mps;
  double max_speed = 0.0, max_pitch = 0.0, min_pitch = 0.0, max_wz = 0.0, min_wz = 0.0;
  for (std::size_t i = 0; i < d.truth.size(); ++i) {
    const Kinematics k = traj.at(nsToSeconds(d.truth[i].t_ns - d.startNs()));
    max_speed = std::max(max_speed, k.speed_mps);
    max_pitch = std::max(max_pitch, k.pitch_rad);
    min_pitch = std::min(min_pitch, k.pitch_rad);
    max_wz = std::max(max_wz, d.imu[i].w_b.z());
    min_wz = std::min(min_wz, d.imu[i].w_b.z());
    const bool stopped = k.t_s <= kUrbanStop1End_s || (k.t_s >= kUrbanStop2Begin_s && k.t_s <= kUrbanStop2End_s);
    if (stopped) {
      EXPECT_EQ(d.truth[i].v_w.norm(), 0.0) << k.t_s;
      EXPECT_LT(d.imu[i].w_b.norm(), 1e-15) << k.t_s;
      EXPECT_NEAR(d.imu[i].f_b.norm(), d.g_mps2, 1e-12) << k.t_s;
    }
  }
  EXPECT_NEAR(max_speed, 1.25 * V, 1e-9);
  EXPECT_GT(traj.at(20.0).speed_mps, 0.99 * V);
  EXPECT_GT(traj.at(90.0).speed_mps, 0.99 * V);
  EXPECT_NEAR(traj.at(120.0).speed_mps, 0.0, 1e-12);
  EXPECT_NEAR(max_pitch, 2.5 * kDeg, 1e-9);
  EXPECT_NEAR(min_pitch, -2.5 * kDeg, 1e-9);
  EXPECT_GT(traj.at(38.0).p_w_b.z(), 4.0);                    // on the hill
  EXPECT_NEAR(traj.at(120.0).p_w_b.z(), 0.0, 1e-6);            // hills are symmetric
  EXPECT_GT(max_wz, 0.2);                                      // left turns
  EXPECT_LT(min_wz, -0.2);                                     // right turns
  const auto yaw_change = [&](double a, double b) { return traj.at(b).yaw_rad - traj.at(a).yaw_rad; };
  EXPECT_NEAR(yaw_change(15.0, 24.0), 90.0 * kDeg, 1e-9);
  EXPECT_NEAR(yaw_change(50.0, 59.0), -90.0 * kDeg, 1e-9);
  EXPECT_NEAR(yaw_change(85.0, 94.0), -90.0 * kDeg, 1e-9);
  EXPECT_NEAR(yaw_change(99.0, 108.0), 90.0 * kDeg, 1e-9);
  EXPECT_NEAR(yaw_change(0.0, 120.0), 30.0 * kDeg, 1e-9);
  EXPECT_GT(traj.at(120.0).p_w_b.head<2>().norm(), 200.0);
}

TEST(SimImu, StaticIsStillWithGravityOnly) {
  const SimData d = simulate(idealOptions(Motion::kStatic, 10.0));
  ASSERT_EQ(d.imu.size(), 1001u);
  for (std::size_t i = 0; i < d.imu.size(); ++i) {
    EXPECT_EQ(d.truth[i].v_w.norm(), 0.0);
    EXPECT_EQ(d.truth[i].p_w_b.norm(), 0.0);
    EXPECT_EQ(d.imu[i].w_b.norm(), 0.0);
    const Eigen::Vector3d f_expected = d.truth[i].q_w_b.conjugate() * Eigen::Vector3d(0, 0, d.g_mps2);
    EXPECT_LT((d.imu[i].f_b - f_expected).norm(), 1e-12);
  }
  EXPECT_NEAR(d.g_mps2, normalGravity(22.30, 10.0), 0.0);
  EXPECT_NEAR(std::asin(d.imu[0].f_b.x() / d.g_mps2), 2.0 * kDeg, 1e-12);  // parked nose-up 2°
  EXPECT_TRUE(d.R_v_b.isApprox(Eigen::Vector3d(1, -1, -1).asDiagonal().toDenseMatrix()));
}

TEST(SimImu, SampledIdealImuIntegratesBackToTruth) {
  // Trapezoidal strapdown on the 100 Hz ideal samples over 10 s.
  const SimData d = simulate(idealOptions(Motion::kUrbanDrive, 120.0));
  for (std::size_t i0 : {300u, 1400u, 4800u, 8400u}) {
    Eigen::Quaterniond q = d.truth[i0].q_w_b;
    Eigen::Vector3d p = d.truth[i0].p_w_b, v = d.truth[i0].v_w;
    const std::size_t i1 = i0 + 1000;
    for (std::size_t i = i0; i < i1; ++i) {
      const double dt = nsToSeconds(d.imu[i + 1].t_ns - d.imu[i].t_ns);
      const Eigen::Quaterniond q1 = (q * so3::expQ(0.5 * (d.imu[i].w_b + d.imu[i + 1].w_b) * dt)).normalized();
      const Eigen::Vector3d a0 = q * d.imu[i].f_b + d.g_w, a1 = q1 * d.imu[i + 1].f_b + d.g_w;
      p += v * dt + (a0 / 3.0 + a1 / 6.0) * dt * dt;
      v += 0.5 * (a0 + a1) * dt;
      q = q1;
    }
    EXPECT_LT((p - d.truth[i1].p_w_b).norm(), 5e-4) << i0;
    EXPECT_LT((v - d.truth[i1].v_w).norm(), 2e-4) << i0;
    EXPECT_LT(so3::logQ(d.truth[i1].q_w_b.conjugate() * q).norm(), 4e-6) << i0;
    EXPECT_GT((p - d.truth[i0].p_w_b).norm(), 10.0) << i0;
  }
}

TEST(SimImu, NoiseAndBiasWalkMatchDensities) {
  SimOptions o;
  o.motion = Motion::kUrbanDrive;
  o.duration_s = 120.0;
  o.imu_noise.gyro_bias_rw_radps2_sqrthz = 1e-4;  // large enough to measure its increments
  const SimData d = simulate(o);
  const double rate = o.imu_rate_hz, n = static_cast<double>(d.imu.size());
  const double sd_g = o.imu_noise.gyro_white_radps_sqrthz * std::sqrt(rate);
  const double sd_a = o.imu_noise.accel_white_mps2_sqrthz * std::sqrt(rate);
  Eigen::Array3d sum_g = Eigen::Array3d::Zero(), sum2_g = sum_g, sum_a = sum_g, sum2_a = sum_g, sum2_db = sum_g;
  for (std::size_t i = 0; i < d.imu.size(); ++i) {
    const ImuReading ideal = idealImu(d.trajectory->at(nsToSeconds(d.imu[i].t_ns - d.startNs())), d.g_w);
    const Eigen::Array3d e_g = (d.imu[i].w_b - ideal.w_b - d.truth[i].b_g).array();
    const Eigen::Array3d e_a = (d.imu[i].f_b - ideal.f_b - d.truth[i].b_a).array();
    sum_g += e_g, sum2_g += e_g * e_g, sum_a += e_a, sum2_a += e_a * e_a;
    if (i > 0) sum2_db += (d.truth[i].b_g - d.truth[i - 1].b_g).array().square();
  }
  for (int j = 0; j < 3; ++j) {
    EXPECT_NEAR(std::sqrt(sum2_g[j] / n) / sd_g, 1.0, 0.1) << j;
    EXPECT_NEAR(std::sqrt(sum2_a[j] / n) / sd_a, 1.0, 0.1) << j;
    EXPECT_LT(std::abs(sum_g[j] / n), 4.0 * sd_g / std::sqrt(n)) << j;
    EXPECT_LT(std::abs(sum_a[j] / n), 4.0 * sd_a / std::sqrt(n)) << j;
    const double sd_db = o.imu_noise.gyro_bias_rw_radps2_sqrthz * std::sqrt(1.0 / rate);
    EXPECT_NEAR(std::sqrt(sum2_db[j] / (n - 1)) / sd_db, 1.0, 0.1) << j;
  }
  EXPECT_TRUE(d.truth.front().b_a.isApprox(o.b_a0));
  EXPECT_TRUE(d.truth.front().b_g.isApprox(o.b_g0));
}

TEST(SimImu, DeterministicForASeed) {
  SimOptions o;
  o.duration_s = 20.0;
  o.imu_jitter_frac = 0.3;
  o.outlier_prob = 0.3;
  const SimData a = simulate(o), b = simulate(o);
  o.seed = 2;
  const SimData c = simulate(o);
  ASSERT_EQ(a.imu.size(), b.imu.size());
  for (std::size_t i = 0; i < a.imu.size(); ++i) {
    EXPECT_EQ(a.imu[i].t_ns, b.imu[i].t_ns);
    EXPECT_EQ(a.imu[i].f_b, b.imu[i].f_b);
    EXPECT_EQ(a.imu[i].w_b, b.imu[i].w_b);
  }
  ASSERT_EQ(a.gnss.size(), b.gnss.size());
  for (std::size_t i = 0; i < a.gnss.size(); ++i) EXPECT_EQ(a.gnss[i].lat_deg, b.gnss[i].lat_deg);
  EXPECT_EQ(a.gnss_is_outlier, b.gnss_is_outlier);
  EXPECT_NE(a.imu[5].f_b, c.imu[5].f_b);
  EXPECT_NE(a.gnss[5].lat_deg, c.gnss[5].lat_deg);
}

TEST(SimImu, StampsRegularOrJitteredButIncreasing) {
  SimOptions o = idealOptions(Motion::kStraight, 60.0);
  const SimData r = simulate(o);
  ASSERT_EQ(r.imu.size(), 6001u);
  EXPECT_EQ(r.imu.front().t_ns, 1'400'000'000LL * kNsPerS);
  for (std::size_t i = 1; i < r.imu.size(); ++i) ASSERT_EQ(r.imu[i].t_ns - r.imu[i - 1].t_ns, 10'000'000);

  o.imu_jitter_frac = 0.5;
  const SimData j = simulate(o);
  ASSERT_EQ(j.imu.size(), 6001u);
  double sum = 0.0, sum2 = 0.0;
  for (std::size_t i = 1; i < j.imu.size(); ++i) {
    const double dt = nsToSeconds(j.imu[i].t_ns - j.imu[i - 1].t_ns);
    ASSERT_GT(dt, 0.0);
    EXPECT_GE(dt, 0.5 * 0.01 - 1e-9);
    EXPECT_LE(dt, 1.5 * 0.01 + 1e-9);
    sum += dt, sum2 += dt * dt;
    EXPECT_EQ(j.truth[i].t_ns, j.imu[i].t_ns);
  }
  const double m = sum / 6000.0, sd = std::sqrt(sum2 / 6000.0 - m * m);
  EXPECT_NEAR(sd / 0.01, 0.5 / std::sqrt(6.0), 0.02);  // difference of two U(±f/2) jitters
  // The samples sit exactly on the trajectory at their (jittered) stamps.
  const std::size_t i = 1234;
  const ImuReading ideal = idealImu(j.trajectory->at(nsToSeconds(j.imu[i].t_ns - j.startNs())), j.g_w);
  EXPECT_LT((ideal.f_b - j.imu[i].f_b).norm(), 1e-12);
}

TEST(SimGnss, FixesFollowRateAndOutages) {
  SimOptions o = idealOptions(Motion::kUrbanDrive, 100.0);
  o.outages_s = {{20.0, 35.0}, {50.5, 52.0}};
  const SimData d = simulate(o);
  std::vector<TimeNs> expected;
  for (int k = 0; k <= 100; ++k)
    if (!(k >= 20 && k < 35) && k != 51) expected.push_back(d.startNs() + k * kNsPerS);
  std::vector<TimeNs> got;
  for (const GnssFix& f : d.gnss) got.push_back(f.t_ns);
  EXPECT_EQ(got, expected);
  EXPECT_EQ(d.gnss_is_outlier.size(), d.gnss.size());
  EXPECT_EQ(d.gnss_truth.size(), d.gnss.size());

  o.gnss_rate_hz = 5.0;
  o.outages_s.clear();
  const SimData f = simulate(o);
  ASSERT_EQ(f.gnss.size(), 501u);
  for (const GnssFix& fix : f.gnss) EXPECT_EQ(fix.t_ns % 200'000'000, 0);
}

TEST(SimGnss, NoiseOutliersAndReportedSigma) {
  SimOptions o = idealOptions(Motion::kFigureEight, 600.0);
  o.outlier_prob = 0.2;
  o.gnss_reported_sd_scale = 1.5;
  const SimData d = simulate(o);
  ASSERT_EQ(d.gnss.size(), 601u);
  const Eigen::Vector3d sd(1.0, 1.0, 2.0);
  int outliers = 0, inliers = 0;
  Eigen::Array3d sum2 = Eigen::Array3d::Zero();
  for (std::size_t i = 0; i < d.gnss.size(); ++i) {
    const GnssFix& f = d.gnss[i];
    const TruthState& t = d.gnss_truth[i];
    EXPECT_EQ(t.t_ns, f.t_ns);
    const Eigen::Vector3d p_ant = t.p_w_b + t.q_w_b * o.l_b_ant;
    double lat = 0.0, lon = 0.0, h = 0.0;  // the noise is drawn in the ENU frame at the true antenna
    d.frame.toLlh(p_ant, &lat, &lon, &h);
    const Eigen::Vector3d e_enu =
        d.frame.R_w_enuAt(lat, lon).transpose() * (d.frame.toEnu(f.lat_deg, f.lon_deg, f.h_m) - p_ant);
    EXPECT_LT((e_enu - d.gnss_error_enu_m[i]).norm(), 1e-8);
    EXPECT_TRUE(f.cov_enu_m2.isApprox(Eigen::Vector3d(2.25, 2.25, 9.0).asDiagonal().toDenseMatrix()));
    EXPECT_EQ(f.quality, 5);
    if (d.gnss_is_outlier[i]) {
      ++outliers;
      EXPECT_NEAR(e_enu.norm(), o.outlier_mag_m, 5.0 * std::sqrt(6.0));
    } else {
      ++inliers;
      EXPECT_LT(e_enu.cwiseQuotient(sd).cwiseAbs().maxCoeff(), 5.0);
      sum2 += e_enu.cwiseQuotient(sd).array().square();
    }
  }
  EXPECT_NEAR(outliers / 601.0, 0.2, 0.06);
  for (int j = 0; j < 3; ++j) EXPECT_NEAR(std::sqrt(sum2[j] / inliers), 1.0, 0.1) << j;
}

TEST(SimGnss, LeverArmAndAntennaVelocity) {
  SimOptions o = idealOptions(Motion::kFigureEight, 30.0);
  o.gnss_sigma_h_m = o.gnss_sigma_v_m = 1e-5;
  o.gnss_velocity = true;
  o.gnss_vel_sigma_mps = 1e-5;
  o.gnss_rate_hz = 10.0;
  const SimData d = simulate(o);
  double max_lever_v = 0.0;
  for (std::size_t i = 1; i + 1 < d.gnss.size(); ++i) {
    const GnssFix& f = d.gnss[i];
    const TruthState& t = d.gnss_truth[i];
    const Eigen::Vector3d p_fix = d.frame.toEnu(f.lat_deg, f.lon_deg, f.h_m);
    EXPECT_LT((p_fix - (t.p_w_b + t.q_w_b * o.l_b_ant)).norm(), 1e-4);
    ASSERT_TRUE(f.has_velocity);
    // Antenna velocity = central difference of antenna positions (0.1 s apart).
    const Eigen::Vector3d p_prev = d.frame.toEnu(d.gnss[i - 1].lat_deg, d.gnss[i - 1].lon_deg, d.gnss[i - 1].h_m);
    const Eigen::Vector3d p_next = d.frame.toEnu(d.gnss[i + 1].lat_deg, d.gnss[i + 1].lon_deg, d.gnss[i + 1].h_m);
    EXPECT_LT((f.v_enu_mps - (p_next - p_prev) / 0.2).norm(), 0.01);
    max_lever_v = std::max(max_lever_v, (f.v_enu_mps - t.v_w).norm());
  }
  EXPECT_GT(max_lever_v, 0.1);  // the lever arm is felt in the turns (w_b x l)
}

TEST(SimData, TruthInterpolationAndValidation) {
  const SimData d = simulate(idealOptions(Motion::kUrbanDrive, 30.0));
  EXPECT_EQ(d.truthAt(d.truth[700].t_ns).p_w_b, d.truth[700].p_w_b);
  const TimeNs mid = d.truth[1500].t_ns + 4'000'000;
  const TruthState a = d.truthAt(mid), b = d.truthExactAt(mid);
  EXPECT_LT((a.p_w_b - b.p_w_b).norm(), 1e-4);
  EXPECT_LT((a.v_w - b.v_w).norm(), 1e-3);
  EXPECT_LT(so3::logQ(a.q_w_b.conjugate() * b.q_w_b).norm(), 1e-5);
  EXPECT_GT((a.p_w_b - d.truth[1500].p_w_b).norm(), 0.01);

  SimOptions o;
  EXPECT_TRUE(o.validate().ok());
  o.imu_jitter_frac = 1.0;
  EXPECT_FALSE(o.validate().ok());
  o = SimOptions();
  o.start_gps_s = 1.4e9 + 0.5;
  EXPECT_FALSE(o.validate().ok());
  o = SimOptions();
  o.gnss_sigma_v_m = 0.0;
  EXPECT_EQ(o.validate().code(), StatusCode::kInvalidArgument);
}

TEST(SimImu, EarthRateOptionAddsEarthRotation) {
  SimOptions o = idealOptions(Motion::kStatic, 1.0);
  o.earth_rate = true;
  const SimData d = simulate(o);
  const Eigen::Vector3d w_ie_b = d.truth[0].q_w_b.conjugate() * earthRateEnu(o.origin_lat_deg);
  EXPECT_LT((d.imu[0].w_b - w_ie_b).norm(), 1e-15);
  EXPECT_NEAR(d.imu[0].w_b.norm(), 7.292115e-5, 1e-10);
}

}  // namespace
}  // namespace rtfgo::sim

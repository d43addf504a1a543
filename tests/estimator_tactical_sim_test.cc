// A tactical-grade IMU in the full physics of an Earth-fixed frame (Earth rate,
// Coriolis, normal gravity at the point: sim/ with earth_rate and
// wgs84_gravity), 60 s GNSS outages every 150 s at 15 m/s. The estimator runs its
// default options with the tactical preset (which bridges 90 s), and the
// Earth-fixed physics on (the preset's) or off (EstimatorOptions::earth_rotation,
// estimator/earth_model.h). Issue 18's target is a real-time horizontal RMSE over
// the outages <= 2 m (full-mechanization EKF peers: 2.5 m), with no outage ending
// in a reset.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "io/imu_presets.h"
#include "rtfgo/estimator.h"
#include "sim/simulator.h"

namespace rtfgo {
namespace {

constexpr double kDegToRad = M_PI / 180.0;

// The tactical preset (config/imu-presets/tactical.json): the simulator draws
// its IMU from the preset's own noise figures, and the estimator runs with it.
EstimatorOptions tacticalPreset() {
  EstimatorOptions o;
  const Status st = io::applyImuPreset("tactical", &o);
  EXPECT_TRUE(st.ok()) << st.toString();
  return o;
}

struct OutageResult {
  double rmse_h_m = std::numeric_limits<double>::infinity();
  double max_h_m = 0.0;
  int resets = 0;
  int outage_epochs = 0;
};

// Real-time (current) horizontal error over the outages, on the 1 Hz grid; the
// first second of each outage is the last fix's own epoch and is left out.
OutageResult runOutages(const sim::SimData& d, bool earth_rotation, double bias_tau_s = 0.0) {
  EstimatorOptions o = tacticalPreset();  // the defaults and the preset, with the dataset's facts
  o.l_b_ant_m = d.options.l_b_ant;
  o.R_v_b = d.R_v_b;
  o.earth_rotation = earth_rotation;
  o.imu.bias_tau_s = bias_tau_s;
  o.max_solve_time_s = 10.0;  // no wall-clock cap: the result must not depend on the machine
  OutageResult r;
  auto est = Estimator::create(o);
  EXPECT_TRUE(est.ok());
  if (!est.ok()) return r;
  const TimeNs t0 = d.imu.front().t_ns;
  auto inOutage = [&](TimeNs t) {
    const double s = nsToSeconds(t - t0);
    for (const auto& w : d.options.outages_s)
      if (s >= w.first + 1.0 && s < w.second) return true;
    return false;
  };
  double sum_m2 = 0.0;
  std::size_t g = 0;
  TimeNs next_grid = t0 + kNsPerS;
  for (const ImuSample& s : d.imu) {
    EXPECT_TRUE(est.value()->addImu(s).ok());
    for (; g < d.gnss.size() && d.gnss[g].t_ns <= s.t_ns; ++g) {
      auto u = est.value()->addGnss(d.gnss[g]);
      EXPECT_TRUE(u.ok());
      if (!u.ok()) continue;
      for (const UpdateSummary& x : u.value()) r.resets += x.reset ? 1 : 0;
    }
    if (s.t_ns < next_grid) continue;
    next_grid += kNsPerS;
    if (!inOutage(s.t_ns)) continue;
    const Estimate e = est.value()->current(s.t_ns);
    const Eigen::Vector3d p = d.frame.toEnu(e.lat_deg, e.lon_deg, e.h_m);
    const double err_h = (p - d.truthAt(s.t_ns).p_w_b).head<2>().norm();
    sum_m2 += err_h * err_h;
    r.max_h_m = std::max(r.max_h_m, err_h);
    ++r.outage_epochs;
  }
  if (r.outage_epochs > 0) r.rmse_h_m = std::sqrt(sum_m2 / r.outage_epochs);
  return r;
}

sim::SimOptions tacticalDrive(sim::Motion motion) {
  sim::SimOptions so;
  so.motion = motion;
  so.speed_mps = 15.0;
  so.turn_radius_m = 120.0;
  so.duration_s = 470.0;
  so.outages_s = {{90.0, 150.0}, {240.0, 300.0}, {390.0, 450.0}};
  so.imu_noise = tacticalPreset().imu;
  so.b_a0 = Eigen::Vector3d(0.008, -0.006, 0.01);                  // ~1 mg
  so.b_g0 = Eigen::Vector3d(3.0, -2.0, 2.5) * kDegToRad / 3600.0;  // a few deg/h
  so.gnss_sigma_h_m = 0.5;
  so.gnss_sigma_v_m = 1.0;
  so.earth_rate = true;
  so.wgs84_gravity = true;
  return so;
}

void expectBridged(sim::Motion motion, double max_rmse_h_m) {
  sim::SimOptions so = tacticalDrive(motion);
  for (std::uint64_t seed : {1u, 2u}) {
    SCOPED_TRACE(seed);
    so.seed = seed;
    const sim::SimData d = sim::simulate(so);
    const OutageResult full = runOutages(d, true);
    const OutageResult flat = runOutages(d, false);
    std::printf(
        "%s seed %d, 3 x 60 s outages: horizontal RMSE %.2f m (max %.2f, %d resets) with the Earth "
        "model, %.2f m (max %.2f, %d resets) without\n",
        sim::toString(motion), static_cast<int>(seed), full.rmse_h_m, full.max_h_m, full.resets, flat.rmse_h_m,
        flat.max_h_m, flat.resets);
    EXPECT_GT(full.outage_epochs, 150);
    EXPECT_LT(full.rmse_h_m, max_rmse_h_m);
    EXPECT_EQ(full.resets, 0);
    EXPECT_LT(full.rmse_h_m, 0.25 * flat.rmse_h_m);
  }
}

// Car-like driving: straights, 90° turns at 2.5 m/s² lateral, hills and stops.
TEST(EstimatorTactical, UrbanDriveOutagesAreBridgedWithinTwoMetres) { expectBridged(sim::Motion::kUrbanDrive, 2.0); }

// Continuous turning at 1.9 m/s² lateral: a heading error becomes a lateral
// acceleration error for the whole outage, the hardest case for dead reckoning.
// The first outage, 90 s after a cold start, comes before the horizontal gyro
// bias is learnt (its error is then about the bias itself).
TEST(EstimatorTactical, FigureEightOutagesStayWithinMetres) { expectBridged(sim::Motion::kFigureEight, 4.0); }

// The Gauss-Markov bias model (imu.bias_tau_s) through the whole estimator:
// with a correlation time far beyond the run it is the random walk; with 300 s,
// a bias that in truth does not decay is pulled towards zero between fixes (a
// model error that can cost a reset), and the outages must still be bridged.
TEST(EstimatorTactical, GaussMarkovBiasModelRunsThroughTheOutages) {
  sim::SimOptions so = tacticalDrive(sim::Motion::kUrbanDrive);
  so.seed = 1;
  const sim::SimData d = sim::simulate(so);
  const OutageResult rw = runOutages(d, true);
  const OutageResult long_gm = runOutages(d, true, 1e6);
  const OutageResult gm = runOutages(d, true, 300.0);
  std::printf("urban-drive seed 1: random walk %.3f m, Gauss-Markov tau 1e6 s %.3f m, tau 300 s %.3f m\n", rw.rmse_h_m,
              long_gm.rmse_h_m, gm.rmse_h_m);
  EXPECT_NEAR(long_gm.rmse_h_m, rw.rmse_h_m, 0.02 * rw.rmse_h_m);
  EXPECT_EQ(long_gm.resets, rw.resets);
  EXPECT_GT(gm.outage_epochs, 150);
  EXPECT_LT(gm.rmse_h_m, 3.0);
}

// A parked gyro reads its bias plus the Earth rate (15 deg/h, three times the
// tactical preset's turn-on sigma): the cold start must take the Earth rate out
// of the static mean, or the tight bias prior holds a bias 15 deg/h off.
TEST(EstimatorTactical, ColdStartGyroBiasIsNetOfTheEarthRate) {
  sim::SimOptions so = tacticalDrive(sim::Motion::kUrbanDrive);
  so.duration_s = 30.0;
  so.outages_s.clear();
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    SCOPED_TRACE(seed);
    so.seed = seed;
    const sim::SimData d = sim::simulate(so);
    EstimatorOptions o = tacticalPreset();
    o.l_b_ant_m = d.options.l_b_ant;
    o.R_v_b = d.R_v_b;
    o.max_solve_time_s = 10.0;
    auto est = Estimator::create(o);
    ASSERT_TRUE(est.ok());
    std::size_t g = 0;
    double first_err_radps = -1.0;
    for (const ImuSample& s : d.imu) {
      ASSERT_TRUE(est.value()->addImu(s).ok());
      for (; g < d.gnss.size() && d.gnss[g].t_ns <= s.t_ns; ++g) ASSERT_TRUE(est.value()->addGnss(d.gnss[g]).ok());
      const Estimate e = est.value()->current(s.t_ns);
      if (e.status == EstimateStatus::kFused && first_err_radps < 0.0) {
        first_err_radps = (e.b_g - d.truthAt(s.t_ns).b_g).norm();
      }
    }
    std::printf("seed %d: gyro bias error at the first fused state %.2f deg/h (Earth rate 15.04 deg/h)\n",
                static_cast<int>(seed), first_err_radps / kDegToRad * 3600.0);
    ASSERT_GE(first_err_radps, 0.0);
    // The static mean over the 5 s stop has ~2.7 deg/h of ARW noise per axis.
    EXPECT_LT(first_err_radps / kDegToRad * 3600.0, 8.0);
  }
}

}  // namespace
}  // namespace rtfgo

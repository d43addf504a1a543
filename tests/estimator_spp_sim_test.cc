// The estimator on single-point-like GNSS (what the RTFGO paper fed its smoother):
// sparse fixes (40 % of the epochs), white noise larger than reported, a slowly
// varying bias of several metres, 10 % blunders of 50-300 m (half of them mostly
// vertical: height jumps), an outage and a run of consistent outliers. With the
// default options the real-time estimate must stay near the truth, never diverge,
// and its covariance must cover its error.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "rtfgo/estimator.h"
#include "sim/simulator.h"
#include "tests/support/sim_noise.h"

namespace rtfgo {
namespace {

struct SppScenario {
  double duration_s = 300.0;
  double keep_fraction = 0.4;      // fixes solved
  double outlier_fraction = 0.1;   // blunders among them
  std::vector<std::pair<double, double>> outages_s = {{100.0, 140.0}};
  // [start, end) of a run where every fix carries the same offset (a multipath
  // solution locked on a reflection), s, and that offset, ENU m.
  std::pair<double, double> consistent_run_s = {200.0, 212.0};
  Eigen::Vector3d consistent_offset_m = {40.0, 30.0, 45.0};
};

sim::SimData sppDrive(std::uint64_t seed, const SppScenario& sc) {
  sim::SimOptions so;
  so.motion = sim::Motion::kUrbanDrive;
  so.duration_s = sc.duration_s;
  so.seed = seed;
  so.imu_noise = test::simMemsNoise();
  so.gnss_sigma_h_m = 3.0;  // reported 2 m / 5 m below: understated
  so.gnss_sigma_v_m = 6.0;
  so.outages_s = sc.outages_s;
  sim::SimData d = sim::simulate(so);
  std::mt19937_64 rng(seed * 7919 + 17);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<GnssFix> kept;
  const TimeNs t0 = d.imu.front().t_ns;
  for (GnssFix f : d.gnss) {
    if (u(rng) > sc.keep_fraction) continue;
    const double t = nsToSeconds(f.t_ns - t0);
    Eigen::Vector3d p = d.frame.toEnu(f.lat_deg, f.lon_deg, f.h_m);
    p += Eigen::Vector3d(3.0 * std::sin(2 * M_PI * t / 170.0), 3.0 * std::cos(2 * M_PI * t / 230.0),
                         5.0 * std::sin(2 * M_PI * t / 310.0));
    if (t >= sc.consistent_run_s.first && t < sc.consistent_run_s.second) {
      p += sc.consistent_offset_m;
    } else if (u(rng) < sc.outlier_fraction) {
      Eigen::Vector3d dir(g(rng), g(rng), g(rng));
      if (u(rng) < 0.5) dir.z() *= 4.0;
      p += (50.0 + 250.0 * u(rng)) * dir.normalized();
    }
    d.frame.toLlh(p, &f.lat_deg, &f.lon_deg, &f.h_m);
    f.cov_enu_m2 = Eigen::Vector3d(4.0, 4.0, 25.0).asDiagonal();
    kept.push_back(f);
  }
  d.gnss = kept;
  return d;
}

struct SppRun {
  double rmse_m = 0.0, max_m = 0.0, tail_rmse_m = 0.0, misleading_pct = 0.0, a10_pct = 0.0;
  double gnss_rmse_m = 0.0, gnss_a10_pct = 0.0;  // the fixes themselves, same grid
};

// Real time: the current estimate on the 1 Hz grid, scored as rtfgo-replay scores it
// (A(10) over every grid epoch, an epoch without an estimate counting as a miss); the
// GNSS-only figures from the fixes on the same grid. tail: the last 60 s (recovery).
SppRun runRealTime(const sim::SimData& d, const EstimatorOptions& o) {
  SppRun r;
  auto est = Estimator::create(o);
  EXPECT_TRUE(est.ok());
  if (!est.ok()) return r;
  const TimeNs t0 = d.imu.front().t_ns, t_tail = d.imu.back().t_ns - secondsToNs(60.0);
  std::size_t g = 0;
  double s2 = 0.0, tail2 = 0.0, gs2 = 0.0;
  int n = 0, n_tail = 0, mis = 0, a10 = 0, grid = 0, gn = 0, g10 = 0;
  TimeNs next_grid = t0 + secondsToNs(1.0);
  for (const ImuSample& s : d.imu) {
    EXPECT_TRUE(est.value()->addImu(s).ok());
    for (; g < d.gnss.size() && d.gnss[g].t_ns <= s.t_ns; ++g) {
      EXPECT_TRUE(est.value()->addGnss(d.gnss[g]).ok());
      const Eigen::Vector3d z = d.frame.toEnu(d.gnss[g].lat_deg, d.gnss[g].lon_deg, d.gnss[g].h_m);
      const double e = (z - d.truthAt(d.gnss[g].t_ns).p_w_b).norm();
      gs2 += e * e;
      ++gn;
      if (e <= 10.0) ++g10;
    }
    if (s.t_ns < next_grid) continue;
    next_grid += secondsToNs(1.0);
    ++grid;
    const Estimate e = est.value()->current(s.t_ns);
    if (e.status != EstimateStatus::kFused && e.status != EstimateStatus::kPropagating) continue;
    const Eigen::Vector3d err = d.frame.toEnu(e.lat_deg, e.lon_deg, e.h_m) - d.truthAt(e.t_ns).p_w_b;
    s2 += err.squaredNorm();
    r.max_m = std::max(r.max_m, err.norm());
    ++n;
    if (err.norm() <= 10.0) ++a10;
    if (e.t_ns >= t_tail) {
      tail2 += err.squaredNorm();
      ++n_tail;
    }
    if (err.cwiseQuotient(e.cov_p_m2.diagonal().cwiseSqrt()).squaredNorm() > 11.34) ++mis;
  }
  r.rmse_m = n > 0 ? std::sqrt(s2 / n) : std::numeric_limits<double>::infinity();
  r.tail_rmse_m = n_tail > 0 ? std::sqrt(tail2 / n_tail) : std::numeric_limits<double>::infinity();
  r.misleading_pct = n > 0 ? 100.0 * mis / n : 100.0;
  r.a10_pct = grid > 0 ? 100.0 * a10 / grid : 0.0;
  r.gnss_rmse_m = gn > 0 ? std::sqrt(gs2 / gn) : 0.0;
  r.gnss_a10_pct = grid > 0 ? 100.0 * g10 / grid : 0.0;
  return r;
}

EstimatorOptions defaultsFor(const sim::SimData& d) {
  EstimatorOptions o;  // the defaults = config/estimator.json
  o.imu = d.options.imu_noise;
  o.l_b_ant_m = d.options.l_b_ant;
  o.R_v_b = d.R_v_b;
  return o;
}

// The real-time bar for single-point input (<= 0.9 x GNSS-only RMSE with A(10)
// at least GNSS-only's), a covariance that covers the error (NEES above chi^2(3, 0.99)
// in at most 5 % of the epochs), no divergence (every error below 80 m while blunders
// reach 300 m) and recovery (the last minute within 15 m), on eight drives. Seed 1
// starts among blunders; seed 7 starts again after its outage inside the run of
// consistent outliers and must recover from that wrong start.
TEST(EstimatorSpp, RealTimeStaysNearTheTruthAndCoversItsError) {
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const sim::SimData d = sppDrive(seed, SppScenario{});
    const SppRun r = runRealTime(d, defaultsFor(d));
    std::printf("seed %d: real time RMSE %.1f m (GNSS-only %.1f m), max %.1f m, last 60 s %.1f m, A(10) %.1f %% "
                "(GNSS-only %.1f %%), misleading %.1f %%\n",
                static_cast<int>(seed), r.rmse_m, r.gnss_rmse_m, r.max_m, r.tail_rmse_m, r.a10_pct, r.gnss_a10_pct,
                r.misleading_pct);
    EXPECT_LE(r.rmse_m, 0.9 * r.gnss_rmse_m);
    EXPECT_GE(r.a10_pct, r.gnss_a10_pct);
    EXPECT_LE(r.misleading_pct, 5.0);
    EXPECT_LT(r.max_m, 80.0);
    EXPECT_LT(r.tail_rmse_m, 15.0);
  }
}

}  // namespace
}  // namespace rtfgo

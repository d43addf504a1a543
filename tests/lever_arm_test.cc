// Online antenna lever-arm estimation (options.estimate_lever_arm) against the
// simulator: the configured lever arm is wrong by ~1 m horizontally; with the
// estimate on, the horizontal components converge to the truth in a drive with
// turns and the position error drops; with it off the lever arm stays as given.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "rtfgo/estimator.h"
#include "sim/simulator.h"
#include "tests/support/sim_noise.h"

namespace rtfgo {
namespace {

struct LeverRun {
  Eigen::Vector3d lever = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  double rmse_after_60s_m = std::numeric_limits<double>::infinity();
};

LeverRun run(const sim::SimData& d, const EstimatorOptions& o) {
  auto est = Estimator::create(o);
  EXPECT_TRUE(est.ok()) << est.status().toString();
  LeverRun r;
  double s = 0.0;
  int n = 0;
  std::size_t g = 0;
  for (const ImuSample& imu : d.imu) {
    EXPECT_TRUE(est.value()->addImu(imu).ok());
    for (; g < d.gnss.size() && d.gnss[g].t_ns <= imu.t_ns; ++g) {
      EXPECT_TRUE(est.value()->addGnss(d.gnss[g]).ok());
      const Estimate e = est.value()->current(d.gnss[g].t_ns);
      if (e.status != EstimateStatus::kFused || nsToSeconds(e.t_ns - d.startNs()) < 60.0) continue;
      s += (d.frame.toEnu(e.lat_deg, e.lon_deg, e.h_m) - d.truthAt(e.t_ns).p_w_b).squaredNorm();
      ++n;
    }
  }
  r.lever = est.value()->antennaLeverArm();
  if (n > 0) r.rmse_after_60s_m = std::sqrt(s / n);
  return r;
}

TEST(LeverArm, OnlineEstimateRecoversHorizontalLeverArm) {
  sim::SimOptions so;
  so.motion = sim::Motion::kFigureEight;  // turns make the horizontal lever arm observable
  so.duration_s = 240.0;
  so.seed = 21;
  so.imu_noise = test::simMemsNoise();
  so.gnss_sigma_h_m = 0.3;
  so.gnss_sigma_v_m = 0.6;
  so.l_b_ant = Eigen::Vector3d(0.8, -0.6, 0.3);  // the truth
  const sim::SimData d = sim::simulate(so);

  EstimatorOptions o;
  o.imu = so.imu_noise;
  o.R_v_b = d.R_v_b;
  o.gnss_cov_scale = 1.0;
  o.nhc = false;
  o.estimate_time_offset = false;  // t_d v mimics a forward lever arm (config/README.md): one at a time
  o.l_b_ant_m = Eigen::Vector3d(0.0, 0.0, 0.3);  // configured: 1 m off horizontally
  o.lever_arm_sigma_m = 1.0;

  const LeverRun fixed = run(d, o);
  EXPECT_LT((fixed.lever - o.l_b_ant_m).norm(), 1e-12) << "off: the configured lever arm is used as is";

  o.estimate_lever_arm = true;
  const LeverRun online = run(d, o);
  ASSERT_TRUE(online.lever.allFinite());
  EXPECT_LT((online.lever - so.l_b_ant).head<2>().norm(), 0.15)
      << "estimated " << online.lever.transpose() << " truth " << so.l_b_ant.transpose();
  EXPECT_LT(online.rmse_after_60s_m, 0.8 * fixed.rmse_after_60s_m)
      << "online " << online.rmse_after_60s_m << " m, fixed " << fixed.rmse_after_60s_m << " m";
}

TEST(LeverArm, CorrectLeverArmStaysPut) {
  sim::SimOptions so;
  so.motion = sim::Motion::kUrbanDrive;
  so.duration_s = 120.0;
  so.seed = 22;
  so.imu_noise.accel_bias_prior_mps2 = 0.1;
  const sim::SimData d = sim::simulate(so);
  EstimatorOptions o;
  o.imu = so.imu_noise;
  o.R_v_b = d.R_v_b;
  o.gnss_cov_scale = 1.0;
  o.nhc = false;
  o.estimate_time_offset = false;  // t_d v mimics a forward lever arm (config/README.md): one at a time
  o.l_b_ant_m = so.l_b_ant;
  o.estimate_lever_arm = true;
  const LeverRun r = run(d, o);
  ASSERT_TRUE(r.lever.allFinite());
  EXPECT_LT((r.lever - so.l_b_ant).head<2>().norm(), 0.2) << r.lever.transpose();
}

}  // namespace
}  // namespace rtfgo

// Our single-point solution (gnss/single_point.h, tools/spp/spp_run.h) against
// RTKLIB's rnx2rtkp with the options of urbannav-hk-mu1/rinex/spp.conf (the
// issue's acceptance test): on the UrbanNav M8T and F9P files (reference: the
// shared gnss_*_spp.pos, rnx2rtkp outputs of those files) and on walk-0827
// (reference: rnx2rtkp run here), the horizontal position is within 0.5 m of
// rnx2rtkp's on >= 95 % of the epochs both solve, and both solve nearly the
// same epochs. Also: the measurement list at a solution (the tightly coupled
// factors' input) reproduces the pseudoranges, and the Doppler velocity of the
// walk matches rnx2rtkp's. Skips without the shared data (and rnx2rtkp for
// the walk).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "gnss/geodetic.h"
#include "gnss/rinex_nav.h"
#include "gnss/rinex_obs.h"
#include "gnss/single_point.h"
#include "rtfgo/io/rtklib_pos.h"
#include "tests/support/test_files.h"
#include "tools/spp/spp_run.h"

namespace rtfgo::gnss {
namespace {

const std::string kUrban = "/urbannav-hk-mu1";

// The options of spp.conf, after checking the file still says so.
SppOptions sppConfOptions(const std::string& conf_path) {
  std::ifstream in(conf_path);
  std::map<std::string, std::string> kv;
  std::string line;
  while (std::getline(in, line)) {
    const std::size_t eq = line.find('=');
    if (eq == std::string::npos) continue;
    std::string k = line.substr(0, eq), v = line.substr(eq + 1);
    k.erase(k.find_last_not_of(' ') + 1);
    v.erase(0, v.find_first_not_of(' '));
    v.erase(v.find_last_not_of(" \r") + 1);
    kv[k] = v;
  }
  EXPECT_EQ(kv["pos1-posmode"], "single");
  EXPECT_EQ(kv["pos1-frequency"], "l1");
  EXPECT_EQ(kv["pos1-elmask"], "15");
  EXPECT_EQ(kv["pos1-snrmask_r"], "off");
  EXPECT_EQ(kv["pos1-ionoopt"], "brdc");
  EXPECT_EQ(kv["pos1-tropopt"], "sbas");
  EXPECT_EQ(kv["pos1-sateph"], "brdc");
  EXPECT_EQ(kv["pos1-navsys"], "33");  // GPS (1) + BeiDou (32)
  SppOptions o;
  o.measurement.elevation_mask_rad = 15.0 * M_PI / 180.0;
  o.measurement.systems = {true, false, false, true, false, false};
  o.measurement.ionosphere = IonosphereModel::kBroadcastKlobuchar;
  o.measurement.troposphere = TroposphereModel::kSbasMops;
  return o;
}

struct Agreement {
  int ours = 0, ref = 0, common = 0;
  double fraction_within = 0.0, median_m = 0.0, p95_m = 0.0, max_m = 0.0;
};

Agreement compare(const std::vector<SppSolution>& ours, const std::vector<GnssFix>& ref) {
  Agreement a;
  a.ours = static_cast<int>(ours.size());
  a.ref = static_cast<int>(ref.size());
  std::map<TimeNs, const GnssFix*> by_ms;  // the .pos stamps have 3 decimals
  for (const GnssFix& f : ref) by_ms[(f.t_ns + 500000) / 1000000] = &f;
  std::vector<double> d;
  for (const SppSolution& s : ours) {
    auto it = by_ms.find((s.t_ns + 500000) / 1000000);
    if (it == by_ms.end()) continue;
    const Geodetic g{it->second->lat_deg * M_PI / 180.0, it->second->lon_deg * M_PI / 180.0, it->second->h_m};
    const Eigen::Vector3d enu = enuFromEcef(g) * (s.p_e_m - geodeticToEcef(g));
    d.push_back(enu.head<2>().norm());
  }
  a.common = static_cast<int>(d.size());
  if (d.empty()) return a;
  std::sort(d.begin(), d.end());
  a.fraction_within =
      static_cast<double>(std::count_if(d.begin(), d.end(), [](double x) { return x <= 0.5; })) / d.size();
  a.median_m = d[d.size() / 2];
  a.p95_m = d[static_cast<std::size_t>(0.95 * (d.size() - 1))];
  a.max_m = d.back();
  return a;
}

void expectAgreement(const std::string& name, const Agreement& a) {
  std::printf(
      "[ rnx2rtkp ] %s: ours %d, rnx2rtkp %d, both %d epochs; horizontal within 0.5 m: %.1f %%, median %.4f m, "
      "95 %% %.4f m, max %.4f m\n",
      name.c_str(), a.ours, a.ref, a.common, 100.0 * a.fraction_within, a.median_m, a.p95_m, a.max_m);
  EXPECT_GE(a.fraction_within, 0.95) << name;
  // Both must solve nearly the same epochs (a solver validating almost nothing
  // would pass the first check on a handful).
  EXPECT_GE(a.common, 0.9 * a.ref) << name;
  EXPECT_GE(a.common, 0.9 * a.ours) << name;
  EXPECT_GT(a.common, 100) << name;
}

void runUrbanNav(const std::string& obs_name, const std::string& ref_name) {
  const std::string dir = test::sharedDataDir() + kUrban;
  if (!std::ifstream(dir + "/rinex/" + obs_name)) GTEST_SKIP() << "shared data not found at " << dir;
  tools::SppRunOptions o;
  o.obs_path = dir + "/rinex/" + obs_name;
  o.nav_paths = {dir + "/rinex/hksc137c.21n", dir + "/rinex/hksc137c.21f"};
  o.spp = sppConfOptions(dir + "/rinex/spp.conf");
  o.out_path = test::tempPath("spp", obs_name + ".pos");
  auto run = tools::runSpp(o);
  ASSERT_TRUE(run.ok()) << run.status().toString();
  auto ref = io::readRtklibPos(dir + "/" + ref_name);
  ASSERT_TRUE(ref.ok()) << ref.status().toString();
  expectAgreement(obs_name, compare(run->solutions, ref.value()));
  // Our .pos re-reads with the project's reader, row for row.
  auto back = io::readRtklibPos(o.out_path);
  ASSERT_TRUE(back.ok()) << back.status().toString();
  ASSERT_EQ(back->size(), run->solutions.size());
  // The sd columns (solution covariance) are rnx2rtkp's to the printed 0.1 mm.
  std::map<TimeNs, const GnssFix*> by_t;
  for (const GnssFix& f : ref.value()) by_t[f.t_ns] = &f;
  int same_sd = 0;
  for (const GnssFix& f : back.value()) {
    auto it = by_t.find(f.t_ns);
    if (it == by_t.end()) continue;
    const Eigen::Vector3d sd_ours = f.cov_enu_m2.diagonal().cwiseSqrt(),
                          sd_ref = it->second->cov_enu_m2.diagonal().cwiseSqrt();
    same_sd += (sd_ours - sd_ref).cwiseAbs().maxCoeff() <= 2e-4 ? 1 : 0;
  }
  EXPECT_GE(same_sd, 0.95 * back->size());
}

TEST(SinglePoint, MatchesRnx2rtkpOnUrbanNavM8t) {
  runUrbanNav("UrbanNav-HK-Medium-Urban-1.ublox.m8t.GC.obs", "gnss_m8t_spp.pos");
}

TEST(SinglePoint, MatchesRnx2rtkpOnUrbanNavF9p) {
  runUrbanNav("UrbanNav-HK-Medium-Urban-1.ublox.f9p.obs", "gnss_f9p_spp.pos");
}

TEST(SinglePoint, MatchesRnx2rtkpOnWalk) {
  const std::string data = test::sharedDataDir();
  const std::string dir = data + "/walk-0827/rinex";
  if (!std::ifstream(dir + "/gnss_1730.obs")) GTEST_SKIP() << "shared data not found at " << dir;
  if (std::system("command -v rnx2rtkp >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "rnx2rtkp (package rtklib) not installed";
  const std::string conf = data + kUrban + "/rinex/spp.conf";
  // spp.conf plus the velocity columns (RTKLIB estvel(), the Doppler solution).
  const std::string conf_vel = test::tempPath("spp", "spp_vel.conf");
  {
    std::ifstream in(conf);
    std::ofstream out(conf_vel);
    out << in.rdbuf() << "\nout-outvel         =on\n";
  }
  const std::string ref_path = test::tempPath("spp", "walk_rnx2rtkp.pos");
  const std::string cmd = "rnx2rtkp -k '" + conf_vel + "' -o '" + ref_path + "' '" + dir + "/gnss_1730.obs' '" + dir +
                          "/gnss_1730.nav' >/dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  tools::SppRunOptions o;
  o.obs_path = dir + "/gnss_1730.obs";
  o.nav_paths = {dir + "/gnss_1730.nav"};
  o.spp = sppConfOptions(conf);
  auto run = tools::runSpp(o);
  ASSERT_TRUE(run.ok()) << run.status().toString();
  auto ref = io::readRtklibPos(ref_path);
  ASSERT_TRUE(ref.ok()) << ref.status().toString();
  expectAgreement("walk-0827", compare(run->solutions, ref.value()));
  // Doppler velocity against rnx2rtkp's, ENU. RTKLIB 2.4.3's resdop() adds the
  // Sagnac rate with the opposite sign of d(sagnac_m)/dt; the two solutions
  // differ by twice that term mapped into the velocity (~1.2 cm/s here).
  std::map<TimeNs, const GnssFix*> by_ms;
  for (const GnssFix& f : ref.value()) by_ms[(f.t_ns + 500000) / 1000000] = &f;
  std::vector<double> dv;
  for (const SppSolution& s : run->solutions) {
    auto it = by_ms.find((s.t_ns + 500000) / 1000000);
    if (it == by_ms.end() || !it->second->has_velocity || !s.has_velocity) continue;
    const Eigen::Vector3d v_enu = enuFromEcef(ecefToGeodetic(s.p_e_m)) * s.v_e_mps;
    dv.push_back((v_enu - it->second->v_enu_mps).norm());
  }
  ASSERT_GT(dv.size(), 0.9 * run->solutions.size());
  std::sort(dv.begin(), dv.end());
  const double within =
      static_cast<double>(std::count_if(dv.begin(), dv.end(), [](double x) { return x <= 0.03; })) / dv.size();
  std::printf("[ rnx2rtkp ] walk-0827 velocity: %zu epochs, within 0.03 m/s: %.1f %%, median %.5f m/s, max %.5f m/s\n",
              dv.size(), 100.0 * within, dv[dv.size() / 2], dv.back());
  EXPECT_GE(within, 0.95);
}

TEST(SatelliteMeasurements, ReproduceThePseudorangesAtTheSolution) {
  const std::string dir = test::sharedDataDir() + "/walk-0827/rinex";
  if (!std::ifstream(dir + "/gnss_1730.obs")) GTEST_SKIP() << "shared data not found at " << dir;
  auto nav = readRinexNav(dir + "/gnss_1730.nav");
  auto obs = readRinexObs(dir + "/gnss_1730.obs");
  ASSERT_TRUE(nav.ok() && obs.ok());
  SppOptions o;
  o.measurement.systems = {true, false, false, false, false, false};
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  int checked = 0;
  for (std::size_t k = 0; k < obs->epochs.size(); k += 40) {
    const SppSolution s = solveSinglePoint(obs->epochs[k], nav->data, o, p);
    if (s.outcome != SppOutcome::kOk) continue;
    p = s.p_e_m;
    std::vector<SatelliteRejection> rejected;
    auto ms = buildSatelliteMeasurements(obs->epochs[k], nav->data, s.p_e_m, o.measurement, &rejected);
    ASSERT_TRUE(ms.ok()) << ms.status().toString();
    ASSERT_EQ(ms->size(), s.used.size());
    const double clock = s.clock_bias_m[static_cast<int>(System::kGps)];
    for (const SatelliteMeasurement& m : ms.value()) {
      // The contract's model (satellite_measurement.h) at the solution: the
      // residuals are the solution's, a few metres at most.
      const double model = (m.p_e_sat_m - s.p_e_m).norm() + m.sagnac_m + clock - m.sat_clock_m + m.iono_m + m.tropo_m;
      EXPECT_LT(std::fabs(m.pseudorange_m - model), 5.0 * m.sigma_pr_m) << m.sat.prn;
      EXPECT_GE(m.elevation_rad, o.measurement.elevation_mask_rad);
      EXPECT_GT(m.iono_m, 0.0);
      EXPECT_GT(m.tropo_m, 2.0);  // >= zenith delay ~2.3 m (less at 1600 m height, more slanted)
      EXPECT_LT(std::fabs(m.sagnac_m), 40.0);
      ASSERT_TRUE(std::isfinite(m.range_rate_mps));
      // Range rate = -lambda D vs the geometry with the solved velocity and drift.
      const Eigen::Vector3d u = (m.p_e_sat_m - s.p_e_m).normalized();
      const double rr_model = u.dot(m.v_e_sat_mps - s.v_e_mps) + s.clock_drift_mps - m.sat_clock_drift_mps;
      EXPECT_LT(std::fabs(m.range_rate_mps - rr_model), 1.0) << m.sat.prn;
      EXPECT_LT(std::fabs(m.sagnac_rate_mps), 0.01);
      EXPECT_GT(std::fabs(m.sagnac_rate_mps), 0.0);
      ++checked;
    }
    for (const SatelliteRejection& r : rejected) EXPECT_NE(r.outcome, SatelliteOutcome::kUsed);
    // The optional C/N0 term adds exactly cn0_sigma^2 10^(0.1 (52 - C/N0)).
    MeasurementOptions weighted = o.measurement;
    weighted.cn0_sigma_m = 0.5;
    auto ws = buildSatelliteMeasurements(obs->epochs[k], nav->data, s.p_e_m, weighted);
    ASSERT_TRUE(ws.ok());
    ASSERT_EQ(ws->size(), ms->size());
    for (std::size_t i = 0; i < ms->size(); ++i) {
      const double added = std::pow(ws.value()[i].sigma_pr_m, 2) - std::pow(ms.value()[i].sigma_pr_m, 2);
      EXPECT_NEAR(added, 0.25 * std::pow(10.0, 0.1 * std::max(52.0 - ms.value()[i].cn0_dbhz, 0.0)), 1e-9);
    }
  }
  EXPECT_GT(checked, 20);
  // A position that is not on the Earth is refused.
  EXPECT_EQ(
      buildSatelliteMeasurements(obs->epochs[0], nav->data, Eigen::Vector3d::Zero(), o.measurement).status().code(),
      StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace rtfgo::gnss

// Broadcast ephemeris (gnss/broadcast_orbit.h) and the satellite side of the
// measurement builder:
//  * self-consistency on a real GPS record and a BeiDou GEO orbit: radius,
//    analytic velocity = finite difference of position, clock drift = finite
//    difference of the clock, Kepler's third law;
//  * against RTKLIB (Debian rnx2rtkp, its level-4 trace prints every
//    satellite's position, clock and ephemeris variance at the transmit time it
//    computed): positions within 2 mm, clocks within 0.01 ns, variances equal,
//    for GPS and BeiDou (MEO, IGSO and GEO) satellites of the UrbanNav M8T
//    file. Skips without the shared data or rnx2rtkp.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <regex>
#include <string>

#include "gnss/broadcast_orbit.h"
#include "gnss/gnss_time.h"
#include "gnss/measurement_builder.h"
#include "gnss/rinex_nav.h"
#include "gnss/rinex_obs.h"
#include "tests/support/test_files.h"

namespace rtfgo::gnss {
namespace {

// walk-0827/rinex/gnss_1730.nav G32 (BSD-3, rtklibexplorer).
const std::string kNavHeader = std::string("     3.04           N: GNSS NAV DATA    M: Mixed") + std::string(12, ' ') +
                              "RINEX VERSION / TYPE\n" + std::string(60, ' ') + "END OF HEADER\n";
const char* kG32 =
    "G32 2025 08 28 18 00 00 -.344484578818D-03  .131876731757D-10  .000000000000D+00\n"
    "      .830000000000D+02 -.167812500000D+02  .471448209139D-08  .273480178381D+01\n"
    "     -.897794961929D-06  .863428541925D-02  .561214983463D-05  .515364527702D+04\n"
    "      .410400000000D+06  .111758708954D-07  .224492021439D+01 -.162050127983D-06\n"
    "      .965781992719D+00  .271718750000D+03 -.206125929204D+01 -.795997442203D-08\n"
    "      .971469037013D-10  .100000000000D+01  .238100000000D+04  .000000000000D+00\n"
    "      .200000000000D+01  .000000000000D+00  .931322574615D-09  .830000000000D+02\n"
    "      .408756000000D+06  .400000000000D+01\n";

void expectConsistent(const KeplerEphemeris& eph, TimeNs t0, double r_min_m, double r_max_m) {
  for (int k = -4; k <= 4; ++k) {
    const TimeNs t = t0 + k * 900LL * kNsPerS;
    const SatelliteState s = evaluateEphemeris(eph, t);
    const double r = s.p_e_m.norm();
    EXPECT_GT(r, r_min_m);
    EXPECT_LT(r, r_max_m);
    const TimeNs h = kNsPerS / 2;
    const SatelliteState a = evaluateEphemeris(eph, t - h), b = evaluateEphemeris(eph, t + h);
    const Eigen::Vector3d v_fd = (b.p_e_m - a.p_e_m) / nsToSeconds(2 * h);
    // Central difference error ~ |jerk| h^2 / 6 ~ 1e-4 m/s for these orbits.
    EXPECT_LT((v_fd - s.v_e_mps).norm(), 2e-3) << "k=" << k;
    const double drift_fd = (b.clock_s - a.clock_s) / nsToSeconds(2 * h);
    EXPECT_NEAR(drift_fd, s.clock_drift, 1e-15);
  }
}

TEST(BroadcastOrbit, GpsRecordIsSelfConsistent) {
  auto nav = readRinexNav(test::writeTemp("eph", "g32.nav", kNavHeader + kG32));
  ASSERT_TRUE(nav.ok()) << nav.status().toString();
  const KeplerEphemeris& eph = nav->data.ephemerides[0];
  const double a = eph.sqrt_a * eph.sqrt_a;
  expectConsistent(eph, eph.toe_ns, a * (1 - eph.e) - 5e3, a * (1 + eph.e) + 5e3);
  // Inertial speed from vis-viva ~ 3.87 km/s; the ECEF speed differs by the
  // Earth-rotation term, |omega x r| <= 1.94 km/s.
  const SatelliteState s = evaluateEphemeris(eph, eph.toe_ns);
  const Eigen::Vector3d v_i = s.v_e_mps + Eigen::Vector3d(0, 0, kEarthRate_radps).cross(s.p_e_m);
  const double vis_viva = std::sqrt(gravitationalConstant(System::kGps) * (2.0 / s.p_e_m.norm() - 1.0 / a));
  EXPECT_NEAR(v_i.norm(), vis_viva, 2.0);  // harmonic corrections: ~1 m/s
  // Clock at toc = af0 + relativistic term (|.| < 50 ns for e = 0.0086).
  EXPECT_NEAR(s.clock_s, eph.af0_s, 50e-9);
  EXPECT_NEAR(s.clock_s - s.relativistic_s, eph.af0_s, 1e-15);
}

TEST(BroadcastOrbit, BeidouGeoIsSelfConsistentAndNearlyFixed) {
  // A BDS GEO-like record: the broadcast elements of a GEO refer to a frame
  // tilted by 5 deg about x (i0 = 5 deg with the node on the -x axis is an
  // equatorial orbit after the -5 deg rotation).
  KeplerEphemeris eph;
  eph.sat = {System::kBeidou, 3};
  eph.sqrt_a = std::sqrt(42164.17e3);
  eph.e = 4e-4;
  eph.i0 = 5.0 * M_PI / 180.0;
  eph.omega0 = M_PI;
  eph.omega = 0.3;
  eph.m0 = 1.0;
  eph.toe_sow_s = 0.0;
  eph.toe_ns = eph.toc_ns = gpstFromBdtWeek(800, 0.0);
  eph.af0_s = 1e-4;
  eph.af1 = 1e-11;
  ASSERT_TRUE(isBeidouGeo(eph.sat));
  expectConsistent(eph, eph.toe_ns + 3600LL * kNsPerS, 42164e3 * (1 - 2e-3), 42164e3 * (1 + 2e-3));
  // Geostationary: latitude within 0.5 deg, ECEF speed < 20 m/s.
  for (int h = 0; h < 24; h += 3) {
    const SatelliteState s = evaluateEphemeris(eph, eph.toe_ns + h * 3600LL * kNsPerS);
    EXPECT_LT(std::fabs(std::asin(s.p_e_m.z() / s.p_e_m.norm())), 0.5 * M_PI / 180.0) << h;
    EXPECT_LT(s.v_e_mps.norm(), 20.0) << h;
  }
  // The same elements as a MEO/IGSO (no GEO rotation) would be inclined 5 deg.
  eph.sat.prn = 6;
  double max_lat = 0.0;
  for (int h = 0; h < 24; ++h) {
    const SatelliteState s = evaluateEphemeris(eph, eph.toe_ns + h * 3600LL * kNsPerS);
    max_lat = std::max(max_lat, std::fabs(std::asin(s.p_e_m.z() / s.p_e_m.norm())));
  }
  EXPECT_GT(max_lat, 4.0 * M_PI / 180.0);
}

// ---- against rnx2rtkp ---------------------------------------------------------

bool haveRnx2rtkp() { return std::system("command -v rnx2rtkp >/dev/null 2>&1") == 0; }

struct TraceSat {
  int rtklib_sat = 0;
  Eigen::Vector3d p_e_m;
  double dts_ns = 0.0;
  double var_m2 = 0.0;
};

TEST(BroadcastOrbit, MatchesRnx2rtkpOnUrbanNavM8t) {
  const std::string dir = test::sharedDataDir() + "/urbannav-hk-mu1/rinex";
  const std::string obs_path = dir + "/UrbanNav-HK-Medium-Urban-1.ublox.m8t.GC.obs";
  if (!std::ifstream(obs_path)) GTEST_SKIP() << "shared data not found at " << dir;
  if (!haveRnx2rtkp()) GTEST_SKIP() << "rnx2rtkp (Debian package rtklib) not installed";
  const std::string out = test::tempPath("eph", "m8t.pos");
  const std::string cmd = "cd /tmp && rnx2rtkp -x 4 -k '" + dir + "/spp.conf' -ts 2021/05/17 02:33:13 -te 2021/05/17 02:33:14 -o '" +
                          out + "' '" + obs_path + "' '" + dir + "/hksc137c.21n' '" + dir + "/hksc137c.21f' >/dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const std::string trace_path = out + ".trace";
  std::ifstream trace(trace_path);
  ASSERT_TRUE(trace) << trace_path;
  // "4 2021/05/17 02:33:12.876543 sat=33 rs= x y z dts= ns var= m2 svh=00"
  const std::regex re(R"(^4 \S+ \S+ sat=\s*(\d+) rs=\s*(\S+)\s+(\S+)\s+(\S+) dts=\s*(\S+) var=\s*(\S+) svh=)");
  std::vector<TraceSat> ref;
  std::string line;
  while (std::getline(trace, line)) {
    std::smatch m;
    if (!std::regex_search(line, m, re)) continue;
    TraceSat t{std::stoi(m[1]), {std::stod(m[2]), std::stod(m[3]), std::stod(m[4])}, std::stod(m[5]), std::stod(m[6])};
    if (t.p_e_m.norm() > 0.0) ref.push_back(t);
  }
  std::remove(trace_path.c_str());
  ASSERT_GE(ref.size(), 20u);  // 2 epochs x ~14 satellites with ephemerides

  NavData nav;
  for (const char* f : {"/hksc137c.21n", "/hksc137c.21f"}) {
    auto n = readRinexNav(dir + f);
    ASSERT_TRUE(n.ok()) << n.status().toString();
    nav.merge(n->data);
  }
  auto obs = readRinexObs(obs_path);
  ASSERT_TRUE(obs.ok()) << obs.status().toString();
  MeasurementOptions opt;
  std::vector<PreparedSatellite> ours;
  for (int k = 0; k < 2; ++k) {
    for (const PreparedSatellite& p : prepareSatellites(obs->epochs[k], nav, opt)) ours.push_back(p);
  }
  int matched = 0, geo = 0, bds = 0;
  std::map<int, int> bds_offsets;  // RTKLIB sat number - PRN, one value expected
  for (const TraceSat& t : ref) {
    // The nearest of our states (a GEO moves only metres between the epochs).
    const PreparedSatellite* best = nullptr;
    for (const PreparedSatellite& p : ours) {
      const double d = (p.m.p_e_sat_m - t.p_e_m).norm();
      if (d < 100.0 && (best == nullptr || d < (best->m.p_e_sat_m - t.p_e_m).norm())) best = &p;
    }
    ASSERT_NE(best, nullptr) << "RTKLIB sat " << t.rtklib_sat << " has no counterpart";
    const SatelliteId& id = best->m.sat;
    if (id.system == System::kGps) {
      EXPECT_EQ(t.rtklib_sat, id.prn);
    } else {
      ASSERT_EQ(id.system, System::kBeidou);
      ++bds_offsets[t.rtklib_sat - id.prn];
      ++bds;
      geo += isBeidouGeo(id) ? 1 : 0;
    }
    EXPECT_LT((best->m.p_e_sat_m - t.p_e_m).cwiseAbs().maxCoeff(), 2e-3) << "sat " << t.rtklib_sat << " = " << static_cast<int>(id.system) << "/" << id.prn;
    const KeplerEphemeris* eph = selectEphemeris(nav, id, obs->epochs[0].t_ns);
    ASSERT_NE(eph, nullptr);
    const double clock_ns = (best->m.sat_clock_m / kSpeedOfLight_mps + groupDelay_s(*eph)) * 1e9;
    EXPECT_NEAR(clock_ns, t.dts_ns, 0.01) << "sat " << t.rtklib_sat;
    EXPECT_NEAR(best->ephemeris_var_m2, t.var_m2, 1e-3);
    ++matched;
  }
  EXPECT_EQ(matched, static_cast<int>(ref.size()));
  EXPECT_GT(bds, 4);
  EXPECT_GT(geo, 0);  // C02/C03 are in view
  EXPECT_EQ(bds_offsets.size(), 1u);
  std::printf("[ rtklib   ] %d satellite states (%d BeiDou, %d GEO) match rnx2rtkp's trace\n", matched, bds, geo);
}

}  // namespace
}  // namespace rtfgo::gnss

// RINEX observation and navigation readers (gnss/rinex_obs.h, gnss/rinex_nav.h):
// the fields of small hand-written files, RINEX 2.11 vs 3.04 navigation
// records of the same ephemeris, and hostile input (truncated lines and
// records, bad numbers, missing END OF HEADER, binary bytes, over-long lines):
// a clear error with the line, or a warning and the rest kept, never a crash.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "gnss/gnss_time.h"
#include "gnss/rinex_nav.h"
#include "gnss/rinex_obs.h"
#include "tests/support/test_files.h"

namespace rtfgo::gnss {
namespace {

std::string temp(const std::string& name, const std::string& text) { return test::writeTemp("rinex", name, text); }

// A header label sits at column 60.
std::string hdr(const std::string& body, const std::string& label) {
  std::string s = body;
  s.resize(60, ' ');
  return s + label + "\n";
}

std::string obsHeader() {
  return hdr("     3.03           OBSERVATION DATA    M: Mixed", "RINEX VERSION / TYPE") +
         hdr(" -2418160.6943  5385905.1384  2405599.2429", "APPROX POSITION XYZ") +
         hdr("G    4 C1C L1C D1C S1C", "SYS / # / OBS TYPES") +
         hdr("C    4 C2I L2I D2I S2I", "SYS / # / OBS TYPES") + hdr("     1.000", "INTERVAL") +
         hdr("  2021     5    17     2    33   13.0000000     GPS", "TIME OF FIRST OBS") + hdr("", "END OF HEADER");
}

const char* kEpoch1 =
    "> 2021  5 17  2 33 13.0000000  0  3\n"
    "C 3  36582024.261 9                      -803.027          28.000  \n"
    "G21  20682220.080 4 108685814.38215        -8.980          29.000  \n"
    "E11  22000000.000 4\n";
const char* kEpoch2 =
    "> 2021  5 17  2 33 14.0000000  0  2\n"
    "C 3  36582177.997 9                      -793.164          28.000  \n"
    "G21  20682225.498 4 108685824.017 2       -10.448          29.000  \n";

TEST(RinexObs, ReadsHeaderEpochsAndBand1Values) {
  const auto r = readRinexObs(temp("ok.obs", obsHeader() + kEpoch1 + kEpoch2));
  ASSERT_TRUE(r.ok()) << r.status().toString();
  const ObservationFile& f = r.value();
  EXPECT_DOUBLE_EQ(f.header.version, 3.03);
  EXPECT_EQ(f.header.band1_code[static_cast<int>(System::kGps)], "1C");
  EXPECT_EQ(f.header.band1_code[static_cast<int>(System::kBeidou)], "2I");
  EXPECT_DOUBLE_EQ(f.header.approx_p_e_m.x(), -2418160.6943);
  EXPECT_DOUBLE_EQ(f.header.interval_s, 1.0);
  ASSERT_EQ(f.epochs.size(), 2u);
  TimeNs t0 = 0;
  ASSERT_TRUE(calendarToNs(2021, 5, 17, 2, 33, 13 * kNsPerS, &t0));
  EXPECT_EQ(f.epochs[0].t_ns, t0);
  EXPECT_EQ(f.epochs[1].t_ns - f.epochs[0].t_ns, kNsPerS);
  // E11: Galileo has no observation types in the header -> not kept.
  ASSERT_EQ(f.epochs[0].sats.size(), 2u);
  const SatelliteObservation& c3 = f.epochs[0].sats[0];
  EXPECT_EQ(c3.sat.system, System::kBeidou);
  EXPECT_EQ(c3.sat.prn, 3);
  EXPECT_DOUBLE_EQ(c3.pseudorange_m, 36582024.261);
  EXPECT_TRUE(std::isnan(c3.carrier_cycles));  // blank field = not observed
  EXPECT_DOUBLE_EQ(c3.doppler_hz, -803.027);
  EXPECT_DOUBLE_EQ(c3.cn0_dbhz, 28.0);
  const SatelliteObservation& g21 = f.epochs[0].sats[1];
  EXPECT_DOUBLE_EQ(g21.carrier_cycles, 108685814.382);
  EXPECT_EQ(g21.lli, 1);
  EXPECT_TRUE(f.warnings.empty());
}

TEST(RinexObs, Rinex302BeidouBand1IsB1I) {
  std::string h = obsHeader();
  h.replace(h.find("3.03"), 4, "3.02");
  h.replace(h.find("C2I L2I D2I S2I"), 15, "C1I L1I D1I S1I");
  const auto r = readRinexObs(temp("302.obs", h + kEpoch1));
  ASSERT_TRUE(r.ok()) << r.status().toString();
  EXPECT_EQ(r->header.band1_code[static_cast<int>(System::kBeidou)], "2I");
  EXPECT_DOUBLE_EQ(r->epochs[0].sats[0].pseudorange_m, 36582024.261);
}

TEST(RinexObs, HostileInputGivesErrorsWithLineNumbers) {
  EXPECT_EQ(readRinexObs("/nonexistent/x.obs").status().code(), StatusCode::kIoError);
  // Missing END OF HEADER.
  std::string no_end = obsHeader();
  no_end.erase(no_end.find(hdr("", "END OF HEADER")));
  auto r = readRinexObs(temp("noend.obs", no_end));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kParseError);
  EXPECT_NE(r.status().message().find("END OF HEADER"), std::string::npos) << r.status().message();
  // A navigation file given as observations.
  r = readRinexObs(temp("nav-as-obs.obs", hdr("     3.03           N: GNSS NAV DATA    G: GPS", "RINEX VERSION / TYPE")));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find(":1:"), std::string::npos) << r.status().message();
  // RINEX 2 observations are refused clearly.
  r = readRinexObs(temp("v2.obs", hdr("     2.11           OBSERVATION DATA    G (GPS)", "RINEX VERSION / TYPE")));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("not supported"), std::string::npos);
  // Truncated header record (number of types cut).
  std::string bad_types = obsHeader();
  bad_types.replace(bad_types.find("G    4 C1C"), 10, "G    x C1C");
  r = readRinexObs(temp("badtypes.obs", bad_types + kEpoch1));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find(":3:"), std::string::npos) << r.status().message();
  // Binary bytes and an over-long line.
  r = readRinexObs(temp("nul.obs", obsHeader() + std::string("> 2021\0 5", 9) + "\n"));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("NUL"), std::string::npos);
  r = readRinexObs(temp("long.obs", obsHeader() + std::string(10000, '1') + "\n" + kEpoch1));
  ASSERT_FALSE(r.ok());
  // Header only: no epoch.
  r = readRinexObs(temp("empty.obs", obsHeader()));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("no observation epoch"), std::string::npos);
}

TEST(RinexObs, BadRecordsAreSkippedWithWarningsAndTheRestKept) {
  // A bad number drops that satellite only.
  std::string bad_value = kEpoch1;
  bad_value.replace(bad_value.find("36582024.261"), 12, "3658x024.261");
  auto r = readRinexObs(temp("badval.obs", obsHeader() + bad_value + kEpoch2));
  ASSERT_TRUE(r.ok()) << r.status().toString();
  ASSERT_EQ(r->epochs.size(), 2u);
  EXPECT_EQ(r->epochs[0].sats.size(), 1u);
  ASSERT_EQ(r->warnings.size(), 1u);
  EXPECT_NE(r->warnings[0].find("line 9"), std::string::npos) << r->warnings[0];
  // An epoch announcing more records than it has: dropped, the next one kept.
  std::string short_epoch = kEpoch1;
  short_epoch.replace(short_epoch.find(" 0  3"), 5, " 0  5");
  r = readRinexObs(temp("short.obs", obsHeader() + short_epoch + kEpoch2));
  ASSERT_TRUE(r.ok()) << r.status().toString();
  ASSERT_EQ(r->epochs.size(), 1u);
  EXPECT_EQ(r->epochs[0].sats.size(), 2u);
  EXPECT_FALSE(r->warnings.empty());
  // A malformed epoch line and a truncated last epoch.
  std::string bad_epoch = kEpoch1;
  bad_epoch.replace(2, 4, "20x1");
  r = readRinexObs(temp("badepoch.obs", obsHeader() + bad_epoch + kEpoch2 + "> 2021  5 17  2 33 15.0000000  0  2\nG21  2068"));
  ASSERT_TRUE(r.ok()) << r.status().toString();
  ASSERT_EQ(r->epochs.size(), 1u);
  EXPECT_GE(r->warnings.size(), 2u);
  // Time going backwards: the epoch is skipped.
  r = readRinexObs(temp("back.obs", obsHeader() + kEpoch2 + kEpoch1));
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->epochs.size(), 1u);
  // Event flags: a flag-4 epoch with one header record is read past.
  r = readRinexObs(temp("event.obs", obsHeader() + kEpoch1 + "> 2021  5 17  2 33 13.5000000  4  1\n" +
                                          hdr("changed", "COMMENT") + kEpoch2));
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->epochs.size(), 2u);
}

// The G32 record of walk-0827/rinex/gnss_1730.nav (BSD-3, rtklibexplorer).
const char* kG32v3 =
    "G32 2025 08 28 18 00 00 -.344484578818D-03  .131876731757D-10  .000000000000D+00\n"
    "      .830000000000D+02 -.167812500000D+02  .471448209139D-08  .273480178381D+01\n"
    "     -.897794961929D-06  .863428541925D-02  .561214983463D-05  .515364527702D+04\n"
    "      .410400000000D+06  .111758708954D-07  .224492021439D+01 -.162050127983D-06\n"
    "      .965781992719D+00  .271718750000D+03 -.206125929204D+01 -.795997442203D-08\n"
    "      .971469037013D-10  .100000000000D+01  .238100000000D+04  .000000000000D+00\n"
    "      .200000000000D+01  .000000000000D+00  .931322574615D-09  .830000000000D+02\n"
    "      .408756000000D+06  .400000000000D+01\n";
// The same record in RINEX 2.11 layout.
const char* kG32v2 =
    "32 25  8 28 18  0  0.0-0.344484578818D-03 0.131876731757D-10 0.000000000000D+00\n"
    "    0.830000000000D+02-0.167812500000D+02 0.471448209139D-08 0.273480178381D+01\n"
    "   -0.897794961929D-06 0.863428541925D-02 0.561214983463D-05 0.515364527702D+04\n"
    "    0.410400000000D+06 0.111758708954D-07 0.224492021439D+01-0.162050127983D-06\n"
    "    0.965781992719D+00 0.271718750000D+03-0.206125929204D+01-0.795997442203D-08\n"
    "    0.971469037013D-10 0.100000000000D+01 0.238100000000D+04 0.000000000000D+00\n"
    "    0.200000000000D+01 0.000000000000D+00 0.931322574615D-09 0.830000000000D+02\n"
    "    0.408756000000D+06 0.400000000000D+01\n";

std::string navHeader3() {
  return hdr("     3.04           N: GNSS NAV DATA    M: Mixed", "RINEX VERSION / TYPE") +
         hdr("GPSA   7.4506D-09  2.2352D-08 -5.9605D-08 -1.1921D-07", "IONOSPHERIC CORR") +
         hdr("GPSB   8.6016D+04  8.1920D+04 -1.3107D+05 -5.2429D+05", "IONOSPHERIC CORR") +
         hdr("BDSA   1.1176D-08 -2.9802D-08 -5.9605D-08  1.1921D-07", "IONOSPHERIC CORR") +
         hdr("    18    18  1929     7", "LEAP SECONDS") + hdr("", "END OF HEADER");
}

TEST(RinexNav, Version3AndVersion2RecordsAgree) {
  auto v3 = readRinexNav(temp("g32.nav", navHeader3() + kG32v3));
  ASSERT_TRUE(v3.ok()) << v3.status().toString();
  const std::string h2 = hdr("     2.11           N: GPS NAV DATA", "RINEX VERSION / TYPE") +
                         hdr("    0.7451D-08  0.2235D-07 -0.5960D-07 -0.1192D-06", "ION ALPHA") +
                         hdr("    0.8602D+05  0.8192D+05 -0.1311D+06 -0.5243D+06", "ION BETA") +
                         hdr("    18", "LEAP SECONDS") + hdr("", "END OF HEADER");
  auto v2 = readRinexNav(temp("g32.25n", h2 + kG32v2));
  ASSERT_TRUE(v2.ok()) << v2.status().toString();
  ASSERT_EQ(v3->data.ephemerides.size(), 1u);
  ASSERT_EQ(v2->data.ephemerides.size(), 1u);
  const KeplerEphemeris& a = v3->data.ephemerides[0];
  const KeplerEphemeris& b = v2->data.ephemerides[0];
  EXPECT_EQ(a.sat.prn, 32);
  EXPECT_EQ(a.toc_ns, b.toc_ns);
  EXPECT_EQ(a.toe_ns, b.toe_ns);
  EXPECT_EQ(a.toe_ns, gpstFromGpsWeek(2381, 410400.0));
  TimeNs toc = 0;
  ASSERT_TRUE(calendarToNs(2025, 8, 28, 18, 0, 0, &toc));
  EXPECT_EQ(a.toc_ns, toc);
  EXPECT_EQ(a.toc_ns, a.toe_ns);  // toc = toe = Thursday 18:00
  EXPECT_DOUBLE_EQ(a.sqrt_a, b.sqrt_a);
  EXPECT_DOUBLE_EQ(a.sqrt_a, 5153.64527702);
  EXPECT_DOUBLE_EQ(a.af0_s, -0.344484578818e-3);
  EXPECT_DOUBLE_EQ(a.omega_dot, b.omega_dot);
  EXPECT_DOUBLE_EQ(a.tgd_s[0], 0.931322574615e-9);
  EXPECT_EQ(a.iode, 83);
  EXPECT_EQ(a.iodc, 83);
  EXPECT_DOUBLE_EQ(a.ura_m, 2.0);
  EXPECT_EQ(a.health, 0);
  EXPECT_TRUE(v3->data.gps_iono.valid);
  EXPECT_DOUBLE_EQ(v3->data.gps_iono.beta[3], -5.2429e5);
  EXPECT_TRUE(v3->data.bds_iono.valid);
  EXPECT_DOUBLE_EQ(v2->data.gps_iono.alpha[0], 0.7451e-8);
  EXPECT_EQ(v3->data.leap_seconds.value_or(-1), 18);
}

TEST(RinexNav, BeidouTimesMoveToGpst) {
  // A BDS record: toc is a BDT calendar time, toe BDT week + seconds.
  std::string c = kG32v3;
  c.replace(0, 3, "C06");
  c.replace(c.find(" .238100000000D+04"), 18, " .102500000000D+04");  // BDT week 1025 = GPS week 2381
  c.replace(c.find(" .410400000000D+06"), 18, " .410414000000D+06");  // toe in BDT seconds of week
  auto r = readRinexNav(temp("c06.nav", navHeader3() + c));
  ASSERT_TRUE(r.ok()) << r.status().toString();
  const KeplerEphemeris& e = r->data.ephemerides[0];
  TimeNs toc_bdt = 0;
  ASSERT_TRUE(calendarToNs(2025, 8, 28, 18, 0, 0, &toc_bdt));
  EXPECT_EQ(e.toc_ns, toc_bdt + 14 * kNsPerS);
  EXPECT_EQ(e.toe_ns, gpstFromGpsWeek(2381, 410414.0 + 14.0));
  EXPECT_DOUBLE_EQ(e.toe_sow_s, 410414.0);  // kept in BDT for the orbit
}

TEST(RinexNav, HostileInput) {
  EXPECT_EQ(readRinexNav("/nonexistent/x.nav").status().code(), StatusCode::kIoError);
  std::string no_end = navHeader3();
  no_end.erase(no_end.find(hdr("", "END OF HEADER")));
  auto r = readRinexNav(temp("noend.nav", no_end + kG32v3));
  // The record lines are read as header lines until the file ends.
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("END OF HEADER"), std::string::npos);
  // Truncated record (file cut in the middle): dropped with a warning; the file
  // then has no record -> error naming the reason.
  const std::string g32 = kG32v3;
  r = readRinexNav(temp("trunc.nav", navHeader3() + g32.substr(0, g32.size() / 2)));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("no usable"), std::string::npos);
  // A truncated record followed by a good one: the good one is kept.
  std::string cut = g32.substr(0, g32.find("      .965781992719D+00"));
  r = readRinexNav(temp("cut.nav", navHeader3() + cut + kG32v3));
  ASSERT_TRUE(r.ok()) << r.status().toString();
  EXPECT_EQ(r->data.ephemerides.size(), 1u);
  ASSERT_EQ(r->warnings.size(), 1u);
  EXPECT_NE(r->warnings[0].find("truncated"), std::string::npos) << r->warnings[0];
  // A bad number: the record is dropped, with its line.
  std::string bad = kG32v3;
  bad.replace(bad.find(".515364527702D+04"), 17, ".5153645x7702D+04");
  r = readRinexNav(temp("bad.nav", navHeader3() + bad + kG32v3));
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->data.ephemerides.size(), 1u);
  ASSERT_EQ(r->warnings.size(), 1u);
  EXPECT_NE(r->warnings[0].find("record of line 7"), std::string::npos) << r->warnings[0];
  // Implausible orbit (sqrt(A) = 0): dropped.
  std::string zero = kG32v3;
  zero.replace(zero.find(" .515364527702D+04"), 18, " .000000000000D+00");
  r = readRinexNav(temp("zero.nav", navHeader3() + zero));
  EXPECT_FALSE(r.ok());
  // Unsupported version / type.
  r = readRinexNav(temp("v4.nav", hdr("     4.00           N: GNSS NAV DATA    M: Mixed", "RINEX VERSION / TYPE")));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("not supported"), std::string::npos);
  r = readRinexNav(temp("glo.nav", hdr("     2.11           G: GLONASS NAV DATA", "RINEX VERSION / TYPE")));
  ASSERT_FALSE(r.ok());
  // Malformed ionosphere record: error with its line.
  std::string iono = navHeader3();
  iono.replace(iono.find("8.6016D+04"), 10, "8.6016D+0x");
  r = readRinexNav(temp("iono.nav", iono + kG32v3));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find(":3:"), std::string::npos) << r.status().message();
}

}  // namespace
}  // namespace rtfgo::gnss

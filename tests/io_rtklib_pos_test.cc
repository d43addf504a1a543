// RTKLIB .pos reader: GPST calendar and week/tow times, the signed-sqrt
// covariance in E,N,U order, velocity columns, skip policy, header checks and
// the shared .pos files (epoch counts and Q counts from dataset.json).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <string>

#include "io/gps_time.h"
#include "rtfgo/io/rtklib_pos.h"
#include "tests/support/test_files.h"

namespace rtfgo::io {
namespace {

// Per-process temporary files, removed when the binary exits.
std::string writeTemp(const std::string& name, const std::string& text) {
  return test::writeTemp("pos", name, text);
}

const char* kHeader =
    "% (lat/lon/height=WGS84/ellipsoidal,Q=1:fix,2:float,3:sbas,4:dgps,5:single,6:ppp,ns=# of satellites)\n"
    "%  GPST                  latitude(deg) longitude(deg)  height(m)   Q  ns   sdn(m)   sde(m)   sdu(m)  sdne(m)  "
    "sdeu(m)  sdun(m) age(s)  ratio\n";

// A walk-0827 row: signed cross terms.
const char* kWalkRow =
    "2025/08/28 17:30:39.750   40.096718988 -105.147075894  1583.9272   5   4   5.7166   3.8606  12.1798  -3.3770  "
    "-3.8494  -2.8829   0.00    0.0\n";

TEST(GpsTime, CalendarAndWeekTow) {
  EXPECT_EQ(gpsNsFromCalendar(CivilDate{1980, 1, 6}, 0), 0);
  EXPECT_EQ(gpsNsFromCalendar(CivilDate{1980, 1, 13}, 0), kNsPerWeek);
  // drive-0708: first gnss.pos epoch 2025/07/08 19:34:18.999 = t_first 1436038458.999 (dataset.json).
  TimeNs sod = 0;
  ASSERT_TRUE(parseClock("19:34:18.999", &sod));
  EXPECT_EQ(gpsNsFromCalendar(CivilDate{2025, 7, 8}, sod), 1436038458999000000LL);
  // Leap day and round trip through the day counter.
  EXPECT_EQ(daysFromCivil(CivilDate{2024, 3, 1}) - daysFromCivil(CivilDate{2024, 2, 28}), 2);
  EXPECT_EQ(daysFromCivil(CivilDate{1970, 1, 1}), 0);
  for (std::int64_t d : {-5000LL, 0LL, 3653LL, 18000LL, 20275LL}) {
    const CivilDate c = civilFromDays(d);
    EXPECT_TRUE(isValidDate(c));
    EXPECT_EQ(daysFromCivil(c), d);
  }
  CivilDate d;
  EXPECT_FALSE(parseDateYmd("2025/02/29", &d));
  EXPECT_TRUE(parseDateYmd("2024/02/29", &d));
  EXPECT_FALSE(parseClock("24:00:00.000", &sod));
  EXPECT_FALSE(parseClock("12:60:00", &sod));
  EXPECT_FALSE(parseClock("12:00:60.0", &sod));
  EXPECT_EQ(formatGpstCalendar(1436038458999000000LL, 3), "2025/07/08 19:34:18.999");
  EXPECT_EQ(formatGpstCalendar(1436038458999600000LL, 3), "2025/07/08 19:34:19.000");  // rounding carries
  EXPECT_EQ(formatGpstCalendar(kNsPerDay - 1, 0), "1980/01/07 00:00:00");
  EXPECT_EQ(gpsMinusUtcSeconds(CivilDate{2016, 12, 31}), 17);
  EXPECT_EQ(gpsMinusUtcSeconds(CivilDate{2017, 1, 1}), 18);
  EXPECT_EQ(gpsMinusUtcSeconds(CivilDate{1980, 6, 1}), 0);
}

TEST(RtklibPos, SignedSqrtCovarianceInEnuOrder) {
  ReadReport rep;
  auto r = readRtklibPos(writeTemp("walk.pos", std::string(kHeader) + kWalkRow), &rep);
  ASSERT_TRUE(r.ok()) << r.status().toString();
  ASSERT_EQ(r->size(), 1u);
  const GnssFix& f = r.value()[0];
  EXPECT_DOUBLE_EQ(f.lat_deg, 40.096718988);
  EXPECT_DOUBLE_EQ(f.lon_deg, -105.147075894);
  EXPECT_DOUBLE_EQ(f.h_m, 1583.9272);
  EXPECT_EQ(f.quality, 5);
  EXPECT_EQ(f.num_sats, 4);
  EXPECT_NEAR(f.cov_enu_m2(0, 0), 3.8606 * 3.8606, 1e-12);   // E = sde^2
  EXPECT_NEAR(f.cov_enu_m2(1, 1), 5.7166 * 5.7166, 1e-12);   // N = sdn^2
  EXPECT_NEAR(f.cov_enu_m2(2, 2), 12.1798 * 12.1798, 1e-12);
  EXPECT_NEAR(f.cov_enu_m2(0, 1), -3.3770 * 3.3770, 1e-12);  // sgn(sdne) sdne^2
  EXPECT_NEAR(f.cov_enu_m2(0, 2), -3.8494 * 3.8494, 1e-12);  // e-u
  EXPECT_NEAR(f.cov_enu_m2(1, 2), -2.8829 * 2.8829, 1e-12);  // n-u
  EXPECT_TRUE(f.cov_enu_m2.isApprox(f.cov_enu_m2.transpose()));
  EXPECT_FALSE(f.has_velocity);
  // 2025/08/28 17:30:39.750 GPST = 1440437439.75 (walk-0827 gnss t_first).
  EXPECT_EQ(f.t_ns, 1440437439750000000LL);
  // Inverse helper gives the file's columns back.
  const auto sd = rtklibSdFromEnuCov(f.cov_enu_m2);
  EXPECT_NEAR(sd[0], 5.7166, 1e-12);
  EXPECT_NEAR(sd[3], -3.3770, 1e-12);
  EXPECT_NEAR(sd[5], -2.8829, 1e-12);
}

TEST(RtklibPos, VelocityColumnsAndWeekTow) {
  // drive-0708 row with velocity; the second line is the same epoch in week/tow form + 1 s.
  const std::string text =
      std::string(kHeader) +
      "2025/07/08 19:34:18.999   40.096626800 -105.147448300  1601.4760   1  21   0.0099   0.0099   0.0100   0.0000   "
      "0.0000   0.0000   0.00    0.0   -0.00500    0.00300   -0.00100   0.06152  0.06152  0.06152  0.00000  0.00000  "
      "0.00000\n"
      "2374 243259.999   40.096626800 -105.147448300  1601.4690   2  21   0.0099   0.0098   0.0100   0.0010   0.0000   "
      "0.0000   0.00    0.0    1.5 2.5 -0.5 0.1 0.2 0.3 -0.05 0.04 0.03\n";
  auto r = readRtklibPos(writeTemp("vel.pos", text));
  ASSERT_TRUE(r.ok()) << r.status().toString();
  ASSERT_EQ(r->size(), 2u);
  const GnssFix& a = r.value()[0];
  const GnssFix& b = r.value()[1];
  EXPECT_EQ(a.t_ns, 1436038458999000000LL);
  EXPECT_EQ(b.t_ns - a.t_ns, kNsPerS);
  ASSERT_TRUE(a.has_velocity);
  EXPECT_EQ(a.v_enu_mps, Eigen::Vector3d(0.003, -0.005, -0.001));  // file order vn ve vu
  EXPECT_NEAR(a.cov_v_enu_m2ps2(0, 0), 0.06152 * 0.06152, 1e-15);
  ASSERT_TRUE(b.has_velocity);
  EXPECT_EQ(b.v_enu_mps, Eigen::Vector3d(2.5, 1.5, -0.5));
  EXPECT_NEAR(b.cov_v_enu_m2ps2(0, 0), 0.2 * 0.2, 1e-15);    // sdve
  EXPECT_NEAR(b.cov_v_enu_m2ps2(1, 1), 0.1 * 0.1, 1e-15);    // sdvn
  EXPECT_NEAR(b.cov_v_enu_m2ps2(0, 1), -0.05 * 0.05, 1e-15); // sdvne
  EXPECT_NEAR(b.cov_v_enu_m2ps2(0, 2), 0.04 * 0.04, 1e-15);  // sdveu
  EXPECT_NEAR(b.cov_v_enu_m2ps2(1, 2), 0.03 * 0.03, 1e-15);  // sdvun
  EXPECT_NEAR(b.cov_enu_m2(0, 1), 1e-6, 1e-15);
  EXPECT_EQ(b.quality, 2);
}

TEST(RtklibPos, SkipPolicy) {
  const std::string ok_tail = "   0.00    0.0\n";
  const std::string text =
      std::string(kHeader) +                                                                                   // 1-2
      "2025/07/08 19:34:18.000 40.0 -105.0 1600.0 1 10 0.01 0.01 0.02 0 0 0" + ok_tail +                         // 3 ok
      "2025/07/08 19:34:19.000 40.0 -105.0 1600.0 1 10 0.00 0.01 0.02 0 0 0" + ok_tail +                         // 4 sdn 0
      "2025/07/08 19:34:20.000 40.0 -105.0 1600.0 0 10 0.01 0.01 0.02 0 0 0" + ok_tail +                         // 5 Q 0
      "2025/07/08 19:34:21.000 40.0 -105.0 1600.0 7 10 0.01 0.01 0.02 0 0 0" + ok_tail +                         // 6 Q 7
      "2025/07/08 19:34:22.000 40.0 -105.0 1600.0 1 10 1.00 1.00 1.00 1.5 0 0" + ok_tail +                       // 7 not PD
      "2025/02/30 19:34:23.000 40.0 -105.0 1600.0 1 10 0.01 0.01 0.02 0 0 0" + ok_tail +                         // 8 bad date
      "2025/07/08 19:34:17.000 40.0 -105.0 1600.0 1 10 0.01 0.01 0.02 0 0 0" + ok_tail +                         // 9 backwards
      "2025/07/08 19:34:24.000 95.0 -105.0 1600.0 1 10 0.01 0.01 0.02 0 0 0" + ok_tail +                         // 10 lat
      "2025/07/08 19:34:25.000 40.0 -105.0 nan 1 10 0.01 0.01 0.02 0 0 0" + ok_tail +                            // 11 nan
      "2025/07/08 19:34:26.000 40.0 -105.0 1600.0 1 10\n" +                                                      // 12 short
      "2025/07/08 19:34:27.000 40.0 -105.0 1600.0 1 10 0.01 0.01 0.02 0 0 0 0 0 1 2 3 0 0.1 0.1 0 0 0\n" +       // 13 vel sd 0
      "2025/07/08 19:34:28.000 40.0 -105.0 1600.0 1 10 0.01 0.01 0.02 0 0 0" + ok_tail;                          // 14 ok
  ReadReport rep;
  auto r = readRtklibPos(writeTemp("skip.pos", text), &rep);
  ASSERT_TRUE(r.ok()) << r.status().toString();
  ASSERT_EQ(r->size(), 3u);
  EXPECT_EQ(rep.lines, 12u);
  EXPECT_EQ(rep.accepted, 3u);
  EXPECT_EQ(rep.skipped, 9u);
  EXPECT_FALSE(r.value()[1].has_velocity);  // line 13 kept without velocity
  EXPECT_EQ(rep.warnings.size(), 10u);      // 9 skips + the dropped velocity
  for (const char* line : {"line 4:", "line 5:", "line 6:", "line 7:", "line 8:", "line 9:", "line 10:", "line 11:",
                           "line 12:", "line 13:"}) {
    bool found = false;
    for (const auto& w : rep.warnings) found = found || w.rfind(line, 0) == 0;
    EXPECT_TRUE(found) << line;
  }
}

TEST(RtklibPos, TimeSystemsAndUnsupportedForms) {
  const std::string row = "2021/05/17 02:32:55.000 22.3 114.2 7.0 4 28 3.6 3.7 6.5 0 0 0 0.00 0.0\n";
  auto utc = readRtklibPos(writeTemp("utc.pos", "%  UTC   latitude(deg) longitude(deg) height(m) Q ns\n" + row));
  auto gpst = readRtklibPos(writeTemp("gpst.pos", "%  GPST  latitude(deg) longitude(deg) height(m) Q ns\n" + row));
  ASSERT_TRUE(utc.ok() && gpst.ok());
  EXPECT_EQ(utc->front().t_ns - gpst->front().t_ns, 18 * kNsPerS);  // GPST = UTC + 18 s in 2021
  auto ecef = readRtklibPos(writeTemp("ecef.pos", "%  GPST   x-ecef(m)  y-ecef(m)  z-ecef(m)   Q  ns\n" + row));
  EXPECT_EQ(ecef.status().code(), StatusCode::kParseError);
  EXPECT_NE(ecef.status().message().find("ECEF"), std::string::npos);
  EXPECT_EQ(readRtklibPos(writeTemp("empty.pos", kHeader)).status().code(), StatusCode::kParseError);
  EXPECT_EQ(readRtklibPos(::testing::TempDir() + "/rtfgo_pos_missing.pos").status().code(), StatusCode::kIoError);
}

struct PosExpectation {
  const char* file;
  std::size_t epochs;
  std::map<int, int> q_counts;
  std::size_t with_velocity;
  TimeNs t_first_ns, t_last_ns;
};

TEST(RtklibPos, SharedFiles) {
  const PosExpectation cases[] = {
      {"drive-0708/gnss_rtk.pos", 549, {{1, 547}, {2, 2}}, 549, 1436038458999000000LL, 1436039006999000000LL},
      {"drive-0708/gnss_coast.pos", 384, {{1, 384}}, 384, 1436038458999000000LL, 1436039006999000000LL},
      {"drive-0708/gnss_urban.pos", 235, {{5, 235}}, 0, 1436038458999000000LL, 1436039006999000000LL},
      {"walk-0827/gnss.pos", 528, {{5, 528}}, 0, 1440437439750000000LL, 1440437573500000000LL},
      {"urbannav-hk-mu1/gnss_f9p.pos", 658, {{4, 638}, {5, 20}}, 0, 1305253993000000000LL, 1305254780000000000LL},
      {"urbannav-hk-mu1/gnss_m8t.pos", 739, {{5, 739}}, 0, 1305253993000000000LL, 1305254780000000000LL},
  };
  int checked = 0;
  for (const PosExpectation& c : cases) {
    const std::string path = test::sharedDataDir() + "/" + c.file;
    if (!std::ifstream(path).good()) continue;
    ReadReport rep;
    auto r = readRtklibPos(path, &rep);
    ASSERT_TRUE(r.ok()) << c.file << ": " << r.status().toString();
    EXPECT_EQ(r->size(), c.epochs) << c.file;
    EXPECT_EQ(rep.skipped, 0u) << c.file;
    std::map<int, int> q;
    std::size_t nv = 0;
    for (const GnssFix& f : r.value()) {
      ++q[f.quality];
      nv += f.has_velocity ? 1 : 0;
    }
    EXPECT_EQ(q, c.q_counts) << c.file;
    EXPECT_EQ(nv, c.with_velocity) << c.file;
    EXPECT_EQ(r->front().t_ns, c.t_first_ns) << c.file;
    EXPECT_EQ(r->back().t_ns, c.t_last_ns) << c.file;
    ++checked;
  }
  if (checked == 0) GTEST_SKIP() << "shared data not found at " << test::sharedDataDir();
}

}  // namespace
}  // namespace rtfgo::io

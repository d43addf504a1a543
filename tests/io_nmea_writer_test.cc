// NMEA output (io/nmea_writer.h): checksums, fields read back by our NMEA reader,
// and the same sentences decoded by an independent decoder, gpsd's gpsdecode
// (Debian gpsd-clients; skipped when absent): position, UTC time, the GST sigmas
// and error ellipse compared with what was written.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "io/gps_time.h"
#include "rtfgo/io/nmea.h"
#include "io/nmea_writer.h"
#include "tests/support/test_files.h"

namespace rtfgo::io {
namespace {

// 2021-05-17 02:33:13 GPST = 02:32:55 UTC (GPS - UTC = 18 s).
TimeNs gpst20210517(int hh, int mm, double ss) {
  return gpsNsFromCalendar(CivilDate{2021, 5, 17}, static_cast<TimeNs>(((hh * 60 + mm) * 60 + ss) * 1e9));
}

Estimate makeEstimate(TimeNs t_ns, double lat_deg, double lon_deg) {
  Estimate e;
  e.t_ns = t_ns;
  e.status = EstimateStatus::kFused;
  e.gnss_quality = 1;
  e.lat_deg = lat_deg;
  e.lon_deg = lon_deg;
  e.h_m = 7.3812;
  e.v_w = Eigen::Vector3d(3.0, 4.0, 0.1);  // 5 m/s towards N 36.87 E
  // Horizontal ellipse: sigma 2 m along 30 deg from north (clockwise), 1 m across;
  // sigma up 0.5 m.
  const double a = 30.0 * M_PI / 180.0;
  Eigen::Matrix2d R;
  R << std::sin(a), std::cos(a), std::cos(a), -std::sin(a);  // columns: major, minor axis (E, N)
  const Eigen::Matrix2d C = R * Eigen::Vector2d(4.0, 1.0).asDiagonal() * R.transpose();
  e.cov_p_m2.setZero();
  e.cov_p_m2.topLeftCorner<2, 2>() = C;
  e.cov_p_m2(2, 2) = 0.25;
  return e;
}

TEST(NmeaWriter, ChecksumOfTheTextbookGga) {
  EXPECT_EQ(nmeaFrame("GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"),
            "$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47\r\n");
}

TEST(NmeaWriter, SentencesAndUtcTime) {
  const Estimate e = makeEstimate(gpst20210517(2, 33, 13.004), 22.301232512, -114.179033047);
  const std::string s = nmeaSentences(e);
  EXPECT_EQ(s.rfind("$GNGGA,023255.00,2218.0739507,N,11410.7419828,W,4,,,7.3812,M,0.0,M,,*", 0), 0u) << s;
  EXPECT_NE(s.find("$GNRMC,023255.00,A,2218.0739507,N,11410.7419828,W,9.719,36.87,170521,,,R*"), std::string::npos)
      << s;
  EXPECT_NE(s.find("$GNGST,023255.00,,2.0000,1.0000,30.00,"), std::string::npos) << s;
  // Class mapping: single point -> GGA 1 (GPS), DGPS -> 2, float -> 5.
  Estimate single = e;
  single.gnss_quality = 5;
  EXPECT_NE(nmeaSentences(single).find(",W,1,,,"), std::string::npos);
  single.gnss_quality = 4;
  EXPECT_NE(nmeaSentences(single).find(",W,2,,,"), std::string::npos);
  single.gnss_quality = 2;
  EXPECT_NE(nmeaSentences(single).find(",W,5,,,"), std::string::npos);
  // No solution: quality 0, no position, RMC void, no GST.
  Estimate none = e;
  none.status = EstimateStatus::kNoSolution;
  const std::string n = nmeaSentences(none);
  EXPECT_EQ(n.rfind("$GNGGA,023255.00,,,,,0,", 0), 0u) << n;
  EXPECT_NE(n.find("$GNRMC,023255.00,V,"), std::string::npos) << n;
  EXPECT_EQ(n.find("GST"), std::string::npos) << n;
}

TEST(NmeaWriter, MinutesCarryIntoDegrees) {
  // 0.99999999999 deg is 59.9999999994' -> rounds to 1 deg 00.0000000'.
  const std::string s = nmeaSentences(makeEstimate(gpst20210517(2, 33, 13), 0.99999999999, 10.0));
  EXPECT_NE(s.find(",0100.0000000,N,01000.0000000,E,"), std::string::npos) << s;
}

std::vector<Estimate> track() {
  std::vector<Estimate> est;
  for (int k = 0; k < 5; ++k) {
    est.push_back(makeEstimate(gpst20210517(2, 33, 13 + k), -33.8567844 + 1e-5 * k, 151.2152967 - 2e-5 * k));
    est.back().h_m = 40.125 + k;
  }
  return est;
}

TEST(NmeaWriter, OurReaderReadsItBack) {
  const std::vector<Estimate> est = track();
  const std::string path = test::tempPath("nmw", "track.nmea");
  ASSERT_TRUE(writeNmea(path, est).ok());
  ReadReport rep;
  auto r = readNmea(path, &rep);
  ASSERT_TRUE(r.ok()) << r.status().toString();
  ASSERT_EQ(r->size(), est.size());
  for (std::size_t k = 0; k < est.size(); ++k) {
    const GnssFix& f = r.value()[k];
    EXPECT_EQ(f.t_ns, est[k].t_ns);
    EXPECT_NEAR(f.lat_deg, est[k].lat_deg, 1e-8);
    EXPECT_NEAR(f.lon_deg, est[k].lon_deg, 1e-8);
    EXPECT_NEAR(f.h_m, est[k].h_m, 1e-4);
    EXPECT_EQ(f.quality, 1);  // GGA 4 = RTK fixed
    EXPECT_NEAR(std::sqrt(f.cov_enu_m2(0, 0)), std::sqrt(est[k].cov_p_m2(0, 0)), 1e-4);
    EXPECT_NEAR(std::sqrt(f.cov_enu_m2(1, 1)), std::sqrt(est[k].cov_p_m2(1, 1)), 1e-4);
    EXPECT_NEAR(std::sqrt(f.cov_enu_m2(2, 2)), 0.5, 1e-4);
  }
  EXPECT_EQ(rep.skipped, 0u);
}

TEST(NmeaWriter, GpsdecodeDecodesWhatWeWrote) {
  if (std::system("command -v gpsdecode >/dev/null 2>&1") != 0) {
    GTEST_SKIP() << "gpsdecode (Debian gpsd-clients) not installed";
  }
  const std::vector<Estimate> est = track();
  const std::string path = test::tempPath("nmw", "gpsd.nmea");
  const std::string json_path = test::tempPath("nmw", "gpsd.json");
  ASSERT_TRUE(writeNmea(path, est).ok());
  ASSERT_EQ(std::system(("gpsdecode -d -j < " + path + " > " + json_path + " 2>/dev/null").c_str()), 0);
  std::ifstream in(json_path);
  std::string line;
  int tpv = 0, gst = 0;
  const char* kUtc[] = {"2021-05-17T02:32:55.000Z", "2021-05-17T02:32:56.000Z", "2021-05-17T02:32:57.000Z",
                        "2021-05-17T02:32:58.000Z", "2021-05-17T02:32:59.000Z"};
  while (std::getline(in, line)) {
    const nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
    ASSERT_TRUE(j.is_object()) << line;
    const std::string time = j.value("time", "");
    int k = -1;
    for (int i = 0; i < 5; ++i) {
      if (time == kUtc[i]) k = i;
    }
    ASSERT_GE(k, 0) << "time not one we wrote: " << line;
    if (j["class"] == "TPV") {
      ++tpv;
      EXPECT_EQ(j.value("mode", 0), 3) << line;
      EXPECT_NEAR(j.value("lat", 0.0), est[k].lat_deg, 2e-9) << line;
      EXPECT_NEAR(j.value("lon", 0.0), est[k].lon_deg, 2e-9) << line;
      EXPECT_NEAR(j.value("altHAE", 0.0), est[k].h_m, 1e-3) << line;
      EXPECT_NEAR(j.value("speed", 0.0), 5.0, 1e-3) << line;
      EXPECT_NEAR(j.value("track", 0.0), std::atan2(3.0, 4.0) * 180.0 / M_PI, 1e-2) << line;
    } else if (j["class"] == "GST") {
      ++gst;
      EXPECT_NEAR(j.value("major", 0.0), 2.0, 1e-3) << line;
      EXPECT_NEAR(j.value("minor", 0.0), 1.0, 1e-3) << line;
      EXPECT_NEAR(j.value("orient", 0.0), 30.0, 1e-2) << line;
      EXPECT_NEAR(j.value("lat", 0.0), std::sqrt(est[k].cov_p_m2(1, 1)), 1e-3) << line;
      EXPECT_NEAR(j.value("lon", 0.0), std::sqrt(est[k].cov_p_m2(0, 0)), 1e-3) << line;
      EXPECT_NEAR(j.value("alt", 0.0), 0.5, 1e-3) << line;
    }
  }
  // gpsd reports a TPV when the next epoch starts: every epoch but possibly the last.
  EXPECT_GE(tpv, 4);
  EXPECT_EQ(gst, 5);
}

}  // namespace
}  // namespace rtfgo::io

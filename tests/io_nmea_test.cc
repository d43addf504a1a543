// NMEA reader: checksums, GGA/RMC/GST/ZDA/PUBX,00 decoding, epoch grouping,
// quality mapping, sigma sources, dates (incl. midnight roll-over), leap
// seconds, and readGnss format sniffing.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "io/gps_time.h"
#include "io/nmea_sentence.h"
#include "rtfgo/io/gnss_file.h"
#include "rtfgo/io/nmea.h"
#include "tests/support/test_files.h"

namespace rtfgo::io {
namespace {

// Per-process temporary files, removed when the binary exits.
std::string writeTemp(const std::string& name, const std::string& text) {
  return test::writeTemp("nmea", name, text);
}

// "$" + body + "*HH\r\n" with the XOR checksum of body.
std::string sentence(const std::string& body) {
  unsigned x = 0;
  for (char c : body) x ^= static_cast<unsigned char>(c);
  char cs[8];
  std::snprintf(cs, sizeof(cs), "*%02X", x);
  return "$" + body + cs + "\r\n";
}

// Well-known reference sentences (checksums as published with them).
const char* kGga = "$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47\r\n";
const char* kRmc = "$GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W*6A\r\n";

TEST(NmeaSentence, ChecksumFraming) {
  std::string_view payload;
  EXPECT_TRUE(nmea::checkFrame(kGga, &payload).ok());
  EXPECT_EQ(payload.substr(0, 6), "GPGGA,");
  EXPECT_TRUE(nmea::checkFrame(kRmc, &payload).ok());
  std::string bad = kGga;
  bad[10] = '6';  // corrupt a digit
  EXPECT_EQ(nmea::checkFrame(bad, &payload).message(), "checksum mismatch");
  EXPECT_FALSE(nmea::checkFrame("$GPGGA,123519,4807.038,N", &payload).ok());     // no '*'
  EXPECT_FALSE(nmea::checkFrame("$GPGGA,123519*4", &payload).ok());             // short checksum
  EXPECT_FALSE(nmea::checkFrame("$GPGGA,123519*4G", &payload).ok());            // not hex
  EXPECT_FALSE(nmea::checkFrame("no dollar here*00", &payload).ok());
  // Binary garbage before the sentence is tolerated (the last '$' starts it).
  EXPECT_TRUE(nmea::checkFrame(std::string("\xb5\x62\x01\x07 junk ") + kGga, &payload).ok());
}

TEST(Nmea, GgaRmcEpochWithLeapSeconds) {
  ReadReport rep;
  auto r = readNmea(writeTemp("basic.nmea", std::string(kGga) + kRmc), &rep, /*leap_seconds=*/9);
  ASSERT_TRUE(r.ok()) << r.status().toString();
  ASSERT_EQ(r->size(), 1u);
  const GnssFix& f = r.value()[0];
  EXPECT_NEAR(f.lat_deg, 48.0 + 7.038 / 60.0, 1e-12);
  EXPECT_NEAR(f.lon_deg, 11.0 + 31.0 / 60.0, 1e-12);
  EXPECT_NEAR(f.h_m, 545.4 + 46.9, 1e-9);  // ellipsoidal = MSL altitude + geoid separation
  EXPECT_EQ(f.quality, 5);                  // GGA 1 (GPS) -> RTKLIB single
  EXPECT_EQ(f.num_sats, 8);
  // UTC 1994-03-23 12:35:19 + 9 s leap (GPS - UTC in 1994) = GPST.
  TimeNs sod = 0;
  ASSERT_TRUE(parseClock("12:35:28", &sod));
  EXPECT_EQ(f.t_ns, gpsNsFromCalendar(CivilDate{1994, 3, 23}, sod));
  // No GST, no PUBX: HDOP fallback sigmas.
  EXPECT_NEAR(f.cov_enu_m2(0, 0), std::pow(kHdopSigmaHorizontalM * 0.9, 2), 1e-9);
  EXPECT_NEAR(f.cov_enu_m2(2, 2), std::pow(kHdopSigmaVerticalM * 0.9, 2), 1e-9);
  // RMC 22.4 kn at 84.4 deg from north.
  ASSERT_TRUE(f.has_velocity);
  const double sog = 22.4 * 1852.0 / 3600.0, c = 84.4 * M_PI / 180.0;
  EXPECT_NEAR(f.v_enu_mps.x(), sog * std::sin(c), 1e-9);
  EXPECT_NEAR(f.v_enu_mps.y(), sog * std::cos(c), 1e-9);
  EXPECT_EQ(f.v_enu_mps.z(), 0.0);
  EXPECT_NEAR(f.cov_v_enu_m2ps2(2, 2), kNmeaNoVerticalSigmaMps * kNmeaNoVerticalSigmaMps, 1e-9);
  EXPECT_EQ(rep.accepted, 1u);
  EXPECT_EQ(rep.skipped, 0u);
}

TEST(Nmea, QualityMappingGstSigmasAndBadLines) {
  std::string text;
  const char* times[] = {"100000.00", "100001.00", "100002.00", "100003.00", "100004.00", "100005.00"};
  const int gga_q[] = {4, 5, 2, 1, 0, 6};
  for (int i = 0; i < 6; ++i) {
    text += sentence(std::string("GNRMC,") + times[i] + ",A,2218.07395,N,11410.74198,E,0.000,,170521,,,D");
    text += sentence(std::string("GNGGA,") + times[i] + ",2218.07395,N,11410.74198,E," + std::to_string(gga_q[i]) +
                     ",12,0.80,5.5,M,-2.5,M,,");
    text += sentence(std::string("GNGST,") + times[i] + ",10.0,,,,1.5,2.5,3.5");
  }
  text += "$GNGGA,100006.00,2218.07395,N,11410.74198,E,1,12,0.80,5.5,M,-2.5,M,,*00\r\n";  // bad checksum
  text += "$GNGGA,100007.00,2218.07395,N\r\n";                                            // no checksum
  text += sentence("GNGGA,1000x8.00,2218.07395,N,11410.74198,E,1,12,0.80,5.5,M,-2.5,M,,");  // bad time
  text += sentence("GPGSV,3,1,11,01,02,03,04");                                            // ignored type
  ReadReport rep;
  auto r = readNmea(writeTemp("quality.nmea", text), &rep);
  ASSERT_TRUE(r.ok()) << r.status().toString();
  ASSERT_EQ(r->size(), 4u);
  EXPECT_EQ(r.value()[0].quality, 1);  // RTK fix
  EXPECT_EQ(r.value()[1].quality, 2);  // RTK float
  EXPECT_EQ(r.value()[2].quality, 4);  // DGPS
  EXPECT_EQ(r.value()[3].quality, 5);  // single
  const GnssFix& f = r.value()[0];
  EXPECT_NEAR(f.cov_enu_m2(0, 0), 2.5 * 2.5, 1e-12);  // E <- sd_lon
  EXPECT_NEAR(f.cov_enu_m2(1, 1), 1.5 * 1.5, 1e-12);  // N <- sd_lat
  EXPECT_NEAR(f.cov_enu_m2(2, 2), 3.5 * 3.5, 1e-12);
  EXPECT_NEAR(f.h_m, 3.0, 1e-12);
  EXPECT_NEAR(f.lat_deg, 22.0 + 18.07395 / 60.0, 1e-12);
  ASSERT_TRUE(f.has_velocity);  // speed 0 without course: zero velocity
  EXPECT_EQ(f.v_enu_mps.head<2>().norm(), 0.0);
  EXPECT_EQ(r.value()[1].t_ns - f.t_ns, kNsPerS);
  // 2021-05-17 10:00:00 UTC + 18 s.
  EXPECT_EQ(f.t_ns, gpsNsFromCalendar(CivilDate{2021, 5, 17}, 10 * 3600 * kNsPerS) + 18 * kNsPerS);
  EXPECT_EQ(rep.lines, 22u);
  EXPECT_EQ(rep.accepted, 4u);
  EXPECT_EQ(rep.skipped, 5u);  // 3 bad lines + 2 epochs with GGA quality 0 and 6
}

TEST(Nmea, PubxPositionAndAccuracy) {
  std::string text;
  text += sentence("GNRMC,023313.00,A,2218.07395,N,11410.74198,E,10.0,90.0,170521,,,A");
  text += sentence("GNGGA,023313.00,2218.07395,N,11410.74198,E,1,12,0.80,5.5,M,-2.5,M,,");
  // PUBX,00: lat lon altRef navStat hAcc vAcc SOG(km/h) COG vVel(down) diffAge HDOP VDOP TDOP numSvs
  text += sentence("PUBX,00,023313.00,2218.07400,N,11410.74200,E,7.380,G3,4.0,6.5,36.0,90.0,-0.50,,0.80,1.20,0.90,14,0,0");
  text += sentence("GNRMC,023314.00,A,2218.07395,N,11410.74198,E,10.0,90.0,170521,,,A");
  text += sentence("PUBX,00,023314.00,2218.07400,N,11410.74200,E,7.380,G2,4.0,6.5,36.0,90.0,-0.50,,0.80,1.20,0.90,14,0,0");
  ReadReport rep;
  auto r = readNmea(writeTemp("pubx.nmea", text), &rep);
  ASSERT_TRUE(r.ok()) << r.status().toString();
  ASSERT_EQ(r->size(), 1u);  // the G2 (2D) epoch is skipped
  const GnssFix& f = r.value()[0];
  EXPECT_NEAR(f.lat_deg, 22.0 + 18.074 / 60.0, 1e-12);  // PUBX position preferred
  EXPECT_NEAR(f.h_m, 7.38, 1e-12);                        // altRef is ellipsoidal
  EXPECT_EQ(f.quality, 5);                                // GGA quality wins over navStat
  EXPECT_NEAR(f.cov_enu_m2(0, 0), 4.0 * 4.0 / 2.0, 1e-12);
  EXPECT_NEAR(f.cov_enu_m2(2, 2), 6.5 * 6.5, 1e-12);
  ASSERT_TRUE(f.has_velocity);
  EXPECT_NEAR(f.v_enu_mps.x(), 10.0 * 1852.0 / 3600.0, 1e-9);  // RMC: 10 kn east
  EXPECT_NEAR(f.v_enu_mps.z(), 0.5, 1e-12);                    // -vVel (down positive)
  EXPECT_EQ(rep.skipped, 1u);
}

TEST(Nmea, DateRollsOverAtMidnightAndZda) {
  std::string text;
  text += sentence("GPRMC,235959.00,A,2218.07395,N,11410.74198,E,0.0,0.0,311221,,,A");
  text += sentence("GPGGA,235959.00,2218.07395,N,11410.74198,E,1,08,1.0,5.0,M,0.0,M,,");
  text += sentence("GPGGA,000000.00,2218.07395,N,11410.74198,E,1,08,1.0,5.0,M,0.0,M,,");  // next day, no RMC
  auto r = readNmea(writeTemp("midnight.nmea", text));
  ASSERT_TRUE(r.ok()) << r.status().toString();
  ASSERT_EQ(r->size(), 2u);
  EXPECT_EQ(r.value()[1].t_ns - r.value()[0].t_ns, kNsPerS);
  EXPECT_EQ(r.value()[1].t_ns, gpsNsFromCalendar(CivilDate{2022, 1, 1}, 0) + 18 * kNsPerS);
  // Date only from a later ZDA: carried backwards.
  std::string z;
  z += sentence("GPGGA,120000.00,2218.07395,N,11410.74198,E,2,08,1.0,5.0,M,0.0,M,,");
  z += sentence("GPZDA,120001.00,02,03,2020,00,00");
  z += sentence("GPGGA,120001.00,2218.07395,N,11410.74198,E,2,08,1.0,5.0,M,0.0,M,,");
  auto rz = readNmea(writeTemp("zda.nmea", z));
  ASSERT_TRUE(rz.ok()) << rz.status().toString();
  ASSERT_EQ(rz->size(), 2u);
  EXPECT_EQ(rz.value()[0].t_ns, gpsNsFromCalendar(CivilDate{2020, 3, 2}, 12 * 3600 * kNsPerS) + 18 * kNsPerS);
}

TEST(Nmea, Errors) {
  // No date anywhere.
  auto nodate = readNmea(writeTemp("nodate.nmea", sentence("GPGGA,120000.00,2218.07395,N,11410.74198,E,1,08,1.0,5.0,M,0.0,M,,")));
  EXPECT_EQ(nodate.status().code(), StatusCode::kParseError);
  EXPECT_NE(nodate.status().message().find("date"), std::string::npos);
  EXPECT_EQ(readNmea(writeTemp("empty.nmea", "")).status().code(), StatusCode::kParseError);
  EXPECT_EQ(readNmea(::testing::TempDir() + "/rtfgo_nmea_missing").status().code(), StatusCode::kIoError);
  EXPECT_EQ(readNmea(writeTemp("leap.nmea", kGga), nullptr, -1).status().code(), StatusCode::kInvalidArgument);
}

TEST(GnssFile, SniffsFormat) {
  const std::string nmea_path = writeTemp("sniff.nmea", std::string(kGga) + kRmc);
  const std::string pos_path = writeTemp(
      "sniff.pos", "% header\n2025/07/08 19:34:18.000 40.0 -105.0 1600.0 1 10 0.01 0.01 0.02 0 0 0 0.00 0.0\n");
  EXPECT_EQ(sniffGnssFormat(nmea_path), GnssFileFormat::kNmea);
  EXPECT_EQ(sniffGnssFormat(pos_path), GnssFileFormat::kRtklibPos);
  auto a = readGnss(nmea_path);
  auto b = readGnss(pos_path);
  ASSERT_TRUE(a.ok()) << a.status().toString();
  ASSERT_TRUE(b.ok()) << b.status().toString();
  EXPECT_EQ(a->front().quality, 5);
  EXPECT_EQ(b->front().quality, 1);
  EXPECT_EQ(readGnss(writeTemp("sniff.txt", "hello\nworld\n")).status().code(), StatusCode::kParseError);
}

}  // namespace
}  // namespace rtfgo::io

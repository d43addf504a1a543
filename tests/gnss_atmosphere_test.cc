// Atmosphere models (gnss/atmosphere.h) and the options of the measurement
// builder / single-point solution: physical magnitudes and limits.
#include <gtest/gtest.h>

#include <cmath>

#include "gnss/atmosphere.h"
#include "gnss/gnss_time.h"
#include "gnss/single_point.h"

namespace rtfgo::gnss {
namespace {

constexpr double kDeg = M_PI / 180.0;

TimeNs at(int hour_utc) {
  TimeNs t = 0;
  EXPECT_TRUE(calendarToNs(2021, 5, 17, hour_utc, 0, 0, &t));
  return t;
}

TEST(Klobuchar, NightFloorDaytimeBulgeAndSlantFactor) {
  // The coefficients of hksc137c.21n (GPSA/GPSB).
  KlobucharCoefficients k{
      {7.4506e-09, 2.2352e-08, -5.9605e-08, -1.1921e-07}, {8.6016e+04, 8.1920e+04, -1.3107e+05, -5.2429e+05}, true};
  const Geodetic hk{22.3 * kDeg, 114.18 * kDeg, 10.0};
  // Local night at Hong Kong (UTC 18 h = 02 h local): the 5 ns floor times c.
  EXPECT_NEAR(klobucharDelay_m(k, hk, 0.0, 90.0 * kDeg, at(18)), 5e-9 * 299792458.0 * (1.0 + 16.0 * std::pow(0.03, 3)),
              1e-6);
  // Local early afternoon (UTC 06 h = 14 h local): more than the floor, less than 30 m at zenith.
  const double noon = klobucharDelay_m(k, hk, 0.0, 90.0 * kDeg, at(6));
  EXPECT_GT(noon, 3.0);
  EXPECT_LT(noon, 30.0);
  // Slant factor 1 + 16 (0.53 - E)^3: about 3x at 5 deg, monotonic.
  double prev = 1e9;
  for (double el = 5.0; el <= 90.0; el += 5.0) {
    const double d = klobucharDelay_m(k, hk, 1.0, el * kDeg, at(18));
    EXPECT_LE(d, prev + 1e-9);
    prev = d;
  }
  EXPECT_EQ(klobucharDelay_m(k, hk, 0.0, -1.0 * kDeg, at(6)), 0.0);
  // Without coefficients: the fallback set, still a delay.
  EXPECT_GT(klobucharDelay_m(KlobucharCoefficients{}, hk, 0.0, 90.0 * kDeg, at(6)), 1.0);
}

TEST(Troposphere, ZenithMagnitudesAndMapping) {
  const Geodetic sea{22.3 * kDeg, 114.18 * kDeg, 0.0};
  double var = 0.0;
  const double zenith = sbasMopsTroposphere_m(sea, 90.0 * kDeg, at(6), &var);
  // MOPS at 22 deg latitude in May, sea level: dry ~2.31 m + wet ~0.2-0.3 m.
  EXPECT_GT(zenith, 2.4);
  EXPECT_LT(zenith, 2.8);
  EXPECT_NEAR(std::sqrt(var), 0.12, 1e-3);  // mapping ~1 at zenith
  const double low = sbasMopsTroposphere_m(sea, 10.0 * kDeg, at(6), &var);
  EXPECT_NEAR(low / zenith,
              1.001 / std::sqrt(0.002001 + std::pow(std::sin(10.0 * kDeg), 2)) / (1.001 / std::sqrt(1.002001)), 1e-9);
  // Height lowers it (1600 m: ~18 % less dry delay).
  const Geodetic high{40.1 * kDeg, -105.1 * kDeg, 1600.0};
  EXPECT_LT(sbasMopsTroposphere_m(high, 90.0 * kDeg, at(6), &var), 2.1);
  EXPECT_EQ(sbasMopsTroposphere_m(Geodetic{0, 0, 20000.0}, 1.0, at(6), &var), 0.0);
  // Saastamoinen agrees with MOPS at zenith within ~10 cm.
  EXPECT_NEAR(saastamoinen_m(sea, 90.0 * kDeg), zenith, 0.15);
  EXPECT_GT(saastamoinen_m(sea, 15.0 * kDeg), 3.5 * zenith);
}

TEST(GnssOptions, ValidateRefusesNonsense) {
  SppOptions o;
  EXPECT_TRUE(o.validate().ok());
  o.measurement.elevation_mask_rad = 2.0;
  EXPECT_EQ(o.validate().code(), StatusCode::kInvalidArgument);
  o = SppOptions{};
  o.measurement.systems.fill(false);
  EXPECT_FALSE(o.validate().ok());
  o = SppOptions{};
  o.measurement.doppler_sigma_hz = 0.0;
  EXPECT_FALSE(o.validate().ok());
  o = SppOptions{};
  o.max_gdop = -1.0;
  EXPECT_FALSE(o.validate().ok());
  std::array<bool, kNumSystems> s{};
  EXPECT_TRUE(parseSystems("GC", &s));
  EXPECT_TRUE(s[static_cast<int>(System::kGps)] && s[static_cast<int>(System::kBeidou)] &&
              !s[static_cast<int>(System::kGalileo)]);
  EXPECT_FALSE(parseSystems("GX", &s));
  EXPECT_FALSE(parseSystems("", &s));
  EXPECT_DOUBLE_EQ(chiSquare999(1), 10.8);
  EXPECT_DOUBLE_EQ(chiSquare999(10), 29.6);
}

}  // namespace
}  // namespace rtfgo::gnss

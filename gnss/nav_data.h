// Broadcast navigation data: Keplerian ephemerides (GPS, Galileo, BeiDou, QZSS)
// and the ionosphere / time parameters of the navigation message headers, with
// the choice of the ephemeris to use at a time.
#pragma once

#include <array>
#include <optional>
#include <vector>

#include "rtfgo/satellite_measurement.h"
#include "rtfgo/time.h"

namespace rtfgo::gnss {

// One broadcast Keplerian record (IS-GPS-200 table 20-III; Galileo OS SIS ICD
// 5.1.1; BDS-SIS-ICD-B1I 5.2.4). Times are GPST; toe_sow_s is the time of
// ephemeris in the system's own week (BDT for BeiDou), as the orbit equations
// use it.
struct KeplerEphemeris {
  SatelliteId sat;
  TimeNs toc_ns = 0;  // clock reference time, GPST
  TimeNs toe_ns = 0;  // ephemeris reference time, GPST
  double toe_sow_s = 0.0;
  double af0_s = 0.0, af1 = 0.0, af2_per_s = 0.0;
  double sqrt_a = 0.0, e = 0.0, i0 = 0.0, idot = 0.0;
  double omega0 = 0.0, omega_dot = 0.0, omega = 0.0, m0 = 0.0, delta_n = 0.0;  // rad, rad/s
  double cuc = 0.0, cus = 0.0, crc = 0.0, crs = 0.0, cic = 0.0, cis = 0.0;
  int iode = 0, iodc = 0;
  int health = 0;        // SV health (GPS: 6 bits; BDS: SatH1; Galileo: bit field)
  double ura_m = 0.0;    // SV accuracy (URA / SISA), m
  // Group delays, s: GPS/QZSS TGD; BeiDou TGD1 (B1I), TGD2 (B2I); Galileo
  // BGD E1-E5a, E1-E5b.
  std::array<double, 2> tgd_s = {0.0, 0.0};
  double fit_interval_h = 0.0;
  int data_sources = 0;  // Galileo data source bits (I/NAV, F/NAV)
};

// Klobuchar coefficients alpha0..3 (s, s/semicircle^n) and beta0..3
// (s, s/semicircle^n) (IS-GPS-200 20.3.3.5.1.7).
struct KlobucharCoefficients {
  std::array<double, 4> alpha = {0, 0, 0, 0};
  std::array<double, 4> beta = {0, 0, 0, 0};
  bool valid = false;
};

struct NavData {
  std::vector<KeplerEphemeris> ephemerides;
  KlobucharCoefficients gps_iono;  // GPSA/GPSB, or RINEX 2 ION ALPHA/BETA
  KlobucharCoefficients bds_iono;  // BDSA/BDSB
  KlobucharCoefficients gal_iono;  // unused (NeQuick GAL coefficients not modelled)
  std::optional<int> leap_seconds;  // GPS - UTC, s

  // Adds another file's records (ionosphere: the first valid set wins).
  void merge(const NavData& other);
};

// Longest |t - toe| an ephemeris is used for, per system (RTKLIB MAXDTOE*:
// GPS/QZSS 2 h, Galileo 4 h, BeiDou 6 h; the BDS 1 h update with 6 h reach
// matches its curve fit).
double maxEphemerisAge_s(System s);

// The ephemeris of `sat` with the toe nearest t within maxEphemerisAge_s;
// nullptr if none. Health is not checked here (the caller reports unhealthy
// satellites, RTKLIB satexclude() does the same after its seleph()).
const KeplerEphemeris* selectEphemeris(const NavData& nav, const SatelliteId& sat, TimeNs t_ns);

}  // namespace rtfgo::gnss

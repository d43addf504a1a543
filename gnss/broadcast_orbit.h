// Satellite position, velocity and clock from a broadcast Keplerian ephemeris.
//
// Orbit: IS-GPS-200 table 20-IV (user algorithm for the ephemeris), with each
// system's gravitational constant and Earth rate (GPS/QZSS: 3.986005e14 m^3/s^2,
// 7.2921151467e-5 rad/s; Galileo: 3.986004418e14, 7.2921151467e-5; BeiDou
// CGCS2000: 3.986004418e14, 7.292115e-5). BeiDou GEO satellites (C01-C05,
// C59-C63) follow BDS-SIS-ICD-B1I 3.0 table 5-11: the orbit is computed in
// the inertial-like frame (Omega without the Earth-rate term), rotated by
// -5 deg about x, then by omega_e * tk about z.
// Velocity: the time derivative of the same equations (analytic).
// Clock (IS-GPS-200 20.3.3.3.3.1): af0 + af1 (t - toc) + af2 (t - toc)^2 plus
// the relativistic term F e sqrt(A) sin(E), F = -2 sqrt(mu) / c^2; the group
// delay is not included here (see groupDelay_s).
// All times are GPST (TimeNs); the caller passes the transmit time.
#pragma once

#include <Eigen/Core>

#include "gnss/nav_data.h"

namespace rtfgo::gnss {

constexpr double kSpeedOfLight_mps = 299792458.0;
// The Earth rate of the Sagnac term and the receiver-side models (IS-GPS-200).
constexpr double kEarthRate_radps = 7.2921151467e-5;

struct SatelliteState {
  Eigen::Vector3d p_e_m = Eigen::Vector3d::Zero();    // ECEF of the time evaluated
  Eigen::Vector3d v_e_mps = Eigen::Vector3d::Zero();  // ECEF velocity (rotating frame)
  double clock_s = 0.0;        // polynomial + relativistic term, s
  double clock_drift = 0.0;    // its derivative, s/s
  double relativistic_s = 0.0; // the relativistic part alone, s
};

double gravitationalConstant(System s);
double systemEarthRate(System s);
bool isBeidouGeo(const SatelliteId& sat);

// Satellite state at GPST t.
SatelliteState evaluateEphemeris(const KeplerEphemeris& eph, TimeNs t_ns);

// Clock polynomial (no relativistic term) at the time of the satellite clock
// t_sv: solves t = t_sv - dt(t) by two fixed-point steps (dt ~ 1 ms, af1 ~
// 1e-11: converged to < 1e-20 s).
double clockPolynomialAtSvTime_s(const KeplerEphemeris& eph, TimeNs t_sv_ns);

// The group delay to subtract from the clock for the band-1 code of the
// system: GPS/QZSS TGD (IS-GPS-200 20.3.3.3.3.2), BeiDou TGD1 for B1I
// (BDS-SIS-ICD-B1I 5.2.4.10), Galileo BGD(E1,E5b) for I/NAV, BGD(E1,E5a) for
// F/NAV records (Galileo OS SIS ICD 5.1.5).
double groupDelay_s(const KeplerEphemeris& eph);

}  // namespace rtfgo::gnss

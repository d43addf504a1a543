#include "gnss/broadcast_orbit.h"

#include <cmath>

namespace rtfgo::gnss {

namespace {
constexpr int kMaxKeplerIterations = 30;
constexpr double kKeplerTolerance = 1e-13;
constexpr double kSin5 = -0.0871557427476582;  // sin(-5 deg)
constexpr double kCos5 = 0.9961946980917456;
}  // namespace

double gravitationalConstant(System s) {
  switch (s) {
    case System::kGalileo:
    case System::kBeidou: return 3.986004418e14;
    default: return 3.986005e14;
  }
}

double systemEarthRate(System s) { return s == System::kBeidou ? 7.292115e-5 : kEarthRate_radps; }

bool isBeidouGeo(const SatelliteId& sat) {
  return sat.system == System::kBeidou && (sat.prn <= 5 || (sat.prn >= 59 && sat.prn <= 63));
}

SatelliteState evaluateEphemeris(const KeplerEphemeris& eph, TimeNs t_ns) {
  SatelliteState st;
  const double mu = gravitationalConstant(eph.sat.system);
  const double omega_e = systemEarthRate(eph.sat.system);
  const double a = eph.sqrt_a * eph.sqrt_a;
  const double tk = nsToSeconds(t_ns - eph.toe_ns);
  const double n = std::sqrt(mu / (a * a * a)) + eph.delta_n;
  const double m = eph.m0 + n * tk;
  double e_anom = m;
  for (int k = 0; k < kMaxKeplerIterations; ++k) {
    const double step = (e_anom - eph.e * std::sin(e_anom) - m) / (1.0 - eph.e * std::cos(e_anom));
    e_anom -= step;
    if (std::fabs(step) < kKeplerTolerance) break;
  }
  const double sin_e = std::sin(e_anom), cos_e = std::cos(e_anom);
  const double one_minus = 1.0 - eph.e * cos_e;
  const double e_dot = n / one_minus;
  const double root = std::sqrt(1.0 - eph.e * eph.e);
  const double nu = std::atan2(root * sin_e, cos_e - eph.e);
  const double nu_dot = e_dot * root / one_minus;
  const double phi = nu + eph.omega;
  const double s2 = std::sin(2.0 * phi), c2 = std::cos(2.0 * phi);
  const double u = phi + eph.cus * s2 + eph.cuc * c2;
  const double r = a * one_minus + eph.crs * s2 + eph.crc * c2;
  const double inc = eph.i0 + eph.idot * tk + eph.cis * s2 + eph.cic * c2;
  const double u_dot = nu_dot * (1.0 + 2.0 * (eph.cus * c2 - eph.cuc * s2));
  const double r_dot = a * eph.e * sin_e * e_dot + 2.0 * nu_dot * (eph.crs * c2 - eph.crc * s2);
  const double inc_dot = eph.idot + 2.0 * nu_dot * (eph.cis * c2 - eph.cic * s2);
  const double xp = r * std::cos(u), yp = r * std::sin(u);
  const double xp_dot = r_dot * std::cos(u) - r * u_dot * std::sin(u);
  const double yp_dot = r_dot * std::sin(u) + r * u_dot * std::cos(u);

  const bool geo = isBeidouGeo(eph.sat);
  // GEO: Omega in the inertial-like frame; the others directly Earth-fixed.
  const double big_omega_dot = geo ? eph.omega_dot : eph.omega_dot - omega_e;
  const double big_omega = eph.omega0 + big_omega_dot * tk - omega_e * eph.toe_sow_s;
  const double so = std::sin(big_omega), co = std::cos(big_omega);
  const double si = std::sin(inc), ci = std::cos(inc);
  const Eigen::Vector3d p(xp * co - yp * ci * so, xp * so + yp * ci * co, yp * si);
  const Eigen::Vector3d v(xp_dot * co - yp_dot * ci * so + yp * si * inc_dot * so - p.y() * big_omega_dot,
                          xp_dot * so + yp_dot * ci * co - yp * si * inc_dot * co + p.x() * big_omega_dot,
                          yp_dot * si + yp * ci * inc_dot);
  if (geo) {
    Eigen::Matrix3d rx;
    rx << 1, 0, 0, 0, kCos5, kSin5, 0, -kSin5, kCos5;
    const double sz = std::sin(omega_e * tk), cz = std::cos(omega_e * tk);
    Eigen::Matrix3d rz, rz_dot;
    rz << cz, sz, 0, -sz, cz, 0, 0, 0, 1;
    rz_dot << -sz, cz, 0, -cz, -sz, 0, 0, 0, 0;
    rz_dot *= omega_e;
    st.p_e_m = rz * rx * p;
    st.v_e_mps = rz_dot * rx * p + rz * rx * v;
  } else {
    st.p_e_m = p;
    st.v_e_mps = v;
  }
  const double tc = nsToSeconds(t_ns - eph.toc_ns);
  const double c2l = kSpeedOfLight_mps * kSpeedOfLight_mps;
  st.relativistic_s = -2.0 * std::sqrt(mu * a) * eph.e * sin_e / c2l;
  st.clock_s = eph.af0_s + eph.af1 * tc + eph.af2_per_s * tc * tc + st.relativistic_s;
  st.clock_drift = eph.af1 + 2.0 * eph.af2_per_s * tc - 2.0 * std::sqrt(mu * a) * eph.e * cos_e * e_dot / c2l;
  return st;
}

double clockPolynomialAtSvTime_s(const KeplerEphemeris& eph, TimeNs t_sv_ns) {
  const double ts = nsToSeconds(t_sv_ns - eph.toc_ns);
  double t = ts;
  for (int k = 0; k < 2; ++k) t = ts - (eph.af0_s + eph.af1 * t + eph.af2_per_s * t * t);
  return eph.af0_s + eph.af1 * t + eph.af2_per_s * t * t;
}

double groupDelay_s(const KeplerEphemeris& eph) {
  switch (eph.sat.system) {
    case System::kGalileo: return (eph.data_sources & (1 << 8)) ? eph.tgd_s[0] : eph.tgd_s[1];
    default: return eph.tgd_s[0];
  }
}

}  // namespace rtfgo::gnss

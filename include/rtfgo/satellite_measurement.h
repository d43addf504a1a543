// The contract between the GNSS measurement preparation (RINEX / broadcast ephemeris /
// atmosphere, gnss/) and the tightly coupled factors of the smoother (estimator/).
//
// One SatelliteMeasurement is one satellite's code pseudorange (and Doppler) at one
// receive epoch with everything the receiver-side model needs already evaluated:
//
//   ρ = |p_e_sat − p_e_ant| + sagnac_m + c·dt_rx(sys) − sat_clock_m + iono_m + tropo_m + ε
//   ρ̇ = −λ·D = u·(v_e_sat − v_e_ant) + c·ḋt_rx − sat_clock_drift_mps + ε̇
//
// (u = unit vector receiver→satellite; IS-GPS-200 §20.3.3.3.3, RTKLIB manual E.6.)
// The satellite state is evaluated at the signal's transmit time in the ECEF frame of
// that time; the Earth-rotation (Sagnac) term over the flight time is carried as
// sagnac_m, evaluated at the approximate receiver position (its receiver-position
// sensitivity is ω_e·|p_sat|/c ≈ 6e-6 m/m, negligible at the ~100 m a prior can be off).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <vector>

#include "rtfgo/time.h"

namespace rtfgo::gnss {

enum class System : std::uint8_t { kGps = 0, kGlonass, kGalileo, kBeidou, kQzss, kSbas };
constexpr int kNumSystems = 6;

struct SatelliteId {
  System system = System::kGps;
  int prn = 0;  // RINEX satellite number (G01 -> 1, C06 -> 6)
  friend bool operator==(const SatelliteId& a, const SatelliteId& b) {
    return a.system == b.system && a.prn == b.prn;
  }
  friend bool operator<(const SatelliteId& a, const SatelliteId& b) {
    return a.system != b.system ? a.system < b.system : a.prn < b.prn;
  }
};

struct SatelliteMeasurement {
  SatelliteId sat;
  double pseudorange_m = std::numeric_limits<double>::quiet_NaN();       // raw code pseudorange
  double range_rate_mps = std::numeric_limits<double>::quiet_NaN();      // −λ·Doppler, NaN: none
  double cn0_dbhz = std::numeric_limits<double>::quiet_NaN();
  Eigen::Vector3d p_e_sat_m = Eigen::Vector3d::Zero();    // ECEF at transmit time, m
  Eigen::Vector3d v_e_sat_mps = Eigen::Vector3d::Zero();  // ECEF velocity at transmit time, m/s
  double sat_clock_m = 0.0;          // c·dt_sat incl. relativistic term and group delay, m
  double sat_clock_drift_mps = 0.0;  // c·ḋt_sat, m/s
  double sagnac_m = 0.0;             // ω_e (x_s y_r − y_s x_r) / c at the approximate receiver position, m
  double iono_m = 0.0;               // ionospheric code delay (Klobuchar / BDS), m
  double tropo_m = 0.0;              // tropospheric delay (Saastamoinen + mapping), m
  double elevation_rad = 0.0;
  double azimuth_rad = 0.0;
  double sigma_pr_m = 3.0;           // code σ from the elevation / C/N0 model, m
  double sigma_rr_mps = 0.1;         // range-rate σ, m/s
};

// The satellites of one receive epoch (GPS time), the input of the tightly coupled path.
struct SatelliteEpoch {
  TimeNs t_ns = 0;
  std::vector<SatelliteMeasurement> sats;
};

}  // namespace rtfgo::gnss

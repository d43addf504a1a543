// rtfgo::sim - raw GNSS for the tightly coupled path: pseudoranges and Doppler
// range rates of a simulated constellation seen by the antenna of a SimData
// trajectory, with known truth.
//
// Orbits are circular (GPS: 6 planes × 4, radius 26 560 km, inclination 55°;
// BeiDou MEO: 3 planes × 8, 27 906 km, 55°) in an inertial frame turned into ECEF by
// the Earth's rotation. Each epoch's signal flight time is iterated; the range is
// taken in the ECEF frame of the receive time, so the Sagnac term is exact and is
// reported as sagnac_m against the transmit-time position p_e_sat_m, as
// gnss/satellite_measurement.h defines. The true range rate is the time derivative
// of that range (central difference), so the factors' approximations are tested,
// not assumed. Receiver clock: a bias per constellation plus a common drift, a
// random walk; satellite clocks: a constant offset and drift, reported exactly;
// ionosphere and troposphere: a vertical delay mapped by 1/sin(el), reported with
// a residual fraction left in the measurement; errors: white noise with σ growing at
// low elevation, and NLOS biases (a positive range error held over a run of epochs).
// Visibility: elevation mask, and in the "canyon" intervals only the max_visible
// highest satellites.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "rtfgo/satellite_measurement.h"
#include "sim/simulator.h"

namespace rtfgo::sim {

struct SatelliteSimOptions {
  bool gps = true, beidou = false;
  double rate_hz = 1.0;                 // epochs at whole multiples of 1/rate, Hz
  double elevation_mask_deg = 15.0;
  double sigma_pr_zenith_m = 1.5;       // code σ at zenith; σ(el) = σ_z / sin(el), m
  double sigma_rr_mps = 0.05;           // range-rate σ, m/s
  double iono_zenith_m = 4.0, tropo_zenith_m = 2.4;  // vertical delays, m
  double atmosphere_residual = 0.0;     // fraction of the delays left uncorrected in the measurement, 1
  double clock_drift_mps = 50.0;        // receiver clock drift, c·ḋt, m/s
  double clock_rw_mps_sqrt_s = 0.5;     // its random walk, m/s/√s
  double nlos_prob = 0.0;               // per satellite epoch, probability an NLOS run starts
  double nlos_min_m = 20.0, nlos_max_m = 150.0;  // NLOS bias range, m
  double nlos_run_s = 5.0;              // NLOS runs last this long, s
  std::vector<std::pair<double, double>> canyon_s;  // [start, end) relative to start: only max_visible satellites
  int max_visible = 3;
  std::uint64_t seed = 1;
};

struct SatelliteEpochTruth {
  TimeNs t_ns = 0;
  std::vector<gnss::SatelliteMeasurement> sats;  // as a receiver would report them
  std::vector<double> nlos_bias_m;               // parallel: the NLOS error in each pseudorange, m
  Eigen::Vector3d p_e_ant_m = Eigen::Vector3d::Zero();  // true antenna, ECEF, m
};

std::vector<SatelliteEpochTruth> simulateSatellites(const SimData& data, const SatelliteSimOptions& options);

}  // namespace rtfgo::sim

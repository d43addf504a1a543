// Builds one epoch's SatelliteMeasurement list (satellite_measurement.h, the
// tightly coupled factors' input) from RINEX observations, broadcast
// navigation data and an approximate receiver position.
//
// Two stages, so a solver can re-evaluate the receiver-side terms while its
// position moves:
//  1. prepareSatellites - per satellite with a band-1 pseudorange: the
//     ephemeris nearest the epoch (health and URA checked), the transmit time
//     t_tx = t_rx - P/c - dt_sv (the pseudorange is the satellite-clock time of
//     flight, so no iteration on the geometric range is needed; IS-GPS-200
//     20.3.3.3.3.1), the satellite state at t_tx, its clock with the
//     relativistic term minus the band-1 group delay, and -lambda * Doppler.
//  2. applyReceiverModels - at the receiver position: azimuth / elevation, the
//     Sagnac term, Klobuchar ionosphere (GPS coefficients scaled to the band),
//     troposphere, and the code sigma of RTKLIB's error model
//        sigma^2 = f_sys^2 eratio^2 (a^2 + b^2 / sin el) + sigma_eph^2
//                  + sigma_cbias^2 + (0.5 I)^2 (f1/f)^2 + sigma_trop^2
//     (RTKLIB 2.4.3 pntpos.c varerr() and rescode(): eratio 100, a = b =
//     0.003 m, el floored at 5 deg, f_sys 1 (GLONASS 1.5, SBAS 3), code bias
//     0.3 m, broadcast ionosphere 50 %; sigma_eph from the URA index table),
//     then the elevation and C/N0 masks.
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "gnss/nav_data.h"
#include "gnss/rinex_obs.h"
#include "rtfgo/satellite_measurement.h"
#include "rtfgo/status.h"

namespace rtfgo::gnss {

enum class TroposphereModel { kSbasMops, kSaastamoinen, kNone };
enum class IonosphereModel { kBroadcastKlobuchar, kNone };

struct MeasurementOptions {
  double elevation_mask_rad = 15.0 * M_PI / 180.0;  // [0, pi/2)
  // Systems used, indexed by System (default GPS, Galileo, BeiDou, QZSS; no
  // GLONASS / SBAS orbit model here).
  std::array<bool, kNumSystems> systems = {true, false, true, true, true, false};
  double min_cn0_dbhz = 0.0;  // 0: no C/N0 mask
  TroposphereModel troposphere = TroposphereModel::kSbasMops;
  IonosphereModel ionosphere = IonosphereModel::kBroadcastKlobuchar;
  // RTKLIB's error model (stats-eratio1, stats-errphase, stats-errphaseel,
  // stats-errdoppler).
  double code_phase_ratio = 100.0;
  double err_a_m = 0.003;
  double err_b_m = 0.003;
  double code_bias_sigma_m = 0.3;
  double iono_relative_error = 0.5;
  double doppler_sigma_hz = 1.0;
  double max_ephemeris_sigma_m = 300.0;  // larger URA -> satellite excluded

  Status validate() const;
};

enum class SatelliteOutcome {
  kUsed = 0,
  kSystemNotSelected,
  kNoPseudorange,
  kNoEphemeris,
  kUnhealthy,
  kInvalidAccuracy,
  kBelowElevationMask,
  kBelowCn0Mask,
};
const char* toString(SatelliteOutcome o);

struct SatelliteRejection {
  SatelliteId sat;
  SatelliteOutcome outcome = SatelliteOutcome::kUsed;
};

// Stage-1 output: the satellite-side terms of a measurement (receiver-side
// fields still at their defaults) plus what stage 2 needs.
struct PreparedSatellite {
  SatelliteMeasurement m;
  double ephemeris_var_m2 = 0.0;
  double carrier_hz = 0.0;
};

double band1CarrierHz(System s);  // 0 for GLONASS (FDMA, not modelled)

std::vector<PreparedSatellite> prepareSatellites(const ObservationEpoch& epoch, const NavData& nav,
                                                 const MeasurementOptions& options,
                                                 std::vector<SatelliteRejection>* rejected = nullptr);

// Stage 2 at receiver position p_e_rx_m (must be a terrestrial point). With
// apply_masks = false every prepared satellite is returned (a solver's first
// iteration from an unknown position).
std::vector<SatelliteMeasurement> applyReceiverModels(const std::vector<PreparedSatellite>& prepared,
                                                      const Eigen::Vector3d& p_e_rx_m, TimeNs t_rx_ns, const NavData& nav,
                                                      const MeasurementOptions& options, bool apply_masks = true,
                                                      std::vector<SatelliteRejection>* rejected = nullptr);

// Both stages. kInvalidArgument if the options are invalid or p_e_approx_m is
// not within 5000..10000 km of the Earth's centre.
Result<std::vector<SatelliteMeasurement>> buildSatelliteMeasurements(const ObservationEpoch& epoch, const NavData& nav,
                                                                     const Eigen::Vector3d& p_e_approx_m,
                                                                     const MeasurementOptions& options,
                                                                     std::vector<SatelliteRejection>* rejected = nullptr);

// Parses a system list "GCEJ" into MeasurementOptions::systems (false on an
// unknown letter or an empty list).
bool parseSystems(const std::string& letters, std::array<bool, kNumSystems>* out);

}  // namespace rtfgo::gnss

// RINEX 3.0x observation reader (RINEX 3.05 format definition, sections 5.1
// and A.2-A.4): the header (version, observation types per system, approximate
// position, interval) and the epochs with their flags; per satellite the code,
// phase, Doppler and signal strength of the first frequency band:
//   GPS L1 (C1C, then P/W/Y/M/S/L/X), GLONASS G1 (1C, 1P), Galileo E1 (1C, 1A,
//   1B, 1X, 1Z), BeiDou B1I (2I, 2Q, 2X; RINEX 3.02 "1I" read as 2I), QZSS L1
//   (1C, 1S, 1L, 1X), SBAS L1 (1C).
// The code used per system is the first of its list present in the header
// (RTKLIB rinex.c picks by the same kind of per-header priority).
//
// Policy (nothing throws):
//  * cannot open -> kIoError; not an observation file, RINEX 2 or 4, missing
//    "END OF HEADER", malformed header record -> kParseError "<path>:<line>: why".
//  * Epochs: flags 0/1 are kept; 2-5 and their special records, 6 (cycle-slip
//    records) are skipped. A malformed epoch line or satellite record makes the
//    reader skip to the next '>' line with a warning "line N: ..." (nothing
//    else is lost); a malformed value drops only that satellite of that epoch.
//  * No epoch at all -> kParseError.
#pragma once

#include <Eigen/Core>
#include <array>
#include <limits>
#include <string>
#include <vector>

#include "rtfgo/satellite_measurement.h"
#include "rtfgo/status.h"
#include "rtfgo/time.h"

namespace rtfgo::gnss {

struct ObservationHeader {
  double version = 0.0;
  char file_system = 'M';  // 'G', 'C', ..., 'M' mixed
  // Observation types as written ("C1C", "L1C", ...) per system.
  std::array<std::vector<std::string>, kNumSystems> obs_types;
  // The band-1 code used per system ("1C", "2I"; empty: none).
  std::array<std::string, kNumSystems> band1_code;
  Eigen::Vector3d approx_p_e_m = Eigen::Vector3d::Zero();  // zero when unknown
  double interval_s = std::numeric_limits<double>::quiet_NaN();
};

struct SatelliteObservation {
  SatelliteId sat;
  double pseudorange_m = std::numeric_limits<double>::quiet_NaN();
  double carrier_cycles = std::numeric_limits<double>::quiet_NaN();
  double doppler_hz = std::numeric_limits<double>::quiet_NaN();
  double cn0_dbhz = std::numeric_limits<double>::quiet_NaN();
  int lli = 0;  // loss-of-lock indicator of the phase (bit 0: slip)
};

struct ObservationEpoch {
  TimeNs t_ns = 0;  // receiver time tag, GPST
  int flag = 0;     // 0 ok, 1 power failure before this epoch
  double receiver_clock_offset_s = std::numeric_limits<double>::quiet_NaN();
  std::vector<SatelliteObservation> sats;  // in file order
};

struct ObservationFile {
  ObservationHeader header;
  std::vector<ObservationEpoch> epochs;
  std::vector<std::string> warnings;  // "line N: ..."
};

Result<ObservationFile> readRinexObs(const std::string& path);

// RINEX time-system of the file must be GPS (or blank = GPS for G/M files);
// other time systems are refused at the header.

}  // namespace rtfgo::gnss

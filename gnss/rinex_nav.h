// RINEX navigation reader: RINEX 3.0x GNSS navigation files (single-system or
// mixed; RINEX 3.05 A.6-A.14) and RINEX 2.1x GPS navigation files (2.11 A.4).
// Keeps the Keplerian records of GPS, Galileo, BeiDou and QZSS; GLONASS,
// SBAS and IRNSS records are read past (not modelled). Header: GPS and BeiDou
// Klobuchar coefficients (GPSA/GPSB, BDSA/BDSB, RINEX 2 ION ALPHA/ION BETA) and
// LEAP SECONDS.
//
// Conventions: toc/toe are GPST; BeiDou toc (a BDT calendar time) and toe
// (BDT week + seconds) are moved to GPST by +14 s; toe_sow_s stays in the
// system's own week for the orbit equations. toe is taken in the week nearest
// the toc (RINEX week numbers at a rollover).
//
// Policy (nothing throws): cannot open -> kIoError; not a navigation file,
// unsupported version/system (RINEX 2 GLONASS 'G', RINEX 4), missing END OF
// HEADER, malformed header record -> kParseError "<path>:<line>: why". A
// malformed or truncated record, or one with an implausible orbit
// (sqrt(A) < 1000 m^1/2, e outside [0, 1)), is dropped with a warning
// "line N: ..."; the rest of the file is kept. No usable record -> kParseError.
#pragma once

#include <string>
#include <vector>

#include "gnss/nav_data.h"
#include "rtfgo/status.h"

namespace rtfgo::gnss {

struct NavFile {
  double version = 0.0;
  NavData data;
  std::vector<std::string> warnings;
};

Result<NavFile> readRinexNav(const std::string& path);

}  // namespace rtfgo::gnss

// Estimates as NMEA 0183 sentences (GGA, RMC, GST), the format other software
// reads a position from. Fields follow NMEA 0183 v4.10 (the sentences decoded by
// io/nmea_sentence.h read them back):
//  * GGA: UTC time, lat/lon (ddmm.mmmmmmm, 1e-7 min = 0.2 mm), fix quality from
//    the RTKLIB class of the fused input (rtklibQualityOf: 1 fix -> 4 RTK fixed,
//    2 float -> 5 RTK float, 4 dgps / 3 sbas -> 2 DGPS, 5 single / 6 ppp -> 1
//    GPS), satellites and HDOP empty (not known here), altitude = ellipsoidal
//    height and geoid separation 0 (no geoid model: h = alt + sep exactly).
//  * RMC: status A, speed over ground (knots) and course (deg from true north)
//    from the horizontal velocity, UTC date, mode indicator R/F/D/A as GGA's
//    quality says.
//  * GST: RMS of residuals empty; semi-major / semi-minor 1-sigma axes (m) and
//    orientation (deg from true north) of the horizontal error ellipse of
//    cov_p_m2; sigma lat / lon / alt = sqrt of the N / E / U variances.
// Time: UTC = GPST - (GPS - UTC leap seconds, io/gps_time.h), hhmmss.ss, the
// estimate time rounded to 10 ms. An estimate without a solution (no_solution,
// initializing) gives a GGA with quality 0 and empty position and an RMC with
// status V, and no GST. Each sentence ends "*HH\r\n" (XOR checksum).
#pragma once

#include <string>
#include <vector>

#include "rtfgo/status.h"
#include "rtfgo/types.h"

namespace rtfgo::io {

struct NmeaOptions {
  std::string talker = "GN";  // two letters: GN = combined GNSS, GP = GPS only
};

// The GGA, RMC and GST sentences of one estimate.
std::string nmeaSentences(const Estimate& e, const NmeaOptions& options = {});

// "$" + payload + "*HH\r\n".
std::string nmeaFrame(const std::string& payload);

// Every estimate in order; kIoError if the file cannot be written.
Status writeNmea(const std::string& path, const std::vector<Estimate>& estimates, const NmeaOptions& options = {});

}  // namespace rtfgo::io

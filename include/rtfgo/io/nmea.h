// NMEA log -> GNSS fixes (a receiver's own real-time solution).
//
// Sentences (io/nmea_sentence.h) are grouped into epochs by their UTC time of
// day: consecutive sentences with the same time form one epoch. Per epoch:
//  * Position: PUBX,00 lat/lon/altRef (ellipsoidal) when present with navStat
//    G3/D3, else GGA lat/lon with h = altitude + geoid separation (a GGA
//    without separation uses 0, with a warning).
//  * Quality (RTKLIB Q) from GGA fix quality: 4->1 fix, 5->2 float, 2->4
//    DGPS, 1->5 single; 0 (none), 6 (dead reckoning) and others -> epoch
//    skipped. Without GGA, from PUBX navStat: D3->4, G3->5. A PUBX navStat
//    other than G3/D3 (NF, DR, G2/D2 = 2D, RK, TT) skips the epoch.
//  * Sigmas: GST sd_lat/sd_lon/sd_alt (N, E, U); else PUBX hAcc/vAcc with
//    sd_n = sd_e = hAcc/sqrt(2) (hAcc taken as the horizontal radius), sd_u =
//    vAcc; else HDOP x (kHdopSigmaHorizontalM, kHdopSigmaVerticalM); else the
//    epoch is skipped (also if a sigma exceeds 1e5 m). Cross terms are 0.
//  * Velocity (has_velocity) from RMC speed/course (status A) or PUBX SOG/COG:
//    horizontal ENU with a nominal sigma kNmeaSpeedSigmaMps per axis (NMEA
//    carries no velocity accuracy); vertical = -PUBX vVel with sigma
//    kNmeaVerticalSpeedSigmaMps, else 0 with sigma kNmeaNoVerticalSigmaMps.
//    A speed above 1e4 m/s drops the velocity (warning).
//  * Time: date from RMC (ddmmyy) or ZDA of the epoch, carried to undated
//    epochs with midnight roll-over; GPST = UTC + leap_seconds. No date in the
//    whole file -> kParseError.
// Checksums are verified: a bad or missing checksum skips the line with a
// warning, as does a malformed GGA/RMC/GST/ZDA/PUBX,00. Other sentence types
// are ignored silently. Duplicate/backwards epoch times are skipped.
// ReadReport: lines = non-blank lines; accepted = fixes returned; skipped =
// rejected lines + skipped epochs (each with a warning).
#pragma once

#include <string>
#include <vector>

#include "rtfgo/io/read_report.h"
#include "rtfgo/status.h"
#include "rtfgo/types.h"

namespace rtfgo::io {

// HDOP fallback factors: sd = HDOP x factor (m). Fitted by the data pack on
// the UrbanNav M8T log (dataset.json gnss_m8t.pos sd_from_hdop_factors_m).
constexpr double kHdopSigmaHorizontalM = 3.423;
constexpr double kHdopSigmaVerticalM = 8.812;
constexpr double kNmeaSpeedSigmaMps = 0.3;
constexpr double kNmeaVerticalSpeedSigmaMps = 0.5;
constexpr double kNmeaNoVerticalSigmaMps = 100.0;

Result<std::vector<GnssFix>> readNmea(const std::string& path, ReadReport* report = nullptr, int leap_seconds = 18);

}  // namespace rtfgo::io

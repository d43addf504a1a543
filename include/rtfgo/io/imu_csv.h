// Reader for the dataset imu.csv:
//   t_gps_s,ax_mps2,ay_mps2,az_mps2,gx_radps,gy_radps,gz_radps
// t = GPS seconds since 1980-01-06; specific force m/s^2 and angular rate
// rad/s in the IMU sensor frame.
//
// Policy (nothing throws):
//  * The file cannot be opened                   -> kIoError.
//  * Empty file, or the first non-blank line is not a header naming all seven
//    columns (any order, extra columns ignored)  -> kParseError.
//  * Header present but no valid sample at all   -> kParseError.
//  * Per row (skipped, counted, "line N: reason" warning):
//      wrong cell count, malformed or non-finite number, t < 0 or beyond
//      kMaxAbsSeconds, |f| > 1e4 m/s^2 or |w| > 1e3 rad/s (implausible),
//      time equal to (duplicate) or before (backwards) the last accepted one.
//  * Blank lines and lines starting with '#' are ignored (not counted).
// Time is parsed from the decimal text straight to ns (no double rounding).
// ReadReport: lines = data rows after the header; accepted + skipped = lines.
#pragma once

#include <string>
#include <vector>

#include "rtfgo/io/read_report.h"
#include "rtfgo/status.h"
#include "rtfgo/types.h"

namespace rtfgo::io {

constexpr double kMaxAbsSpecificForceMps2 = 1.0e4;
constexpr double kMaxAbsAngularRateRadps = 1.0e3;

Result<std::vector<ImuSample>> readImuCsv(const std::string& path, ReadReport* report = nullptr);

}  // namespace rtfgo::io

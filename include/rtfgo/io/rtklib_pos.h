// Reader for RTKLIB solution files (.pos), lat/lon/height output:
//
//   % ... header comments ('%'); the column header names the time system
//   yyyy/mm/dd hh:mm:ss.sss  lat lon h Q ns sdn sde sdu sdne sdeu sdun age ratio
//       [vn ve vu sdvn sdve sdvu sdvne sdveu sdvun]
// or the same with "week tow" in place of the calendar stamp.
//
// Covariance: RTKLIB writes the signed square root of each cross term
// (sdne = sgn(c_ne)·sqrt|c_ne|, RTKLIB solution.c sqvar()); we rebuild the ENU
// covariance (E, N, U order) from them. Velocity -> has_velocity, v_enu_mps
// and cov_v_enu_m2ps2 built the same way.
//
// Times: GPST calendar -> GPS ns since 1980-01-06 by day counting (GPST has no
// leap seconds). If the column header says UTC (or JST = UTC+9 h), leap
// seconds from the IERS table are added (io/gps_time.h).
//
// Policy (nothing throws):
//  * cannot open -> kIoError; ECEF / ENU-baseline / deg-min-sec output (told by
//    the column header) -> kParseError "unsupported"; no valid fix -> kParseError.
//  * Row skipped with a "line N: reason" warning: too few columns, malformed
//    time or number, non-finite values, lat/lon out of range, |h| > 1e5 m,
//    Q not in 1..6 (0 = no solution), sdn/sde/sdu <= 0, any sd column
//    > 1e5 m, covariance not positive definite, duplicate or backwards time.
//  * Bad velocity part (malformed, sd <= 0, |v| or sd > 1e4 m/s, not PD,
//    incomplete columns): the
//    position is kept, has_velocity = false, with a warning.
// ReadReport: lines = non-comment, non-blank lines; accepted + skipped = lines.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "rtfgo/io/read_report.h"
#include "rtfgo/status.h"
#include "rtfgo/types.h"

namespace rtfgo::io {

Result<std::vector<GnssFix>> readRtklibPos(const std::string& path, ReadReport* report = nullptr);

// RTKLIB sd columns <-> ENU covariance (E, N, U order).
//   cov = [[sde², c_en, c_eu], [c_en, sdn², c_nu], [c_eu, c_nu, sdu²]],
//   c_xy = sgn(sdxy)·sdxy²   (inverse of RTKLIB's sqvar()).
Eigen::Matrix3d enuCovFromRtklibSd(double sdn, double sde, double sdu, double sdne, double sdeu, double sdun);
// Inverse: {sdn, sde, sdu, sdne, sdeu, sdun} from an ENU covariance
// (negative diagonal entries are clamped to 0).
Eigen::Matrix<double, 6, 1> rtklibSdFromEnuCov(const Eigen::Matrix3d& cov_enu);

}  // namespace rtfgo::io

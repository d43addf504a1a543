// Reader for the dataset truth.csv:
//   t_gps_s,lat_deg,lon_deg,h_m,roll_deg,pitch_deg,yaw_deg,vn_mps,ve_mps,vu_mps
// at the dataset's truth reference point; empty cells where unknown. Columns
// are found by header name: t/lat/lon/h are required, the attitude and
// velocity columns optional. Attitude angles are passed through unchanged
// (their convention is DatasetInfo::truth_attitude_convention).
//
// Policy as readImuCsv (rtfgo/io/imu_csv.h): no file -> kIoError; empty or no
// header -> kParseError; no valid row -> kParseError; per row, a malformed or
// empty t/lat/lon/h, out-of-range position, duplicate or backwards time ->
// row skipped with a warning. A malformed attitude/velocity cell, or only some
// of the three cells filled -> that part is dropped (has_* = false) with a
// warning; all three empty -> dropped silently.
// ReadReport: lines = data rows after the header; accepted + skipped = lines.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "rtfgo/io/read_report.h"
#include "rtfgo/status.h"
#include "rtfgo/time.h"

namespace rtfgo::io {

struct TruthSample {
  TimeNs t_ns = 0;
  double lat_deg = 0.0, lon_deg = 0.0, h_m = 0.0;  // WGS84, ellipsoidal height
  bool has_attitude = false;
  double roll_deg = 0.0, pitch_deg = 0.0, yaw_deg = 0.0;
  bool has_velocity = false;
  Eigen::Vector3d v_enu_mps = Eigen::Vector3d::Zero();  // E, N, U (file order is N, E, U)
};

Result<std::vector<TruthSample>> readTruthCsv(const std::string& path, ReadReport* report = nullptr);

}  // namespace rtfgo::io

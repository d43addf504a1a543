// Writers of estimates (include/rtfgo/types.h Estimate) to files.
//
// writeRtklibPos: RTKLIB .pos (lat/lon/height), readable by RTKLIB tools and
// by readRtklibPos():
//   * GPST calendar time "yyyy/mm/dd hh:mm:ss.sss" (3 decimals when every time
//     is a whole ms, else 6);
//   * Q = RTKLIB's solution class of the GNSS input the state rests on
//     (Estimate::gnss_quality: 1 fix, 2 float, 4 dgps, 5 single...): kFused and
//     kPropagating rows carry it (5 when unknown), kInitializing -> 5;
//     kNoSolution rows are skipped; ns = 0; age = latency.since_last_fix_s;
//     ratio = 0 (a header comment says propagated rows keep the input's class);
//   * sdn sde sdu sdne sdeu sdun from cov_p_m2 (world ENU axes, taken as the
//     local ENU at the point: the tilt between them is < 0.01 deg per km from
//     the origin), cross terms as signed square roots (RTKLIB sqvar());
//     vn ve vu and their sds from v_w / cov_v_m2ps2. Sigmas are floored at
//     0.1 mm (0.01 mm/s) and a non-positive-definite covariance is written
//     without cross terms, so every written row re-reads;
//   * `comment` lines are written first, each prefixed with "% ".
//   Rows are written in the given order: pass one kind (current / smoothed /
//   final) per file.
//
// writeEstimatesCsv: one row per estimate (all statuses), header:
//   t_gps_s,kind,status,state_id,lat_deg,lon_deg,h_m,p_e_m,p_n_m,p_u_m,
//   v_e_mps,v_n_mps,v_u_mps,roll_deg,pitch_deg,yaw_deg,
//   b_ax_mps2,b_ay_mps2,b_az_mps2,b_gx_radps,b_gy_radps,b_gz_radps,
//   sd_p_e_m,sd_p_n_m,sd_p_u_m,sd_v_e_mps,sd_v_n_mps,sd_v_u_mps,
//   sd_theta_x_rad,sd_theta_y_rad,sd_theta_z_rad,
//   meas_t_gps_s,solve_time_s,iterations,window_size,tau,lag_s,refined_epochs,
//   since_last_fix_s,fixes_rejected,integrity,hpl_m,vpl_m,gnss_quality
// status is fused / propagating / initializing / no_solution; gnss_quality the
// RTKLIB Q the .pos writer gives the row (0 for no_solution).
// t_gps_s / meas_t_gps_s exact to the ns. roll/pitch/yaw: Euler angles of
// R_w_b (IMU body -> world ENU) in the ZYX order, R_w_b = Rz(yaw) Ry(pitch)
// Rx(roll), right-handed about the ENU axes: yaw = angle of the body x axis
// from East, counter-clockwise (NOT a compass heading); pitch > 0 tips body x
// below the horizon; roll about body x. These are IMU-frame angles (the
// writer does not know R_v_b). sd_theta are the sqrt of the diagonal of
// cov_theta_rad2 (right perturbation, body axes).
// Both return kIoError if the file cannot be written.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "rtfgo/status.h"
#include "rtfgo/types.h"

namespace rtfgo::io {

Status writeRtklibPos(const std::string& path, const std::vector<Estimate>& estimates, const std::string& comment);

Status writeEstimatesCsv(const std::string& path, const std::vector<Estimate>& estimates);

// ZYX Euler angles (roll, pitch, yaw) in rad of R_w_b as documented above.
Eigen::Vector3d eulerZyxFromRotation(const Eigen::Matrix3d& R_w_b);

// RTKLIB Q written for an estimate (0 for kNoSolution = not written).
int rtklibQualityOf(const Estimate& e);

}  // namespace rtfgo::io

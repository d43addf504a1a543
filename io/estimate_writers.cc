#include "io/estimate_writers.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "io/csv_util.h"
#include "io/gps_time.h"
#include "rtfgo/io/rtklib_pos.h"

namespace rtfgo::io {

namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

struct FileCloser {
  void operator()(std::FILE* f) const {
    if (f != nullptr) std::fclose(f);
  }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

Status finish(File file, const std::string& path) {
  std::FILE* f = file.release();
  const bool ok = std::ferror(f) == 0;
  const bool closed = std::fclose(f) == 0;
  if (!ok || !closed) return Status(StatusCode::kIoError, "error writing '" + path + "'");
  return Status::Ok();
}

// Floors the diagonal and drops the cross terms of a non-PD covariance, so the
// written sds describe a valid covariance.
Eigen::Matrix<double, 6, 1> writableSd(const Eigen::Matrix3d& cov, double floor) {
  Eigen::Matrix3d c = 0.5 * (cov + cov.transpose());
  if (!c.allFinite()) c.setZero();
  Eigen::LLT<Eigen::Matrix3d> llt(c);
  if (llt.info() != Eigen::Success) c = c.diagonal().cwiseMax(0.0).asDiagonal();
  Eigen::Matrix<double, 6, 1> sd = rtklibSdFromEnuCov(c);
  for (int k = 0; k < 3; ++k) sd[k] = std::max(sd[k], floor);
  if (llt.info() != Eigen::Success) sd.tail<3>().setZero();
  return sd;
}

double sdOf(const Eigen::Matrix3d& c, int k) { return std::sqrt(std::max(0.0, c(k, k))); }

std::string real(double v, const char* fmt) {
  if (!std::isfinite(v)) return std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
  char buf[64];
  std::snprintf(buf, sizeof(buf), fmt, v);
  return buf;
}

}  // namespace

int rtklibQualityOf(const Estimate& e) {
  // RTKLIB's Q is the class of the solution (rtklib.h SOLQ_*): a fused state is as
  // good as the class of the fixes it rests on, not an RTK fix by itself.
  const bool known_class = e.gnss_quality >= 1 && e.gnss_quality <= 6;
  switch (e.status) {
    case EstimateStatus::kFused:
    case EstimateStatus::kPropagating: return known_class ? e.gnss_quality : 5;
    case EstimateStatus::kInitializing: return 5;
    case EstimateStatus::kNoSolution: return 0;
  }
  return 0;
}

Eigen::Vector3d eulerZyxFromRotation(const Eigen::Matrix3d& R) {
  // R = Rz(y) Ry(p) Rx(r): R(2,0) = -sin p, R(2,1) = cos p sin r, R(2,2) = cos p cos r,
  // R(1,0) = sin y cos p, R(0,0) = cos y cos p.
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  const double roll = std::atan2(R(2, 1), R(2, 2));
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  return Eigen::Vector3d(roll, pitch, yaw);
}

Status writeRtklibPos(const std::string& path, const std::vector<Estimate>& estimates, const std::string& comment) {
  File f(std::fopen(path.c_str(), "w"));
  if (!f) return Status(StatusCode::kIoError, "cannot write '" + path + "'");
  bool whole_ms = true;
  for (const Estimate& e : estimates) whole_ms = whole_ms && (e.t_ns % 1000000 == 0);
  const int decimals = whole_ms ? 3 : 6;

  std::size_t start = 0;
  while (!comment.empty() && start <= comment.size()) {
    const std::size_t nl = comment.find('\n', start);
    const std::string line = comment.substr(start, nl == std::string::npos ? std::string::npos : nl - start);
    std::fprintf(f.get(), "%% %s\n", line.c_str());
    if (nl == std::string::npos) break;
    start = nl + 1;
  }
  std::fprintf(f.get(),
               "%% rtfgo estimates: Q = the class of the GNSS input fused (1:fix,2:float,4:dgps,5:single; "
               "5 also while initializing); IMU-propagated rows keep the class of the last fused input with ratio 0 "
               "(no ambiguity ratio is computed here, so ratio is 0 on every row); ns=0; age=time since last fix; "
               "the CSV output has status (fused/propagating) per row\n");
  // The format has no integrity column (an extra column would break RTKLIB's own
  // readers), so the header says what the sd columns are and where integrity is.
  std::fprintf(f.get(),
               "%% sd*: the output covariance, which includes the consider term for the receiver's persistent error "
               "(output_consider_gnss_error); integrity (degraded flag, HPL = %.1f x horizontal semi-major sd, "
               "VPL = %.2f x sdu) is in the CSV (integrity,hpl_m,vpl_m), HTTP and DDS outputs\n",
               EstimateIntegrity::kH, EstimateIntegrity::kV);
  std::fprintf(f.get(), "%% (lat/lon/height=WGS84/ellipsoidal,Q=1:fix,2:float,3:sbas,4:dgps,5:single,6:ppp,ns=# of satellites)\n");
  std::fprintf(f.get(),
               "%%  %-*s  latitude(deg) longitude(deg)  height(m)   Q  ns   sdn(m)   sde(m)   sdu(m)  sdne(m)  "
               "sdeu(m)  sdun(m) age(s)  ratio    vn(m/s)    ve(m/s)    vu(m/s)      sdvn     sdve     sdvu    "
               "sdvne    sdveu    sdvun\n",
               decimals == 3 ? 20 : 23, "GPST");
  for (const Estimate& e : estimates) {
    const int q = rtklibQualityOf(e);
    if (q == 0) continue;
    const Eigen::Matrix<double, 6, 1> sp = writableSd(e.cov_p_m2, 1e-4);
    const Eigen::Matrix<double, 6, 1> sv = writableSd(e.cov_v_m2ps2, 1e-5);
    std::fprintf(f.get(),
                 "%s %14.9f %14.9f %10.4f %3d %3d %8.4f %8.4f %8.4f %8.4f %8.4f %8.4f %6.2f %6.1f "
                 "%10.5f %10.5f %10.5f %9.5f %8.5f %8.5f %8.5f %8.5f %8.5f\n",
                 formatGpstCalendar(e.t_ns, decimals).c_str(), e.lat_deg, e.lon_deg, e.h_m, q, 0, sp[0], sp[1], sp[2],
                 sp[3], sp[4], sp[5], std::clamp(e.latency.since_last_fix_s, 0.0, 9999.0), 0.0, e.v_w.y(), e.v_w.x(),
                 e.v_w.z(), sv[0], sv[1], sv[2], sv[3], sv[4], sv[5]);
  }
  return finish(std::move(f), path);
}

Status writeEstimatesCsv(const std::string& path, const std::vector<Estimate>& estimates) {
  File f(std::fopen(path.c_str(), "w"));
  if (!f) return Status(StatusCode::kIoError, "cannot write '" + path + "'");
  std::fputs(
      "t_gps_s,kind,status,state_id,lat_deg,lon_deg,h_m,p_e_m,p_n_m,p_u_m,v_e_mps,v_n_mps,v_u_mps,"
      "roll_deg,pitch_deg,yaw_deg,b_ax_mps2,b_ay_mps2,b_az_mps2,b_gx_radps,b_gy_radps,b_gz_radps,"
      "sd_p_e_m,sd_p_n_m,sd_p_u_m,sd_v_e_mps,sd_v_n_mps,sd_v_u_mps,sd_theta_x_rad,sd_theta_y_rad,sd_theta_z_rad,"
      "meas_t_gps_s,solve_time_s,iterations,window_size,tau,lag_s,refined_epochs,since_last_fix_s,fixes_rejected,"
      "integrity,hpl_m,vpl_m,gnss_quality\n",
      f.get());
  for (const Estimate& e : estimates) {
    const Eigen::Vector3d rpy = eulerZyxFromRotation(e.q_w_b.normalized().toRotationMatrix()) * kRadToDeg;
    std::string row = formatNsAsSeconds(e.t_ns) + "," + toString(e.kind) + "," + toString(e.status) + "," +
                      std::to_string(e.state_id) + "," + real(e.lat_deg, "%.9f") + "," + real(e.lon_deg, "%.9f") +
                      "," + real(e.h_m, "%.4f");
    for (int k = 0; k < 3; ++k) row += "," + real(e.p_w_b[k], "%.4f");
    for (int k = 0; k < 3; ++k) row += "," + real(e.v_w[k], "%.4f");
    for (int k = 0; k < 3; ++k) row += "," + real(rpy[k], "%.5f");
    for (int k = 0; k < 3; ++k) row += "," + real(e.b_a[k], "%.7g");
    for (int k = 0; k < 3; ++k) row += "," + real(e.b_g[k], "%.7g");
    for (int k = 0; k < 3; ++k) row += "," + real(sdOf(e.cov_p_m2, k), "%.5g");
    for (int k = 0; k < 3; ++k) row += "," + real(sdOf(e.cov_v_m2ps2, k), "%.5g");
    for (int k = 0; k < 3; ++k) row += "," + real(sdOf(e.cov_theta_rad2, k), "%.5g");
    const EstimateLatency& l = e.latency;
    row += "," + formatNsAsSeconds(l.measurement_t_ns) + "," + real(l.solve_time_s, "%.6g") + "," +
           std::to_string(l.iterations) + "," + std::to_string(l.window_size) + "," + std::to_string(l.tau) + "," +
           real(l.lag_s, "%.6g") + "," + std::to_string(l.refined_epochs) + "," + real(l.since_last_fix_s, "%.4f") +
           "," + std::to_string(l.fixes_rejected) + "," + (e.integrity.degraded ? "degraded" : "nominal") + "," +
           real(e.integrity.protection_h_m, "%.4g") + "," + real(e.integrity.protection_v_m, "%.4g") + "," +
           std::to_string(rtklibQualityOf(e)) + "\n";
    std::fputs(row.c_str(), f.get());
  }
  return finish(std::move(f), path);
}

}  // namespace rtfgo::io

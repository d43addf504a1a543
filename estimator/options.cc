// EstimatorOptions::validate() and toString() (plain text; JSON lives in
// rtfgo::io, io/config_json.cc). Both walk the fields through one visitor,
// in header order, so a field cannot be printed but left unchecked.
#include "rtfgo/options.h"

#include <Eigen/LU>
#include <charconv>
#include <cmath>
#include <string>
#include <vector>

namespace rtfgo {

namespace {

enum class Rule {
  kPositive,       // finite, > 0
  kNonNegative,    // finite, >= 0
  kFinite,         // any finite value
  kPositiveOrInf,  // > 0, +inf allowed
  kAtLeastOne,     // finite, >= 1 (a variance factor that never shrinks)
  kWithinOne,      // finite, |x| <= 1
  kDuration,       // finite, 0 <= x <= kMaxDurationS (a span added to int64 ns times)
};

constexpr double kMaxLeverArmM = 100.0;        // |lever arm| above this is a unit error
constexpr double kMaxDurationS = 1.0e6;        // s (~11 days); far below the int64-ns range
constexpr double kRotationTolerance = 1.0e-4;  // max |R^T R - I| entry

std::string num(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  const auto [ptr, ec] = std::to_chars(buf, buf + sizeof(buf), v);  // shortest round-trip
  return ec == std::errc() ? std::string(buf, ptr) : std::string("?");
}

std::string vec(const Eigen::Vector3d& v) { return "[" + num(v.x()) + ", " + num(v.y()) + ", " + num(v.z()) + "]"; }

const char* lossName(RobustLoss l) {
  switch (l) {
    case RobustLoss::kNone: return "none";
    case RobustLoss::kHuber: return "huber";
    case RobustLoss::kCauchy: return "cauchy";
  }
  return "invalid";
}

template <class V>
void visitFields(const EstimatorOptions& o, V& v) {
  // --- sensors / extrinsics ---
  v.real("imu.gyro_white_radps_sqrthz", o.imu.gyro_white_radps_sqrthz, "rad/s/sqrt(Hz)", Rule::kPositive);
  v.real("imu.accel_white_mps2_sqrthz", o.imu.accel_white_mps2_sqrthz, "m/s^2/sqrt(Hz)", Rule::kPositive);
  v.real("imu.gyro_bias_rw_radps2_sqrthz", o.imu.gyro_bias_rw_radps2_sqrthz, "rad/s^2/sqrt(Hz)", Rule::kPositive);
  v.real("imu.accel_bias_rw_mps3_sqrthz", o.imu.accel_bias_rw_mps3_sqrthz, "m/s^3/sqrt(Hz)", Rule::kPositive);
  v.real("imu.gyro_bias_prior_radps", o.imu.gyro_bias_prior_radps, "rad/s", Rule::kPositive);
  v.real("imu.accel_bias_prior_mps2", o.imu.accel_bias_prior_mps2, "m/s^2", Rule::kPositive);
  v.real("imu.bias_tau_s", o.imu.bias_tau_s, "s, 0 = random walk", Rule::kDuration);
  v.lever("l_b_ant_m", o.l_b_ant_m);
  v.lever("l_b_out_m", o.l_b_out_m);
  v.rotation("R_v_b", o.R_v_b);
  v.flag("earth_rotation", o.earth_rotation);
  v.flag("estimate_lever_arm", o.estimate_lever_arm);
  v.real("lever_arm_sigma_m", o.lever_arm_sigma_m, "m", Rule::kPositive);
  v.real("time_offset_s", o.time_offset_s, "s, IMU stamp - GNSS time", Rule::kWithinOne);
  v.flag("estimate_time_offset", o.estimate_time_offset);
  v.real("time_offset_sigma_s", o.time_offset_sigma_s, "s", Rule::kPositive);
  v.real("time_offset_rw_s_sqrts", o.time_offset_rw_s_sqrts, "s/sqrt(s), 0 = constant", Rule::kNonNegative);
  // --- GNSS position factor ---
  v.real("gnss_cov_scale", o.gnss_cov_scale, "1", Rule::kPositive);
  v.real("gnss_min_sigma_m", o.gnss_min_sigma_m, "m", Rule::kNonNegative);
  v.loss("gnss_loss", o.gnss_loss);
  v.real("gnss_loss_scale", o.gnss_loss_scale, "sigma", Rule::kPositive);
  v.real("batch_refine_cauchy_scale", o.batch_refine_cauchy_scale, "sigma (<= 0: off)", Rule::kFinite);
  v.real("batch_refine_min_scale_m", o.batch_refine_min_scale_m, "m", Rule::kNonNegative);
  v.real("robust_window_s", o.robust_window_s, "s (0: off)", Rule::kDuration);
  v.real("robust_window_trigger", o.robust_window_trigger, "1", Rule::kPositive);
  v.real("robust_window_hold_s", o.robust_window_hold_s, "s", Rule::kDuration);
  v.real("robust_window_min_scale_m", o.robust_window_min_scale_m, "m", Rule::kNonNegative);
  v.real("gnss_chi2_gate", o.gnss_chi2_gate, "1 (<= 0: off)", Rule::kFinite);
  v.integer("gnss_gate_max_consecutive", o.gnss_gate_max_consecutive, "fixes", 0);
  v.real("gnss_step_gate", o.gnss_step_gate, "1 (<= 0: off)", Rule::kFinite);
  v.real("gnss_reanchor_step_gate", o.gnss_reanchor_step_gate, "1 (<= 0: off)", Rule::kFinite);
  v.real("gnss_step_sigma_h_m", o.gnss_step_sigma_h_m, "m/sqrt(s)", Rule::kPositive);
  v.real("gnss_step_sigma_u_m", o.gnss_step_sigma_u_m, "m/sqrt(s)", Rule::kPositive);
  v.real("gnss_noise_scale_time_s", o.gnss_noise_scale_time_s, "s (<= 0: off)", Rule::kFinite);
  v.real("gnss_noise_scale_max", o.gnss_noise_scale_max, "1", Rule::kAtLeastOne);
  v.flag("gnss_noise_scale_correlation", o.gnss_noise_scale_correlation);
  v.flag("gnss_velocity", o.gnss_velocity);
  v.real("gnss_velocity_cov_scale", o.gnss_velocity_cov_scale, "1", Rule::kPositive);
  // --- motion constraints ---
  v.flag("zupt", o.zupt);
  v.real("zupt_sigma_mps", o.zupt_sigma_mps, "m/s", Rule::kPositive);
  v.real("stationary_gyro_radps", o.stationary_gyro_radps, "rad/s", Rule::kPositive);
  v.real("stationary_accel_mps2", o.stationary_accel_mps2, "m/s^2", Rule::kPositive);
  v.flag("nhc", o.nhc);
  v.real("nhc_sigma_mps", o.nhc_sigma_mps, "m/s", Rule::kPositive);
  v.flag("nhc_mount_calibration", o.nhc_mount_calibration);
  v.real("nhc_mount_time_constant_s", o.nhc_mount_time_constant_s, "s", Rule::kPositive);
  v.lever("l_b_nhc_m", o.l_b_nhc_m);
  v.flag("nhc_point_calibration", o.nhc_point_calibration);
  // --- smoother ---
  v.real("lag_s", o.lag_s, "s (inf = batch)", Rule::kPositiveOrInf);
  v.integer("smoothing_latency", o.smoothing_latency, "GNSS epochs", 0);
  v.real("max_node_interval_s", o.max_node_interval_s, "s", Rule::kPositive);
  v.integer("max_iterations", o.max_iterations, "iterations", 1);
  v.flag("chain_solver", o.chain_solver);
  v.real("solver_function_tolerance", o.solver_function_tolerance, "1", Rule::kPositive);
  v.real("max_solve_time_s", o.max_solve_time_s, "s", Rule::kPositive);
  v.real("reintegrate_bias_threshold", o.reintegrate_bias_threshold, "rad/s | m/s^2", Rule::kNonNegative);
  // --- outputs ---
  v.real("max_propagation_s", o.max_propagation_s, "s", Rule::kPositive);
  v.real("max_imu_gap_s", o.max_imu_gap_s, "s", Rule::kPositive);
  // --- cold start ---
  v.real("init_min_speed_mps", o.init_min_speed_mps, "m/s", Rule::kNonNegative);
  v.integer("init_min_fixes", o.init_min_fixes, "fixes", 2);
  v.real("init_yaw_sigma_rad", o.init_yaw_sigma_rad, "rad", Rule::kPositive);
  v.real("init_static_s", o.init_static_s, "s", Rule::kNonNegative);
  // --- health ---
  v.real("nis_reset_threshold", o.nis_reset_threshold, "1 (inf = never)", Rule::kPositiveOrInf);
  v.integer("nis_reset_epochs", o.nis_reset_epochs, "epochs", 1);
  v.real("reanchor_outage_s", o.reanchor_outage_s, "s", Rule::kPositive);
  v.flag("output_consider_gnss_error", o.output_consider_gnss_error);
  v.real("gnss_consensus_window_s", o.gnss_consensus_window_s, "s (0: off)", Rule::kDuration);
  v.integer("gnss_consensus_min_fixes", o.gnss_consensus_min_fixes, "fixes", 2);
  v.real("gnss_consensus_min_span_s", o.gnss_consensus_min_span_s, "s", Rule::kDuration);
}

// Collects one message per out-of-range field.
struct Validator {
  std::vector<std::string> errors;
  void fail(const char* name, const std::string& what) { errors.push_back(std::string(name) + " " + what); }

  void real(const char* name, double x, const char*, Rule rule) {
    switch (rule) {
      case Rule::kPositive:
        if (!(std::isfinite(x) && x > 0.0)) fail(name, "must be finite and > 0 (got " + num(x) + ")");
        break;
      case Rule::kNonNegative:
        if (!(std::isfinite(x) && x >= 0.0)) fail(name, "must be finite and >= 0 (got " + num(x) + ")");
        break;
      case Rule::kFinite:
        if (!std::isfinite(x)) fail(name, "must be finite (got " + num(x) + ")");
        break;
      case Rule::kPositiveOrInf:
        if (!(x > 0.0)) fail(name, "must be > 0 or inf (got " + num(x) + ")");
        break;
      case Rule::kAtLeastOne:
        if (!(std::isfinite(x) && x >= 1.0)) fail(name, "must be finite and >= 1 (got " + num(x) + ")");
        break;
      case Rule::kWithinOne:
        if (!(std::isfinite(x) && std::abs(x) <= 1.0)) fail(name, "must be finite with |x| <= 1 (got " + num(x) + ")");
        break;
      case Rule::kDuration:
        if (!(std::isfinite(x) && x >= 0.0 && x <= kMaxDurationS)) {
          fail(name, "must be in [0, " + num(kMaxDurationS) + "] s (got " + num(x) + ")");
        }
        break;
    }
  }
  void integer(const char* name, int x, const char*, int min) {
    if (x < min) fail(name, "must be >= " + std::to_string(min) + " (got " + std::to_string(x) + ")");
  }
  void flag(const char*, bool) {}
  void lever(const char* name, const Eigen::Vector3d& l) {
    if (!l.allFinite() || l.norm() > kMaxLeverArmM) {
      fail(name, "must be finite with norm <= " + num(kMaxLeverArmM) + " m (got " + vec(l) + ")");
    }
  }
  void rotation(const char* name, const Eigen::Matrix3d& R) {
    if (!R.allFinite()) {
      fail(name, "must be finite");
      return;
    }
    const double err = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    const double det = R.determinant();
    if (err > kRotationTolerance || det <= 0.0) {
      fail(name, "is not a rotation (max |R^T R - I| = " + num(err) + ", det = " + num(det) + ")");
    }
  }
  void loss(const char* name, RobustLoss l) {
    if (l != RobustLoss::kNone && l != RobustLoss::kHuber && l != RobustLoss::kCauchy) {
      fail(name, "is not none/huber/cauchy");
    }
  }
};

// Writes "name = value  [unit]" lines.
struct Printer {
  std::string out;
  void line(const char* name, const std::string& value, const char* unit) {
    out += "  ";
    out += name;
    out += " = ";
    out += value;
    if (unit != nullptr && unit[0] != '\0') {
      out += "  [";
      out += unit;
      out += "]";
    }
    out += "\n";
  }
  void real(const char* name, double x, const char* unit, Rule) { line(name, num(x), unit); }
  void integer(const char* name, int x, const char* unit, int) { line(name, std::to_string(x), unit); }
  void flag(const char* name, bool b) { line(name, b ? "true" : "false", ""); }
  void lever(const char* name, const Eigen::Vector3d& l) { line(name, vec(l), "m, body frame"); }
  void rotation(const char* name, const Eigen::Matrix3d& R) {
    line(name, "[" + vec(R.row(0).transpose()) + ", " + vec(R.row(1).transpose()) + ", " + vec(R.row(2).transpose()) + "]",
         "rows; body -> vehicle FRD");
  }
  void loss(const char* name, RobustLoss l) { line(name, lossName(l), ""); }
};

}  // namespace

Status EstimatorOptions::validate() const {
  Validator v;
  visitFields(*this, v);
  if (v.errors.empty()) return Status::Ok();
  std::string msg = "invalid EstimatorOptions: ";
  for (std::size_t i = 0; i < v.errors.size(); ++i) {
    if (i > 0) msg += "; ";
    msg += v.errors[i];
  }
  return Status(StatusCode::kInvalidArgument, msg);
}

std::string EstimatorOptions::toString() const {
  Printer p;
  p.out = "EstimatorOptions:\n";
  visitFields(*this, p);
  return p.out;
}

}  // namespace rtfgo

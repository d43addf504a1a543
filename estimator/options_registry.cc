// The table of EstimatorOptions' fields (include/rtfgo/options_registry.h).
// One row per field, in header order; the row is the field's whole contract
// (key, range, unit, meaning), so adding a field is one line here.
#include "rtfgo/options_registry.h"

namespace rtfgo {

namespace {

using O = EstimatorOptions;
using R = OptionRule;

OptionField real(const char* key, double O::*m, R rule, const char* unit, const char* what) {
  return {key, OptionKind::kReal, rule, 0, unit, what, m, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr};
}
OptionField imuReal(const char* key, double ImuNoise::*m, R rule, const char* unit, const char* what) {
  return {key, OptionKind::kReal, rule, 0, unit, what, nullptr, m, nullptr, nullptr, nullptr, nullptr, nullptr};
}
OptionField imuReal(const char* key, double ImuNoise::*m, const char* unit, const char* what) {
  // An IMU noise density or prior is a sigma: > 0.
  return imuReal(key, m, R::kPositive, unit, what);
}
OptionField integer(const char* key, int O::*m, int min, const char* unit, const char* what) {
  return {key, OptionKind::kInt, R::kIntAtLeast, min,     unit,   what, nullptr, nullptr,
          m,   nullptr,          nullptr,        nullptr, nullptr};
}
OptionField flag(const char* key, bool O::*m, const char* what) {
  return {key, OptionKind::kBool, R::kAnyBool, 0, "", what, nullptr, nullptr, nullptr, m, nullptr, nullptr, nullptr};
}
OptionField loss(const char* key, RobustLoss O::*m, const char* what) {
  return {key, OptionKind::kLoss, R::kLossName, 0, "", what, nullptr, nullptr, nullptr, nullptr, m, nullptr, nullptr};
}
OptionField lever(const char* key, Eigen::Vector3d O::*m, const char* what) {
  return {key,     OptionKind::kVec3, R::kLeverArm, 0, "m, body frame", what, nullptr, nullptr,
          nullptr, nullptr,           nullptr,      m, nullptr};
}
OptionField rotation(const char* key, Eigen::Matrix3d O::*m, const char* what) {
  return {key,     OptionKind::kMat3, R::kRotation, 0, "rows; body -> vehicle FRD", what, nullptr, nullptr, nullptr,
          nullptr, nullptr,           nullptr,      m};
}

std::vector<OptionField> makeFields() {
  return {
      // --- sensors / extrinsics ---
      imuReal("imu.gyro_white_radps_sqrthz", &ImuNoise::gyro_white_radps_sqrthz, "rad/s/sqrt(Hz)",
              "gyro white noise density"),
      imuReal("imu.accel_white_mps2_sqrthz", &ImuNoise::accel_white_mps2_sqrthz, "m/s^2/sqrt(Hz)",
              "accel white noise density"),
      imuReal("imu.gyro_bias_rw_radps2_sqrthz", &ImuNoise::gyro_bias_rw_radps2_sqrthz, "rad/s^2/sqrt(Hz)",
              "gyro bias random walk"),
      imuReal("imu.accel_bias_rw_mps3_sqrthz", &ImuNoise::accel_bias_rw_mps3_sqrthz, "m/s^3/sqrt(Hz)",
              "accel bias random walk"),
      imuReal("imu.gyro_bias_prior_radps", &ImuNoise::gyro_bias_prior_radps, "rad/s", "turn-on gyro bias sigma"),
      imuReal("imu.accel_bias_prior_mps2", &ImuNoise::accel_bias_prior_mps2, "m/s^2", "turn-on accel bias sigma"),
      imuReal("imu.bias_tau_s", &ImuNoise::bias_tau_s, R::kDuration, "s, 0 = random walk",
              "Gauss-Markov correlation time of both biases"),
      lever("l_b_ant_m", &O::l_b_ant_m, "antenna lever arm"),
      lever("l_b_out_m", &O::l_b_out_m, "lever arm of the output reference point (0 = the IMU)"),
      rotation("R_v_b", &O::R_v_b, "body -> vehicle FRD rotation"),
      flag("earth_rotation", &O::earth_rotation, "compensate Earth rotation in preintegration"),
      flag("estimate_lever_arm", &O::estimate_lever_arm,
           "estimate l_b_ant_m online (prior l_b_ant_m +- lever_arm_sigma_m)"),
      real("lever_arm_sigma_m", &O::lever_arm_sigma_m, R::kPositive, "m",
           "per-axis prior sigma of the estimated lever arm"),
      real("time_offset_s", &O::time_offset_s, R::kWithinOne, "s, IMU stamp - GNSS time",
           "IMU-to-GNSS time offset t_d"),
      flag("estimate_time_offset", &O::estimate_time_offset,
           "estimate t_d online (prior time_offset_s +- time_offset_sigma_s)"),
      real("time_offset_sigma_s", &O::time_offset_sigma_s, R::kPositive, "s",
           "prior sigma of the estimated time offset"),
      real("time_offset_rw_s_sqrts", &O::time_offset_rw_s_sqrts, R::kNonNegative, "s/sqrt(s), 0 = constant",
           "random walk of the estimated time offset"),
      // --- GNSS position factor ---
      real("gnss_cov_scale", &O::gnss_cov_scale, R::kPositive, "1", "receiver covariance multiplier"),
      real("gnss_min_sigma_m", &O::gnss_min_sigma_m, R::kNonNegative, "m", "floor on each axis sigma of a fix"),
      loss("gnss_loss", &O::gnss_loss, "robust loss of the GNSS position factor"),
      real("gnss_loss_scale", &O::gnss_loss_scale, R::kPositive, "sigma", "robust loss scale on the whitened residual"),
      real("batch_refine_cauchy_scale", &O::batch_refine_cauchy_scale, R::kFinite, "sigma (<= 0: off)",
           "batch: final re-solve with a Cauchy loss of this scale"),
      real("batch_refine_min_scale_m", &O::batch_refine_min_scale_m, R::kNonNegative, "m",
           "floor of that scale per fix over the fix's sigma"),
      real("robust_window_s", &O::robust_window_s, R::kDuration, "s (0: off)",
           "fixed lag: span kept and re-solved with a Cauchy loss while fixes are disputed"),
      real("robust_window_trigger", &O::robust_window_trigger, R::kPositive, "1",
           "whitened squared residual that disputes a fix (chi^2(3))"),
      real("robust_window_hold_s", &O::robust_window_hold_s, R::kDuration, "s",
           "time the long window stays after its last disputed fix"),
      real("robust_window_min_scale_m", &O::robust_window_min_scale_m, R::kNonNegative, "m",
           "floor of its Cauchy scale per fix over the fix's sigma"),
      real("gnss_chi2_gate", &O::gnss_chi2_gate, R::kFinite, "1 (<= 0: off)",
           "chi^2(3) gate of a fix vs the prediction"),
      integer("gnss_gate_max_consecutive", &O::gnss_gate_max_consecutive, 0, "fixes",
              "step-consistent rejections in a row before a re-anchor"),
      real("gnss_step_gate", &O::gnss_step_gate, R::kFinite, "1 (<= 0: off)",
           "chi^2(3) gate of the fix-to-fix step vs the predicted step"),
      real("gnss_reanchor_step_gate", &O::gnss_reanchor_step_gate, R::kFinite, "1 (<= 0: off)",
           "with the step gate off: chi^2(3) step test a re-anchor needs"),
      real("gnss_step_sigma_h_m", &O::gnss_step_sigma_h_m, R::kPositive, "m/sqrt(s)",
           "horizontal drift rate of the receiver error allowed by the step test"),
      real("gnss_step_sigma_u_m", &O::gnss_step_sigma_u_m, R::kPositive, "m/sqrt(s)",
           "vertical drift rate of the receiver error allowed by the step test"),
      real("gnss_noise_scale_time_s", &O::gnss_noise_scale_time_s, R::kFinite, "s (<= 0: off)",
           "time constant of the online receiver-covariance scale"),
      real("gnss_noise_scale_max", &O::gnss_noise_scale_max, R::kAtLeastOne, "1",
           "cap on that scale (a variance factor)"),
      flag("gnss_noise_scale_correlation", &O::gnss_noise_scale_correlation,
           "inflate the excess variance for the receiver's time correlation"),
      flag("gnss_velocity", &O::gnss_velocity, "use receiver velocity when present"),
      real("gnss_velocity_cov_scale", &O::gnss_velocity_cov_scale, R::kPositive, "1",
           "receiver velocity covariance multiplier"),
      // --- motion constraints ---
      flag("zupt", &O::zupt, "zero-velocity update when stationary"),
      real("zupt_sigma_mps", &O::zupt_sigma_mps, R::kPositive, "m/s", "ZUPT velocity sigma"),
      real("stationary_gyro_radps", &O::stationary_gyro_radps, R::kPositive, "rad/s",
           "stationary detector: gyro norm threshold"),
      real("stationary_accel_mps2", &O::stationary_accel_mps2, R::kPositive, "m/s^2",
           "stationary detector: |f|-g std threshold"),
      flag("nhc", &O::nhc, "non-holonomic constraint (cars)"),
      real("nhc_sigma_mps", &O::nhc_sigma_mps, R::kPositive, "m/s", "lateral/vertical vehicle velocity sigma"),
      flag("nhc_mount_calibration", &O::nhc_mount_calibration,
           "refine R_v_b's pitch/yaw online from the GNSS velocity direction"),
      real("nhc_mount_time_constant_s", &O::nhc_mount_time_constant_s, R::kPositive, "s",
           "low-pass time constant of that refinement"),
      lever("l_b_nhc_m", &O::l_b_nhc_m, "IMU -> non-holonomic point (rear axle) (0 = the IMU)"),
      flag("nhc_point_calibration", &O::nhc_point_calibration,
           "refine the forward offset of that point online from turns"),
      // --- smoother ---
      real("lag_s", &O::lag_s, R::kPositiveOrInf, "s (inf = batch)", "marginalization lag"),
      integer("smoothing_latency", &O::smoothing_latency, 0, "GNSS epochs",
              "tau: epochs folded in before a state is reported"),
      real("max_node_interval_s", &O::max_node_interval_s, R::kPositive, "s",
           "insert intermediate nodes in outages longer than this"),
      integer("max_iterations", &O::max_iterations, 1, "iterations", "solver iterations per update"),
      flag("chain_solver", &O::chain_solver,
           "block-tridiagonal Levenberg-Marquardt on the window (false: ceres::Solve)"),
      real("solver_function_tolerance", &O::solver_function_tolerance, R::kPositive, "1",
           "relative cost change to stop"),
      real("max_solve_time_s", &O::max_solve_time_s, R::kPositive, "s", "wall-time cap per solve"),
      real("reintegrate_bias_threshold", &O::reintegrate_bias_threshold, R::kNonNegative, "rad/s | m/s^2",
           "re-preintegrate when the bias change exceeds this"),
      // --- outputs ---
      real("max_propagation_s", &O::max_propagation_s, R::kPositive, "s",
           "current estimate valid until this long after the last fix"),
      real("max_imu_gap_s", &O::max_imu_gap_s, R::kPositive, "s", "IMU gaps longer than this break propagation"),
      // --- cold start ---
      real("init_min_speed_mps", &O::init_min_speed_mps, R::kNonNegative, "m/s",
           "speed between fixes needed to take yaw from motion"),
      integer("init_min_fixes", &O::init_min_fixes, 2, "fixes", "fixes needed before yaw is taken"),
      real("init_yaw_sigma_rad", &O::init_yaw_sigma_rad, R::kPositive, "rad", "yaw prior sigma after motion init"),
      real("init_static_s", &O::init_static_s, R::kNonNegative, "s", "IMU averaging window for roll/pitch"),
      // --- health ---
      real("nis_reset_threshold", &O::nis_reset_threshold, R::kPositiveOrInf, "1 (inf = never)",
           "mean NIS over the window above this resets"),
      integer("nis_reset_epochs", &O::nis_reset_epochs, 1, "epochs", "... sustained this many epochs"),
      real("reanchor_outage_s", &O::reanchor_outage_s, R::kPositive, "s",
           "GNSS silent this long: a fix the prediction does not explain starts cold"),
      flag("output_consider_gnss_error", &O::output_consider_gnss_error,
           "output position covariance += the newest fix's"),
      real("gnss_consensus_window_s", &O::gnss_consensus_window_s, R::kDuration, "s (0: off)",
           "fixes kept for the consensus re-anchor"),
      integer("gnss_consensus_min_fixes", &O::gnss_consensus_min_fixes, 2, "fixes",
              "fixes agreeing with each other a consensus needs"),
      real("gnss_consensus_min_span_s", &O::gnss_consensus_min_span_s, R::kDuration, "s",
           "time those fixes must span (<= gnss_consensus_window_s)"),
  };
}

}  // namespace

const std::vector<OptionField>& estimatorOptionFields() {
  static const std::vector<OptionField> kFields = makeFields();
  return kFields;
}

const OptionField* findOptionField(const std::string& key) {
  for (const OptionField& f : estimatorOptionFields()) {
    if (key == f.key) return &f;
  }
  return nullptr;
}

const char* robustLossName(RobustLoss loss) {
  switch (loss) {
    case RobustLoss::kNone: return "none";
    case RobustLoss::kHuber: return "huber";
    case RobustLoss::kCauchy: return "cauchy";
  }
  return "invalid";
}

bool parseRobustLoss(const std::string& name, RobustLoss* out) {
  for (RobustLoss l : {RobustLoss::kNone, RobustLoss::kHuber, RobustLoss::kCauchy}) {
    if (name == robustLossName(l)) {
      *out = l;
      return true;
    }
  }
  return false;
}

}  // namespace rtfgo

// Options of the estimator: in-class defaults, units on every field, one
// validate(). Parsed from config/estimator.json in one place (rtfgo::io,
// config_json.cc) and printed at start-up with toString(). Reading, writing,
// printing and validate() all walk one table of the fields (key, unit, range):
// rtfgo/options_registry.h.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <string>

#include "rtfgo/status.h"

namespace rtfgo {

// Continuous-time IMU noise densities (SI).
struct ImuNoise {
  double gyro_white_radps_sqrthz = 3.0e-3;     // gyro white noise, rad/s/sqrt(Hz)
  double accel_white_mps2_sqrthz = 3.0e-2;     // accel white noise, m/s^2/sqrt(Hz)
  double gyro_bias_rw_radps2_sqrthz = 1.0e-5;  // gyro bias random walk, rad/s^2/sqrt(Hz)
  double accel_bias_rw_mps3_sqrthz = 1.0e-4;   // accel bias random walk, m/s^3/sqrt(Hz)
  double gyro_bias_prior_radps = 3.5e-3;       // turn-on gyro bias sigma, rad/s
  double accel_bias_prior_mps2 = 0.05;         // turn-on accel bias sigma, m/s^2
  // Gauss-Markov correlation time of both biases (the *_bias_rw densities drive it), s; 0 = random walk
  double bias_tau_s = 0.0;
};

enum class RobustLoss { kNone, kHuber, kCauchy };

struct EstimatorOptions {
  // --- sensors / extrinsics (dataset facts) ---
  ImuNoise imu;
  Eigen::Vector3d l_b_ant_m = Eigen::Vector3d::Zero();     // antenna lever arm, body frame, m
  Eigen::Vector3d l_b_out_m = Eigen::Vector3d::Zero();     // output reference point lever arm, body frame, m (0 = IMU)
  Eigen::Matrix3d R_v_b = Eigen::Matrix3d::Identity();      // body -> vehicle FRD rotation
  bool earth_rotation = false;  // Earth-fixed physics: Earth rate, Coriolis, normal gravity (estimator/earth_model.h)
  bool estimate_lever_arm = false;        // estimate l_b_ant_m online (one block; prior l_b_ant_m +- lever_arm_sigma_m)
  double lever_arm_sigma_m = 0.5;         // per-axis prior sigma of the estimated lever arm, m
  double time_offset_s = 0.0;             // IMU-to-GNSS time offset t_d: IMU stamp minus GNSS time of the same instant, s (|t_d| <= 1)
  bool estimate_time_offset = true;       // estimate t_d online (one block; prior time_offset_s +- time_offset_sigma_s)
  double time_offset_sigma_s = 0.1;       // prior sigma of the estimated time offset, s
  double time_offset_rw_s_sqrts = 0.1;    // random walk of the estimated time offset (fixed-lag forgetting), s/sqrt(s); 0 = constant

  // --- GNSS position factor ---
  double gnss_cov_scale = 2.0;            // receiver covariance multiplier (paper: x2), 1
  double gnss_min_sigma_m = 0.05;         // floor on each axis sigma, m
  RobustLoss gnss_loss = RobustLoss::kHuber;
  double gnss_loss_scale = 1.0;           // robust loss scale on the whitened residual, sigma
  double batch_refine_cauchy_scale = 0.5; // batch (lag inf): final re-solve with a Cauchy loss of this scale, sigma; <=0 off
  double batch_refine_min_scale_m = 0.2;  // ... whose scale per fix is at least this over the fix's sigma (cm-level residuals are no outliers), m
  double robust_window_s = 0.0;           // fixed lag: while fixes are disputed, keep states this long and re-solve with that Cauchy loss, s; 0 off
  double robust_window_trigger = 16.27;   // a fix is disputed when its squared residual after the window solve, whitened by the receiver covariance, exceeds this (chi^2(3), p=0.999), 1
  double robust_window_hold_s = 10.0;     // the long window stays while it holds a disputed fix and this long after, s
  double robust_window_min_scale_m = 5.0; // its Cauchy scale per fix is at least this over the fix's sigma, m
  double gnss_chi2_gate = 16.27;          // chi^2(3) gate of a fix vs prediction (p=0.999); <=0 off
  int gnss_gate_max_consecutive = 2;      // after this many step-consistent rejections in a row, re-anchor at the next, fixes
  double gnss_step_gate = 0.0;            // chi^2(3) gate of the fix-to-fix step vs the predicted step (16.27: p=0.999); <=0 off
  double gnss_reanchor_step_gate = 16.27;  // with the step gate off: chi^2(3) step test a re-anchor needs (fixes moving like the IMU); <=0 off
  double gnss_step_sigma_h_m = 0.4;       // horizontal drift rate of the receiver's error allowed by the step test, m/sqrt(s)
  double gnss_step_sigma_u_m = 0.8;       // vertical drift rate of the receiver's error allowed by the step test, m/sqrt(s)
  double gnss_noise_scale_time_s = 15.0;  // time constant of the online receiver-covariance scale (estimator/gnss_noise_scale.h), s; <=0 off
  double gnss_noise_scale_max = 1000.0;   // cap on that scale (a variance factor, >= 1), 1
  bool gnss_noise_scale_correlation = true;  // inflate the excess variance for the receiver's time correlation (batch: yes)
  bool gnss_velocity = false;             // use receiver velocity when present
  double gnss_velocity_cov_scale = 2.0;   // receiver velocity covariance multiplier, 1

  // --- motion constraints (beyond the paper) ---
  bool zupt = true;                        // zero-velocity update when stationary
  double zupt_sigma_mps = 0.1;             // ZUPT velocity sigma, m/s
  double stationary_gyro_radps = 0.02;     // stationary detector: gyro norm threshold, rad/s
  double stationary_accel_mps2 = 0.3;      // stationary detector: |f|-g std threshold, m/s^2
  bool nhc = true;                         // non-holonomic constraint (cars)
  double nhc_sigma_mps = 0.11;             // lateral/vertical vehicle velocity sigma, m/s
  bool nhc_mount_calibration = true;       // refine R_v_b's pitch/yaw online from the GNSS velocity direction
  double nhc_mount_time_constant_s = 60.0; // low-pass time constant of that refinement (forward driving), s
  Eigen::Vector3d l_b_nhc_m = Eigen::Vector3d::Zero(); // IMU -> non-holonomic point (rear axle), body frame, m (0 = the IMU)
  bool nhc_point_calibration = false;      // refine the forward offset of that point online from turns (GNSS lateral velocity vs yaw rate)

  // --- smoother ---
  double lag_s = 10.0;                     // marginalization lag, s (inf = batch)
  int smoothing_latency = 0;               // tau, GNSS epochs folded in before a state is reported
  double max_node_interval_s = 1.0;        // insert intermediate nodes in outages longer than this, s
  int max_iterations = 10;                 // solver iterations per update
  bool chain_solver = true;                // block-tridiagonal Levenberg-Marquardt on the window (false: ceres::Solve)
  double solver_function_tolerance = 1e-6; // relative cost change to stop, 1
  double max_solve_time_s = 0.05;          // wall-time cap per solve (a robust-window update runs two), s
  double reintegrate_bias_threshold = 0.02;// re-preintegrate when |Δb| exceeds this (gyro rad/s, accel m/s^2 scaled)

  // --- outputs ---
  double max_propagation_s = 4.0;          // current estimate valid until this long after the last fix, s
  double max_imu_gap_s = 0.5;              // IMU gaps longer than this break propagation, s

  // --- cold start ---
  double init_min_speed_mps = 1.0;         // speed needed between fixes to take yaw from motion, m/s
  int init_min_fixes = 3;                  // fixes needed before yaw is taken
  double init_yaw_sigma_rad = 0.2;         // yaw prior sigma after motion init, rad
  double init_static_s = 0.5;              // IMU averaging window for roll/pitch, s

  // --- health ---
  double nis_reset_threshold = 100.0;      // mean NIS over the window above this -> reset, 1
  int nis_reset_epochs = 10;               // ... sustained this many epochs, epochs
  double reanchor_outage_s = 30.0;         // GNSS silent this long -> a fix the prediction does not explain starts cold, s
  bool output_consider_gnss_error = true;   // output position covariance += the newest fix's (correlated receiver error)
  double gnss_consensus_window_s = 20.0;   // fixes kept for the consensus re-anchor (fix_consensus.h), s; 0 off
  int gnss_consensus_min_fixes = 4;        // fixes agreeing with each other a consensus needs, 1
  double gnss_consensus_min_span_s = 15.0; // time those fixes must span, s

  Status validate() const;
  std::string toString() const;
};

}  // namespace rtfgo

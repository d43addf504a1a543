// rtfgo::sim - IMU + GNSS simulator with known truth, for tests and benches.
//
// simulate() samples an analytic Trajectory (trajectory.h) and produces:
//  * IMU samples y = ideal + b(t) + n at 1/imu_rate (optionally jittered):
//    ideal f_b = R_w_bᵀ (a_w − g_w), w_b = body rate (exact, closed form);
//    b(t) a random walk from b_0, b_{k+1} = b_k + σ_rw √dt_k ξ (σ_rw the
//    density), n white with discrete σ = density · √imu_rate (ξ ~ N(0, 1)).
//  * GNSS fixes of the ANTENNA, p_ant = p_w_b + R_w_b l_b_ant, at whole
//    multiples of 1/gnss_rate: true error e_enu = (σ_h ξ, σ_h ξ, σ_v ξ) in the
//    local ENU frame at the fix (+ a blunder of norm outlier_mag_m in a random
//    direction with probability outlier_prob), then toLlh. Reported cov_enu_m2
//    = diag((scale σ_h)², (scale σ_h)², (scale σ_v)²), scale =
//    gnss_reported_sd_scale. Optional receiver velocity of the antenna,
//    v_ant = v_w + R_w_b (w_b × l_b_ant), in ENU with white σ.
//  * Truth (IMU position/attitude/velocity/biases) at every IMU sample.
// The world w is the ENU tangent plane at the origin with constant gravity
// g_w = (0, 0, −normalGravity(origin)), the estimator's MEMS model; with
// earth_rate and wgs84_gravity it is the Earth-fixed frame of estimator/earth_model.h
// (Earth rate in the gyro, Coriolis in the accelerometer, normal gravity at the point).
// Deterministic for a seed: independent mt19937_64 streams for timing, IMU
// noise and GNSS noise (so e.g. changing outages does not change IMU noise),
// normals by Box-Muller on the raw engine output (same on every platform).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "estimator/earth_model.h"
#include "estimator/geodesy.h"
#include "rtfgo/options.h"
#include "rtfgo/status.h"
#include "rtfgo/time.h"
#include "rtfgo/types.h"
#include "sim/trajectory.h"

namespace rtfgo::sim {

struct SimOptions {
  Motion motion = Motion::kUrbanDrive;
  double duration_s = 120.0;     // s (samples at t = 0 .. duration_s inclusive)
  double start_gps_s = 1.4e9;    // GPS seconds of the first sample (whole second)
  double imu_rate_hz = 100.0;    // Hz
  double imu_jitter_frac = 0.0;  // sample k>0 at (k + u)/rate, u ~ U(−f/2, f/2), f in [0, 1)
  double gnss_rate_hz = 1.0;     // Hz; fixes at whole multiples of 1/rate
  double speed_mps = 8.0;        // cruise speed, m/s (straight/circle/figure-eight/urban)
  double origin_lat_deg = 22.30, origin_lon_deg = 114.18, origin_h_m = 10.0;
  ImuNoise imu_noise;                                 // white + bias random-walk densities used to generate
  bool imu_errors = true;                             // false: ideal IMU (no noise, biases zero)
  Eigen::Vector3d b_a0 = {0.05, -0.03, 0.08};         // turn-on accel bias, m/s^2
  Eigen::Vector3d b_g0 = {0.002, -0.001, 0.0015};     // turn-on gyro bias, rad/s
  double gnss_sigma_h_m = 1.0, gnss_sigma_v_m = 2.0;  // true GNSS noise (white), m
  double gnss_reported_sd_scale = 1.0;                // reported sd = scale * true sigma (mis-reporting)
  std::vector<std::pair<double, double>> outages_s;   // [start, end) relative to start, s: no fixes
  double outlier_prob = 0.0;                          // probability of a blunder per fix
  double outlier_mag_m = 30.0;                        // blunder norm (random 3-D direction), m
  bool gnss_velocity = false;                         // fixes carry receiver velocity
  double gnss_vel_sigma_mps = 0.1;                    // true velocity noise per ENU axis, m/s
  Eigen::Vector3d l_b_ant = {0.0, 0.5, 0.3};          // antenna lever arm, body, m
  std::uint64_t seed = 1;
  // --- beyond the minimum (trajectory shape, Earth rate) ---
  double yaw0_rad = 0.5;             // initial heading, ENU yaw from East CCW, rad
  double turn_radius_m = 30.0;       // circle / figure-eight loop radius, m
  double roll_per_lat_accel = 0.01;  // body roll in turns, rad per m/s^2 lateral accel
  bool earth_rate = false;           // add Earth rate to the gyro and Coriolis to the accel
  bool wgs84_gravity = false;        // gravity = WGS-84 normal gravity at the true position, not g_w
                                     // (with earth_rate: the full physics of an Earth-fixed frame)

  Status validate() const;
};

struct TruthState {
  TimeNs t_ns = 0;
  Eigen::Quaterniond q_w_b = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p_w_b = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_w = Eigen::Vector3d::Zero();
  Eigen::Vector3d b_a = Eigen::Vector3d::Zero();
  Eigen::Vector3d b_g = Eigen::Vector3d::Zero();
};

struct SimData {
  SimOptions options;
  LocalFrame frame;     // world ENU at the origin
  double g_mps2 = 0.0;  // normalGravity(origin); g_w = (0, 0, −g)
  Eigen::Vector3d g_w = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R_v_b = Eigen::Matrix3d::Identity();  // body FLU -> vehicle FRD: diag(1, −1, −1)
  std::vector<ImuSample> imu;                           // strictly increasing t_ns
  std::vector<GnssFix> gnss;                            // antenna LLH (+noise), cov_enu_m2 = reported sd²
  std::vector<bool> gnss_is_outlier;                    // parallel to gnss
  std::vector<Eigen::Vector3d> gnss_error_enu_m;        // parallel to gnss: true error (noise + blunder), ENU at fix, m
  std::vector<TruthState> gnss_truth;                   // parallel to gnss: IMU truth at the fix time (exact)
  std::vector<TruthState> truth;                        // at every IMU sample time
  std::shared_ptr<const Trajectory> trajectory;         // the analytic truth (time 0 = imu.front().t_ns)

  // Interpolated between truth samples (linear; slerp for attitude), clamped
  // to the first/last sample outside.
  TruthState truthAt(TimeNs t_ns) const;
  // Exact kinematics from the trajectory; biases interpolated as truthAt().
  TruthState truthExactAt(TimeNs t_ns) const;
  TimeNs startNs() const { return secondsToNs(options.start_gps_s); }
};

SimData simulate(const SimOptions& options);

}  // namespace rtfgo::sim

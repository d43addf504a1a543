// Public value types of rtfgo: sensor samples in, estimates out.
//
// Frames and conventions (written once, used everywhere):
//  * w  = world frame: local East-North-Up tangent plane at the session origin
//         (default: the first accepted GNSS fix). Gravity g_w = (0, 0, -g).
//  * b  = IMU body frame (the sensor frame as logged; no axis swap).
//  * v  = vehicle frame, forward-right-down (FRD); R_v_b rotates b -> v.
//  * R_w_b rotates body -> world: x_w = R_w_b * x_b. p_w_b = IMU position in w.
//  * Quaternions are Eigen::Quaterniond (Hamilton, storage order x, y, z, w).
//  * Lever arms are in the body (IMU) frame, metres: antenna = p_w_b + R_w_b * l_b_ant.
//  * Times: TimeNs (GPS ns, see time.h). Units in every field name or comment.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "rtfgo/time.h"

namespace rtfgo {

// One IMU sample: specific force and angular rate in the body frame.
struct ImuSample {
  TimeNs t_ns = 0;
  Eigen::Vector3d f_b = Eigen::Vector3d::Zero();  // specific force, m/s^2
  Eigen::Vector3d w_b = Eigen::Vector3d::Zero();  // angular rate, rad/s
};

// One GNSS position fix (a receiver solution), geodetic WGS84.
struct GnssFix {
  TimeNs t_ns = 0;
  double lat_deg = 0.0;   // WGS84 latitude, deg
  double lon_deg = 0.0;   // WGS84 longitude, deg
  double h_m = 0.0;       // ellipsoidal height, m
  // Position covariance in the local ENU frame at the fix, m^2 (from sdn/sde/sdu
  // and the cross terms). Must be symmetric positive definite. No default: it is
  // NaN until set (hasCovariance()), and a fix without one is refused by the
  // client, the server and the estimator, never weighted as if it were 1 m.
  Eigen::Matrix3d cov_enu_m2 = Eigen::Matrix3d::Constant(std::numeric_limits<double>::quiet_NaN());
  int quality = 0;        // RTKLIB Q: 1 fix, 2 float, 3 sbas, 4 dgps, 5 single, 6 ppp
  int num_sats = 0;       // satellites used
  bool has_velocity = false;
  Eigen::Vector3d v_enu_mps = Eigen::Vector3d::Zero();         // ENU velocity, m/s
  Eigen::Matrix3d cov_v_enu_m2ps2 =                            // (m/s)^2; needed with has_velocity, NaN until set
      Eigen::Matrix3d::Constant(std::numeric_limits<double>::quiet_NaN());

  // The position covariance was set (every entry finite; validity is checked on ingest).
  bool hasCovariance() const { return cov_enu_m2.allFinite(); }
};

enum class EstimateStatus {
  kInitializing,  // not enough data yet (cold start: yaw unknown)
  kFused,         // an optimized state at a GNSS epoch
  kPropagating,   // IMU-propagated from the latest optimized state
  kNoSolution,    // propagation limit exceeded, or no valid state
};
const char* toString(EstimateStatus status);

enum class EstimateKind {
  kCurrent,   // real time: newest state, IMU-propagated to the query time
  kSmoothed,  // a GNSS-epoch state reported after tau further epochs were folded in
  kFinal,     // a state's value when it left the window (or at finish())
};
const char* toString(EstimateKind kind);

// Latency metadata of an estimate (solver side; transports add their own).
struct EstimateLatency {
  TimeNs measurement_t_ns = 0;     // time of the newest GNSS fix folded in (GPS ns)
  double solve_time_s = 0.0;       // wall time of the update that produced it, s
  int iterations = 0;              // solver iterations of that update
  int window_size = 0;             // nodes in the window at that update
  int tau = 0;                     // smoothing latency in force, GNSS epochs
  double lag_s = 0.0;              // marginalization lag in force, s (inf = batch)
  int refined_epochs = 0;          // future GNSS epochs folded in (smoothed/final)
  double since_last_fix_s = 0.0;   // query time - last accepted fix time, s
  int fixes_rejected = 0;          // fixes rejected by gating so far (session total)
  double state_cost = 0.0;         // ½Σρ(|r|²) of the factors touching the state (smoothed/final: at its release; current: the newest state), 1
};

// Integrity of an estimate: whether recent fixes and the state disagree beyond their
// covariance, and protection levels from the claimed covariance (SBAS-style
// multipliers K_H = 6.0 on the horizontal error ellipse's semi-major axis,
// K_V = 5.33 on the vertical sigma).
struct EstimateIntegrity {
  bool degraded = false;        // a fix within the last kDegradedHold_s disagreed with the state (chi2 gate)
  double protection_h_m = 0.0;  // horizontal protection level, m
  double protection_v_m = 0.0;  // vertical protection level, m
  static constexpr double kH = 6.0, kV = 5.33, kDegradedHold_s = 10.0;
};

// A navigation estimate at one time, at the IMU unless stated otherwise.
struct Estimate {
  TimeNs t_ns = 0;
  EstimateStatus status = EstimateStatus::kNoSolution;
  EstimateKind kind = EstimateKind::kCurrent;
  // RTKLIB Q class (GnssFix::quality) of the GNSS input the state rests on: a fused
  // state's own fix, else the newest accepted fix before it (0 = none yet).
  int gnss_quality = 0;
  std::int64_t state_id = -1;      // node id for fused/smoothed/final; -1 if propagated
  Eigen::Vector3d p_w_b = Eigen::Vector3d::Zero();  // IMU position, ENU m
  double lat_deg = 0.0, lon_deg = 0.0, h_m = 0.0;   // same point, WGS84
  Eigen::Vector3d v_w = Eigen::Vector3d::Zero();    // IMU velocity in w, m/s
  Eigen::Quaterniond q_w_b = Eigen::Quaterniond::Identity();  // R_w_b
  Eigen::Vector3d b_a = Eigen::Vector3d::Zero();    // accel bias, m/s^2
  Eigen::Vector3d b_g = Eigen::Vector3d::Zero();    // gyro bias, rad/s
  Eigen::Matrix3d cov_p_m2 = Eigen::Matrix3d::Zero();        // position, m^2 (w)
  Eigen::Matrix3d cov_v_m2ps2 = Eigen::Matrix3d::Zero();     // velocity, (m/s)^2 (w)
  Eigen::Matrix3d cov_theta_rad2 = Eigen::Matrix3d::Zero();  // attitude (right perturbation), rad^2
  EstimateLatency latency;
  EstimateIntegrity integrity;
};

}  // namespace rtfgo

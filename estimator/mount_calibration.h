// MountCalibration: online estimate of the IMU-to-vehicle mounting rotation R_v_b
// (boresight pitch and yaw) that the non-holonomic constraint relies on.
//
// The NHC (motion_factors.h) says the vehicle-frame velocity v_v = R_v_b v_b has no
// lateral or vertical part. A mount off by a fraction of a degree makes the true v_b
// point off the assumed forward axis; the NHC then drives a vertical/lateral velocity
// error (UrbanNav: the body velocity points 0.46° down and 1.25° right of the IMU's
// forward axis; 0.46° at 10 m/s is 8 cm/s of climb the NHC denies).
//
// The direction comes from the GNSS, not from the smoothed velocity (which the NHC
// itself holds on the assumed axis): the displacement between two consecutive accepted
// fixes, v = Δz/Δt, in the body frame of the newest state, v_b = R_w_bᵀ v. Seen through
// the current mount, u = R_v_b v_b / |·|; the rotation taking u onto the forward axis
// e_x is Exp(φ) with φ = u × e_x = (0, u_z, −u_y) (roll of the mount is unobservable
// from a direction and stays as configured). The mount follows with a first-order
// low-pass of time constant τ over usable epochs (speed ≥ kMinSpeed_mps, yaw rate ≤
// kMaxRate_radps, steps ≤ kMaxStep_s):  R_v_b ← Exp(φ Δt/τ) R_v_b, capped at
// kMaxCorrection_rad from the configured mount.
//
// The NHC holds at the vehicle's non-holonomic point N (rear axle), not at the IMU: a
// point x_N ahead of N (vehicle frame, x forward) slides sideways in a turn by
// v_v.y = −ω_v.z · x_N  (v = ω × r with r = N − IMU = (x_N, 0, 0): (ω × r).y = ω_z x_N,
// and v_IMU.y + (ω × r).y = 0 at N). In a turn the GNSS chord points along the heading
// of the interval's midpoint, R_w_b(t − Δt/2) = R_w_b(t) Exp(−ω Δt/2), not the newest
// one (at 0.3 rad/s over 1 s that is 8.6°, 1.5 m/s of fake slip at 10 m/s), so
// turning epochs use v_b(mid) = Exp(ω Δt/2) v_b(t) (Δt/2 − t_offset with a GNSS time
// offset: an 85 ms offset at 10 m/s alone reads as a 0.85 m point offset). (Straight epochs keep v_b(t):
// there the rotation is < kMaxRate_radps Δt / 2, and on the simulator it turned the
// weakly observable mount yaw the wrong way, +0.17° in 240 s.) Turning epochs
// (|ω_v.z| > kMaxRate_radps) give
// a least-squares x_N = Σ ω_z (−v_v.y) Δt / Σ ω_z² Δt with the same forgetting τ,
// started from the configured point with the weight of kPointPriorInfo (rad²/s): it
// moves once the turns outweigh it, and is capped at ±kMaxPointOffset_m. On straight
// epochs the mount's direction is taken at N (v + ω × l).
#pragma once

#include <Eigen/Core>

namespace rtfgo {

class MountCalibration {
 public:
  // R_v_b0: configured body -> vehicle FRD rotation; time_constant_s > 0; l_b_nhc0:
  // configured IMU -> non-holonomic point, body frame, m; estimate_point: refine its
  // forward offset from turns (else it stays as configured); estimate_mount: refine the
  // mount from straight driving (else R_v_b stays as configured).
  MountCalibration(const Eigen::Matrix3d& R_v_b0, double time_constant_s,
                   const Eigen::Vector3d& l_b_nhc0 = Eigen::Vector3d::Zero(), bool estimate_mount = true,
                   bool estimate_point = false);

  // One GNSS velocity in the body frame at the end of the interval (m/s), the estimated
  // velocity in the body frame
  // (m/s: a GNSS velocity further than kMaxDisagreement_mps from it is a jump of the
  // fixes, not a direction), the mean body rate over the interval (rad/s) and the
  // interval spanned (s).
  // Returns true when it was used.
  // t_offset_s: the fixes' time offset (IMU stamp − GNSS time, time_offset_s): the
  // chord is centred Δt/2 − t_offset before the newest state on the IMU clock.
  bool observe(const Eigen::Vector3d& v_b_gnss_mps, const Eigen::Vector3d& v_b_est_mps, const Eigen::Vector3d& w_b_radps,
               double dt_s, double t_offset_s = 0.0);

  const Eigen::Matrix3d& R_v_b() const { return R_v_b_; }
  // IMU -> non-holonomic point in the body frame (configured lateral/vertical parts,
  // estimated forward offset), m.
  Eigen::Vector3d l_b_nhc() const;
  // Forward offset of the non-holonomic point from the IMU (vehicle frame x), m.
  double pointOffset() const { return x_n_m_; }
  int turnsUsed() const { return turns_used_; }
  // Correction from the configured mount: rotation vector in the vehicle frame, rad.
  Eigen::Vector3d correction() const;
  int used() const { return used_; }

  static constexpr double kMinSpeed_mps = 3.0;
  static constexpr double kMaxRate_radps = 0.1;
  static constexpr double kMaxCorrection_rad = 0.0873;  // 5°
  static constexpr double kMaxStep_s = 1.5;
  static constexpr double kMaxDisagreement_mps = 0.5;
  static constexpr double kPointPriorInfo = 0.5;      // rad²/s: ~12 s of turning at 0.2 rad/s
  static constexpr double kMaxPointOffset_m = 3.0;

 private:
  Eigen::Matrix3d R_v_b0_, R_v_b_;
  double time_constant_s_;
  Eigen::Vector3d l_v_nhc0_;     // configured point in the vehicle frame (of R_v_b0), m
  bool estimate_mount_, estimate_point_;
  double s_ww_, s_wy_;           // forgetting sums of ω_z² Δt and ω_z (−v_y) Δt
  double x_n_m_;                 // forward offset of N from the IMU, m
  int used_ = 0;
  int turns_used_ = 0;
};

}  // namespace rtfgo

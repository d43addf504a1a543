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
#pragma once

#include <Eigen/Core>

namespace rtfgo {

class MountCalibration {
 public:
  // R_v_b0: configured body -> vehicle FRD rotation; time_constant_s > 0.
  MountCalibration(const Eigen::Matrix3d& R_v_b0, double time_constant_s);

  // One GNSS velocity in the body frame (m/s), the estimated velocity in the body frame
  // (m/s: a GNSS velocity further than kMaxDisagreement_mps from it is a jump of the
  // fixes, not a direction), the body rate (rad/s) and the interval spanned (s).
  // Returns true when it was used.
  bool observe(const Eigen::Vector3d& v_b_gnss_mps, const Eigen::Vector3d& v_b_est_mps, const Eigen::Vector3d& w_b_radps,
               double dt_s);

  const Eigen::Matrix3d& R_v_b() const { return R_v_b_; }
  // Correction from the configured mount: rotation vector in the vehicle frame, rad.
  Eigen::Vector3d correction() const;
  int used() const { return used_; }

  static constexpr double kMinSpeed_mps = 3.0;
  static constexpr double kMaxRate_radps = 0.1;
  static constexpr double kMaxCorrection_rad = 0.0873;  // 5°
  static constexpr double kMaxStep_s = 1.5;
  static constexpr double kMaxDisagreement_mps = 0.5;

 private:
  Eigen::Matrix3d R_v_b0_, R_v_b_;
  double time_constant_s_;
  int used_ = 0;
};

}  // namespace rtfgo

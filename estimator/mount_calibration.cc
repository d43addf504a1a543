#include "estimator/mount_calibration.h"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "estimator/math/so3.h"

namespace rtfgo {

MountCalibration::MountCalibration(const Eigen::Matrix3d& R_v_b0, double time_constant_s,
                                   const Eigen::Vector3d& l_b_nhc0, bool estimate_mount, bool estimate_point)
    : R_v_b0_(R_v_b0),
      R_v_b_(R_v_b0),
      time_constant_s_(time_constant_s),
      l_v_nhc0_(R_v_b0 * l_b_nhc0),
      estimate_mount_(estimate_mount),
      estimate_point_(estimate_point),
      s_ww_(kPointPriorInfo),
      s_wy_(kPointPriorInfo * l_v_nhc0_.x()),
      x_n_m_(l_v_nhc0_.x()) {
  assert(time_constant_s > 0.0);
  assert(l_b_nhc0.allFinite());
}

Eigen::Vector3d MountCalibration::l_b_nhc() const {
  // The configured point with its forward (vehicle x) offset replaced by the estimate.
  return R_v_b0_.transpose() * Eigen::Vector3d(x_n_m_, l_v_nhc0_.y(), l_v_nhc0_.z());
}

bool MountCalibration::observe(const Eigen::Vector3d& v_b_gnss_mps, const Eigen::Vector3d& v_b_est_mps,
                               const Eigen::Vector3d& w_b_radps, double dt_s, double t_offset_s) {
  const Eigen::Vector3d w_v = R_v_b_ * w_b_radps;
  if (!w_v.allFinite() || !v_b_gnss_mps.allFinite() || !(dt_s > 0.0) || dt_s > kMaxStep_s) return false;
  const bool turning = std::abs(w_v.z()) > kMaxRate_radps;
  if (turning && !estimate_point_) return false;
  // In a turn the chord is seen from the midpoint's body frame (header).
  const Eigen::Vector3d v_b =
      turning ? Eigen::Vector3d(so3::exp((0.5 * dt_s - t_offset_s) * w_b_radps) * v_b_gnss_mps) : v_b_gnss_mps;
  if (!((v_b - v_b_est_mps).norm() <= kMaxDisagreement_mps)) return false;  // a jump of the fixes
  const Eigen::Vector3d v_v = R_v_b_ * v_b;
  if (v_v.x() < kMinSpeed_mps) return false;  // forward motion only
  if (turning) {
    // Turn: least squares of the lateral slip on the yaw rate (header).
    const double forget = std::exp(-dt_s / time_constant_s_);
    s_ww_ = forget * s_ww_ + w_v.z() * w_v.z() * dt_s;
    s_wy_ = forget * s_wy_ - w_v.z() * v_v.y() * dt_s;
    x_n_m_ = std::clamp(s_wy_ / s_ww_, -kMaxPointOffset_m, kMaxPointOffset_m);
    ++turns_used_;
    return true;
  }
  // Straight: the direction of the velocity at the non-holonomic point.
  if (!estimate_mount_) return false;
  const Eigen::Vector3d l_v = R_v_b_ * l_b_nhc();
  const Eigen::Vector3d u = (v_v + w_v.cross(l_v)).normalized();
  const Eigen::Vector3d phi(0.0, u.z(), -u.y());  // u × e_x: rotates u onto the forward axis
  Eigen::Matrix3d R = so3::exp(std::min(dt_s / time_constant_s_, 1.0) * phi) * R_v_b_;
  const Eigen::Vector3d c = so3::log(R * R_v_b0_.transpose());
  if (c.norm() > kMaxCorrection_rad) R = so3::exp(c * (kMaxCorrection_rad / c.norm())) * R_v_b0_;
  R_v_b_ = R;
  ++used_;
  return true;
}

Eigen::Vector3d MountCalibration::correction() const { return so3::log(R_v_b_ * R_v_b0_.transpose()); }

}  // namespace rtfgo

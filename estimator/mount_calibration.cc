#include "estimator/mount_calibration.h"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "estimator/math/so3.h"

namespace rtfgo {

MountCalibration::MountCalibration(const Eigen::Matrix3d& R_v_b0, double time_constant_s)
    : R_v_b0_(R_v_b0), R_v_b_(R_v_b0), time_constant_s_(time_constant_s) {
  assert(time_constant_s > 0.0);
}

bool MountCalibration::observe(const Eigen::Vector3d& v_b_gnss_mps, const Eigen::Vector3d& v_b_est_mps,
                               const Eigen::Vector3d& w_b_radps, double dt_s) {
  if (!((v_b_gnss_mps - v_b_est_mps).norm() <= kMaxDisagreement_mps)) return false;  // also NaN
  const Eigen::Vector3d v_v = R_v_b_ * v_b_gnss_mps;
  const Eigen::Vector3d w_v = R_v_b_ * w_b_radps;
  if (!v_v.allFinite() || !w_v.allFinite() || !(dt_s > 0.0) || dt_s > kMaxStep_s) return false;
  if (v_v.x() < kMinSpeed_mps || std::abs(w_v.z()) > kMaxRate_radps) return false;  // forward, no turn
  const Eigen::Vector3d u = v_v.normalized();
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

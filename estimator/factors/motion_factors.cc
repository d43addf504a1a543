#include "estimator/factors/motion_factors.h"

#include <Eigen/Geometry>
#include <cassert>
#include <cmath>

#include "estimator/math/so3.h"

namespace rtfgo {

ZeroVelocityFactor::ZeroVelocityFactor(double sigma_mps) : inv_sigma_(1.0 / sigma_mps) {
  assert(std::isfinite(sigma_mps) && sigma_mps > 0.0);
}

bool ZeroVelocityFactor::Evaluate(double const* const* parameters, double* residuals,
                                  double** jacobians) const {
  const Eigen::Map<const Eigen::Vector3d> v_w(parameters[0]);
  Eigen::Map<Eigen::Vector3d> r(residuals);
  r = inv_sigma_ * v_w;
  if (jacobians != nullptr && jacobians[0] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 3, kSpeedBiasSize, Eigen::RowMajor>> J(jacobians[0]);
    J.setZero();
    J.block<3, 3>(0, 0) = inv_sigma_ * Eigen::Matrix3d::Identity();  // J_r_δv
  }
  return true;
}

NonHolonomicFactor::NonHolonomicFactor(const Eigen::Matrix3d& R_v_b, double sigma_mps, const Eigen::Vector3d& u_b_mps)
    : P_R_v_b_(R_v_b.bottomRows<2>() / sigma_mps), u_b_mps_(u_b_mps) {
  assert(std::isfinite(sigma_mps) && sigma_mps > 0.0);
  assert(R_v_b.allFinite() && u_b_mps.allFinite());
}

bool NonHolonomicFactor::Evaluate(double const* const* parameters, double* residuals,
                                  double** jacobians) const {
  const Eigen::Map<const Eigen::Quaterniond> q_w_b(parameters[0] + 3);
  const Eigen::Map<const Eigen::Vector3d> v_w(parameters[1]);
  const Eigen::Matrix3d R_b_w = q_w_b.toRotationMatrix().transpose();
  const Eigen::Vector3d v_b = R_b_w * v_w;
  Eigen::Map<Eigen::Vector2d> r(residuals);
  r = P_R_v_b_ * (v_b + u_b_mps_);  // [v_v.y, v_v.z] / σ at the non-holonomic point
  if (jacobians == nullptr) return true;
  if (jacobians[0] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 2, kPoseSize, Eigen::RowMajor>> J(jacobians[0]);
    J.setZero();                                              // δp and lifted column: 0
    J.block<2, 3>(0, 3) = P_R_v_b_ * so3::hat(v_b);           // J_r_δθ
  }
  if (jacobians[1] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 2, kSpeedBiasSize, Eigen::RowMajor>> J(jacobians[1]);
    J.setZero();                                              // δb_a, δb_g: 0
    J.block<2, 3>(0, 0) = P_R_v_b_ * R_b_w;                   // J_r_δv
  }
  return true;
}

}  // namespace rtfgo

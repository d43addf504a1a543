// Motion constraints beyond the GNSS/IMU paper: zero-velocity update (ZUPT)
// and the non-holonomic constraint (NHC) of a wheeled vehicle.
//
// ZUPT (stationary detector fired):  r = v_w / σ,   J_r_δv = I/σ (b_a, b_g: 0).
//
// NHC: a car does not slide sideways nor jump at its non-holonomic point N (the
// rear axle: in a turn every other point of the body slides sideways by ω × l).
// N sits at l_b from the IMU, so its vehicle-frame (FRD) velocity is
//   v_v = R_v_b (R_w_bᵀ v_w + ω_b × l_b)
// and has ~zero lateral (y) and vertical (z) parts:  r = [v_v.y, v_v.z] / σ.
// ω_b (bias-corrected rate at the node) is taken as measured: u_b = ω_b × l_b is a
// constant of the factor. With R_w_b → R_w_b Exp(δθ): R_w_bᵀ v_w → Exp(−δθ) v_b ≈
// v_b + hat(v_b) δθ (v_b = R_w_bᵀ v_w; Forster et al. 2017 T-RO eqs. 2 and 6), hence
//   J_r_δθ = P R_v_b hat(v_b) / σ,  J_r_δv = P R_v_b R_w_bᵀ / σ,  J_r_δp = 0,
// with P = rows {y, z}. The pose Jacobian is written lifted (column 7 = 0).
#pragma once

#include <ceres/sized_cost_function.h>

#include <Eigen/Core>

#include "estimator/state_layout.h"

namespace rtfgo {

class ZeroVelocityFactor : public ceres::SizedCostFunction<3, kSpeedBiasSize> {
 public:
  explicit ZeroVelocityFactor(double sigma_mps);  // sigma_mps > 0 (asserted)

  // parameters = {speed_bias[9]}.
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  double inv_sigma_;  // s/m
};

class NonHolonomicFactor : public ceres::SizedCostFunction<2, kPoseSize, kSpeedBiasSize> {
 public:
  // R_v_b: body -> vehicle FRD rotation; sigma_mps > 0 (asserted); u_b_mps = ω_b × l_b,
  // the velocity of the non-holonomic point relative to the IMU, body frame, m/s.
  NonHolonomicFactor(const Eigen::Matrix3d& R_v_b, double sigma_mps,
                     const Eigen::Vector3d& u_b_mps = Eigen::Vector3d::Zero());

  // parameters = {pose[7], speed_bias[9]}.
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  Eigen::Matrix<double, 2, 3> P_R_v_b_;  // rows y, z of R_v_b, divided by σ, s/m
  Eigen::Vector3d u_b_mps_;              // ω_b × l_b, m/s
};

}  // namespace rtfgo

// GNSS position factor: the antenna position predicted from a pose block versus
// a receiver fix in the world frame (local ENU).
//
//   e = p_w_b + R_w_b l_b_ant − z_w,   r = W e,   WᵀW = Σ⁻¹
// with W = chol(Σ)⁻¹ (lower triangular; Σ = C Cᵀ → Σ⁻¹ = C⁻ᵀ C⁻¹).
// Jacobians w.r.t. the pose tangent [δp, δθ] (right perturbation, Forster et
// al. 2017 T-RO eq. 2: R Exp(δθ) l ≈ R l + R hat(δθ) l = R l − R hat(l) δθ):
//   J_r_δp = W,   J_r_δθ = −W R hat(l),
// written "lifted" into the 3x7 ambient block (column 7 = 0, state_layout.h).
#pragma once

#include <ceres/cost_function.h>
#include <ceres/sized_cost_function.h>

#include <Eigen/Core>
#include <memory>

#include "estimator/state_layout.h"
#include "rtfgo/status.h"

namespace rtfgo {

// W with WᵀW = cov⁻¹ (W = inverse of the lower Cholesky factor of cov).
// Returns false (W untouched) unless cov is finite, symmetric (relative 1e-9)
// and positive definite.
bool whiteningFromCovariance(const Eigen::Matrix3d& cov, Eigen::Matrix3d* W);

class GnssPositionFactor : public ceres::SizedCostFunction<3, kPoseSize> {
 public:
  // Caller guarantees a finite z_w and l_b_ant and an SPD cov_w_m2 (asserted);
  // use create() for data that may be bad.
  GnssPositionFactor(const Eigen::Vector3d& z_w, const Eigen::Matrix3d& cov_w_m2,
                     const Eigen::Vector3d& l_b_ant);

  // Validating factory: kInvalidArgument on non-finite input or a covariance
  // that is not symmetric positive definite.
  static Result<std::unique_ptr<GnssPositionFactor>> create(const Eigen::Vector3d& z_w,
                                                            const Eigen::Matrix3d& cov_w_m2,
                                                            const Eigen::Vector3d& l_b_ant);

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

  // W (p + R l − z) at a pose block (gating: |r|² ~ χ²(3), diagnostics).
  Eigen::Vector3d whitenedResidual(const double* pose) const;

  const Eigen::Vector3d& z_w() const { return z_w_; }
  const Eigen::Matrix3d& sqrtInformation() const { return W_; }

 private:
  Eigen::Vector3d z_w_;
  Eigen::Matrix3d W_;  // sqrt information, WᵀW = Σ⁻¹, 1/m
  Eigen::Vector3d l_b_ant_;
};

// The same fix with the lever arm as an estimated block (online calibration,
// options.estimate_lever_arm): parameters [pose (7), l_b_ant (3)],
//   e = p_w_b + R_w_b l − z_w,   r = W e,
//   J_r_δp = W,   J_r_δθ = −W R hat(l),   J_r_l = W R   (e is linear in l).
class GnssPositionLeverFactor : public ceres::SizedCostFunction<3, kPoseSize, kLeverArmSize> {
 public:
  // Caller guarantees a finite z_w and an SPD cov_w_m2 (asserted).
  GnssPositionLeverFactor(const Eigen::Vector3d& z_w, const Eigen::Matrix3d& cov_w_m2);

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  Eigen::Vector3d z_w_;
  Eigen::Matrix3d W_;  // sqrt information, 1/m
};

// The same fix with an IMU-to-GNSS time offset t_d (options.time_offset_s /
// estimate_time_offset): an IMU sample stamped t was taken at GNSS time t − t_d,
// so a node at stamp t_k is the vehicle at GNSS time t_k − t_d and the fix of GNSS
// time t_k sees it t_d later. To first order in t_d (|t_d| ≲ 0.2 s; the neglected
// term ½ a t_d² is < 1 cm at 1 m/s²) the antenna has moved by t_d v_ant with
// v_ant = v_w + R_w_b (ω_b × l), ω_b the body rate at the epoch:
//   e = p_w_b + R_w_b l + t_d (v_w + R_w_b (ω × l)) − z_w,   r = W e,
//   J_r_δp = W,   J_r_δθ = −W R (hat(l) + t_d hat(ω × l)),   J_r_δv = t_d W,
//   J_r_t_d = W v_ant,   J_r_l = W R (I + t_d hat(ω))   (R Exp(δθ) u ≈ R u − R hat(u) δθ).
// Parameters: [pose (7), speed_bias (9)], then t_d (1) when it is estimated, then
// l_b_ant (3) when the lever arm is estimated; otherwise their fixed values.
class GnssPositionTimeOffsetFactor : public ceres::CostFunction {
 public:
  // Caller guarantees finite inputs and an SPD cov_w_m2 (asserted).
  GnssPositionTimeOffsetFactor(const Eigen::Vector3d& z_w, const Eigen::Matrix3d& cov_w_m2,
                               const Eigen::Vector3d& w_b_radps, bool estimate_time_offset, double t_d_s,
                               bool estimate_lever_arm, const Eigen::Vector3d& l_b_ant);

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  Eigen::Vector3d z_w_;
  Eigen::Matrix3d W_;  // sqrt information, 1/m
  Eigen::Vector3d w_b_;  // body rate at the epoch, rad/s
  bool estimate_time_offset_, estimate_lever_arm_;
  double t_d_s_;  // fixed t_d (estimate_time_offset false), s
  Eigen::Vector3d l_b_ant_;  // fixed lever arm (estimate_lever_arm false), m
};

}  // namespace rtfgo

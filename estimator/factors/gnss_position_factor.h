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

}  // namespace rtfgo

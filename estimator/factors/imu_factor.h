// The preintegrated IMU factor between nodes i and j (Forster et al. 2017
// T-RO, [F], eq. 45 with the bias-corrected deltas of eq. 44; Jacobians as in
// appendix C, re-derived for the node order of state_layout.h).
//
// Parameter blocks: pose_i[7], speed_bias_i[9], pose_j[7], speed_bias_j[9].
// Residual (before whitening) r = [r_Δp, r_ΔR, r_Δv]:
//   r_ΔR = Log( ΔR(b_g)ᵀ R_iᵀ R_j )
//   r_Δv = R_iᵀ (v_j − v_i − g Δt + Δt w_ie × (v_i + v_j)) − Δv(b)
//   r_Δp = R_iᵀ (p_j − p_i − v_i Δt − ½ g Δt² + Δt² w_ie × (2 v_i + v_j) / 3) − Δp(b)
// with w_ie the Earth rate in the world frame: the Coriolis acceleration −2 w_ie × v
// of the Earth-fixed world frame, v linear over the interval (zero when Earth
// rotation is off; earth_model.h). g is the gravity over the interval when the
// factor is built (EarthModel::gravityOver, from node i's estimate): its gradient,
// ~3e-6 s⁻² per metre, is far below what a node's position error changes within
// one factor.
// whitened by the sqrt information W (Wᵀ W = Σ⁻¹, Σ the preintegrated 9x9
// covariance plus a small diagonal floor): e = W r. Biases of node i enter
// only through the first-order correction; b_j does not enter (its columns
// are zero; the bias random walk is BiasRandomWalkFactor).
//
// Pose-block Jacobians use the lifted tangent convention of state_layout.h
// (9x7: tangent [δp, δθ] in columns 0..5, column 6 zero).
#pragma once

#include <ceres/sized_cost_function.h>

#include <Eigen/Core>
#include <memory>

#include "estimator/preintegration.h"

namespace rtfgo {

class ImuFactor : public ceres::SizedCostFunction<9, 7, 9, 7, 9> {
 public:
  using Matrix9d = Eigen::Matrix<double, 9, 9>;
  using Vector9d = Eigen::Matrix<double, 9, 1>;

  // `pre` is treated as immutable from here on (its sqrt information is
  // computed once); build a new factor after Preintegration::reintegrate().
  // g_w: gravity in the world frame, e.g. (0, 0, -9.8); w_ie_w: Earth rate in the
  // world frame (rad/s), zero in a non-rotating world.
  ImuFactor(std::shared_ptr<const Preintegration> pre, const Eigen::Vector3d& g_w,
            const Eigen::Vector3d& w_ie_w = Eigen::Vector3d::Zero());

  // False if the covariance was not usable (non-finite, not positive definite,
  // no samples); Evaluate() then returns false.
  bool valid() const { return valid_; }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

  // Unwhitened residual [r_Δp, r_ΔR, r_Δv] of two node values (diagnostics, tests).
  Vector9d unwhitenedResidual(const NavState& i, const NavState& j) const;

  const Matrix9d& sqrtInformation() const { return sqrt_info_; }  // W, lower-triangular
  const Preintegration& preintegration() const { return *pre_; }
  const Eigen::Vector3d& g_w() const { return g_w_; }
  const Eigen::Vector3d& w_ie_w() const { return w_ie_w_; }

 private:
  std::shared_ptr<const Preintegration> pre_;
  // Raw (unwhitened) Jacobians w.r.t. the tangents: [δp_i, δθ_i], [v_i, b_a_i, b_g_i],
  // [δp_j, δθ_j], v_j (b_j does not enter).
  struct RawJacobians {
    Eigen::Matrix<double, 9, 6> pose_i;
    Eigen::Matrix<double, 9, 9> speed_bias_i;
    Eigen::Matrix<double, 9, 6> pose_j;
    Eigen::Matrix<double, 9, 3> v_j;
  };
  // r = unwhitened residual; J (optional) = raw Jacobians.
  void rawResidual(double const* const* parameters, Vector9d* r, RawJacobians* J) const;

  Eigen::Vector3d g_w_;
  Eigen::Vector3d w_ie_w_;
  bool coriolis_ = false;
  Matrix9d sqrt_info_;
  bool valid_ = false;
};

}  // namespace rtfgo

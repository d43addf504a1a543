// Preintegrated IMU factor, Forster et al. 2017 T-RO ([F]) eqs. 44-45 and
// appendix C. Right perturbations R ⊕ δθ = R Exp(δθ), p ⊕ δp = p + δp.
#include "estimator/factors/imu_factor.h"

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>
#include <utility>

#include "estimator/math/so3.h"
#include "estimator/state_layout.h"

namespace rtfgo {
namespace {

// Diagonal floor on Σ (relative to each variance, plus a tiny absolute term):
// a one-sample interval has a singular [δp, δv] block (both driven by the same
// η_a), and Cholesky must never see an exactly singular matrix.
constexpr double kRelativeFloor = 1e-9;
constexpr double kAbsoluteFloor = 1e-24;

}  // namespace

ImuFactor::ImuFactor(std::shared_ptr<const Preintegration> pre, const Eigen::Vector3d& g_w,
                     const Eigen::Vector3d& w_ie_w)
    : pre_(std::move(pre)), g_w_(g_w), w_ie_w_(w_ie_w), coriolis_(!w_ie_w.isZero(0.0)) {
  sqrt_info_.setZero();
  if (!pre_ || pre_->numSamples() == 0 || !g_w_.allFinite() || !w_ie_w_.allFinite()) return;
  const Matrix9d raw = pre_->covariance();
  Matrix9d cov = 0.5 * (raw + raw.transpose());
  if (!cov.allFinite()) return;
  for (int k = 0; k < 9; ++k) cov(k, k) += kRelativeFloor * std::abs(cov(k, k)) + kAbsoluteFloor;
  // Σ = C Cᵀ (C lower) => W = C⁻¹ gives Wᵀ W = Σ⁻¹, i.e. L = Wᵀ with L Lᵀ = Σ⁻¹.
  const Eigen::LLT<Matrix9d> llt(cov);
  if (llt.info() != Eigen::Success) return;
  sqrt_info_ = llt.matrixL().solve(Matrix9d::Identity());
  valid_ = sqrt_info_.allFinite();
}

void ImuFactor::rawResidual(double const* const* parameters, Vector9d* r, RawJacobians* J) const {
  using Eigen::Map;
  using Eigen::Matrix3d;
  using Eigen::Vector3d;
  const Map<const Vector3d> p_i(parameters[0]);
  const Matrix3d R_i = Map<const Eigen::Quaterniond>(parameters[0] + 3).normalized().toRotationMatrix();
  const Map<const Vector3d> v_i(parameters[1]);
  const Map<const Vector3d> b_a_i(parameters[1] + 3);
  const Map<const Vector3d> b_g_i(parameters[1] + 6);
  const Map<const Vector3d> p_j(parameters[2]);
  const Matrix3d R_j = Map<const Eigen::Quaterniond>(parameters[2] + 3).normalized().toRotationMatrix();
  const Map<const Vector3d> v_j(parameters[3]);

  const Preintegration& pre = *pre_;
  const double T = pre.dt_s();
  const Vector3d db_a = b_a_i - pre.b_a_lin();
  const Vector3d db_g = b_g_i - pre.b_g_lin();

  // Bias-corrected deltas ([F] eq. 44).
  const Matrix3d J_R_bg = pre.J_R_bg();
  const Vector3d phi_bg = J_R_bg * db_g;
  const Matrix3d dR_c = pre.dR() * so3::exp(phi_bg);
  const Vector3d dV_c = pre.dV() + pre.J_v_ba() * db_a + pre.J_v_bg() * db_g;
  const Vector3d dP_c = pre.dP() + pre.J_p_ba() * db_a + pre.J_p_bg() * db_g;

  // [F] eq. 45.
  const Matrix3d R_iT = R_i.transpose();
  Vector3d dp_w = p_j - p_i - v_i * T - 0.5 * T * T * g_w_;
  Vector3d dv_w = v_j - v_i - T * g_w_;
  if (coriolis_) {
    dv_w += T * w_ie_w_.cross(Vector3d(v_i + v_j));
    dp_w += (T * T / 3.0) * w_ie_w_.cross(Vector3d(2.0 * v_i + v_j));
  }
  const Matrix3d E = dR_c.transpose() * R_iT * R_j;  // Exp(r_ΔR)
  const Vector3d r_R = so3::log(E);
  const Vector3d dp_b = R_iT * dp_w;
  const Vector3d dv_b = R_iT * dv_w;
  r->segment<3>(0) = dp_b - dP_c;
  r->segment<3>(3) = r_R;
  r->segment<3>(6) = dv_b - dV_c;
  if (J == nullptr) return;

  const Matrix3d Jr_inv = so3::rightJacobianInverse(r_R);
  // pose_i. Rotation: (R_i Exp(δθ))ᵀ x ≈ R_iᵀ x + hat(R_iᵀ x) δθ, and
  // Log(ΔRᵀ Exp(−δθ) R_iᵀ R_j) = Log(E Exp(−R_jᵀ R_i δθ)) ≈ r − Jr⁻¹(r) R_jᵀ R_i δθ.
  J->pose_i.setZero();
  J->pose_i.block<3, 3>(0, 0) = -R_iT;
  J->pose_i.block<3, 3>(0, 3) = so3::hat(dp_b);
  J->pose_i.block<3, 3>(3, 3) = -Jr_inv * R_j.transpose() * R_i;
  J->pose_i.block<3, 3>(6, 3) = so3::hat(dv_b);
  // speed_bias_i = [v_i, b_a_i, b_g_i]. Gyro bias on the rotation ([F] app. C):
  // Exp(φ0 + J_R_bg δ) ≈ Exp(φ0) Exp(Jr(φ0) J_R_bg δ), so
  // ∂r_ΔR/∂b_g = −Jr⁻¹(r) Exp(r)ᵀ Jr(φ0) J_R_bg, φ0 = J_R_bg δb_g.
  J->speed_bias_i.setZero();
  J->speed_bias_i.block<3, 3>(0, 0) = -T * R_iT;
  J->speed_bias_i.block<3, 3>(0, 3) = -pre.J_p_ba();
  J->speed_bias_i.block<3, 3>(0, 6) = -pre.J_p_bg();
  J->speed_bias_i.block<3, 3>(3, 6) =
      -Jr_inv * E.transpose() * so3::rightJacobian(phi_bg) * J_R_bg;
  J->speed_bias_i.block<3, 3>(6, 0) = -R_iT;
  J->speed_bias_i.block<3, 3>(6, 3) = -pre.J_v_ba();
  J->speed_bias_i.block<3, 3>(6, 6) = -pre.J_v_bg();
  // pose_j: Log(E Exp(δθ_j)) ≈ r + Jr⁻¹(r) δθ_j.
  J->pose_j.setZero();
  J->pose_j.block<3, 3>(0, 0) = R_iT;
  J->pose_j.block<3, 3>(3, 3) = Jr_inv;
  // v_j.
  J->v_j.setZero();
  J->v_j.block<3, 3>(6, 0) = R_iT;
  if (coriolis_) {
    // The Coriolis terms are linear in the velocities: d(w × v)/dv = hat(w).
    const Matrix3d W = so3::hat(w_ie_w_);
    J->speed_bias_i.block<3, 3>(0, 0) += (2.0 * T * T / 3.0) * R_iT * W;
    J->speed_bias_i.block<3, 3>(6, 0) += T * R_iT * W;
    J->v_j.block<3, 3>(0, 0) = (T * T / 3.0) * R_iT * W;
    J->v_j.block<3, 3>(6, 0) += T * R_iT * W;
  }
}

bool ImuFactor::Evaluate(double const* const* parameters, double* residuals,
                         double** jacobians) const {
  if (!valid_) return false;
  const bool want_jac = jacobians != nullptr &&
                        (jacobians[0] != nullptr || jacobians[1] != nullptr ||
                         jacobians[2] != nullptr || jacobians[3] != nullptr);
  Vector9d r;
  RawJacobians J;
  rawResidual(parameters, &r, want_jac ? &J : nullptr);

  Eigen::Map<Vector9d> e(residuals);
  e.noalias() = sqrt_info_ * r;
  if (!e.allFinite()) return false;
  if (!want_jac) return true;

  using RowMajor97 = Eigen::Matrix<double, 9, kPoseSize, Eigen::RowMajor>;
  using RowMajor99 = Eigen::Matrix<double, 9, kSpeedBiasSize, Eigen::RowMajor>;
  if (jacobians[0] != nullptr) {
    Eigen::Map<RowMajor97> J0(jacobians[0]);
    J0.leftCols<6>().noalias() = sqrt_info_ * J.pose_i;
    J0.col(6).setZero();
    if (!J0.allFinite()) return false;
  }
  if (jacobians[1] != nullptr) {
    Eigen::Map<RowMajor99> J1(jacobians[1]);
    J1.noalias() = sqrt_info_ * J.speed_bias_i;
    if (!J1.allFinite()) return false;
  }
  if (jacobians[2] != nullptr) {
    Eigen::Map<RowMajor97> J2(jacobians[2]);
    J2.leftCols<6>().noalias() = sqrt_info_ * J.pose_j;
    J2.col(6).setZero();
    if (!J2.allFinite()) return false;
  }
  if (jacobians[3] != nullptr) {
    Eigen::Map<RowMajor99> J3(jacobians[3]);
    J3.setZero();
    J3.leftCols<3>().noalias() = sqrt_info_ * J.v_j;
    if (!J3.allFinite()) return false;
  }
  return true;
}

ImuFactor::Vector9d ImuFactor::unwhitenedResidual(const NavState& i, const NavState& j) const {
  double pose_i[kPoseSize], sb_i[kSpeedBiasSize], pose_j[kPoseSize], sb_j[kSpeedBiasSize];
  i.toBlocks(pose_i, sb_i);
  j.toBlocks(pose_j, sb_j);
  const double* params[4] = {pose_i, sb_i, pose_j, sb_j};
  Vector9d r = Vector9d::Constant(std::numeric_limits<double>::quiet_NaN());
  if (pre_) rawResidual(params, &r, nullptr);
  return r;
}

}  // namespace rtfgo

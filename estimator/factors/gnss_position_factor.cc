#include "estimator/factors/gnss_position_factor.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <cassert>
#include <cmath>
#include <utility>

#include "estimator/math/so3.h"

namespace rtfgo {

bool whiteningFromCovariance(const Eigen::Matrix3d& cov, Eigen::Matrix3d* W) {
  if (!cov.allFinite()) return false;
  const double scale = cov.cwiseAbs().maxCoeff();
  if (!(scale > 0.0)) return false;
  if ((cov - cov.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale) return false;
  const Eigen::LLT<Eigen::Matrix3d> llt(0.5 * (cov + cov.transpose()));
  if (llt.info() != Eigen::Success) return false;
  const Eigen::Matrix3d C = llt.matrixL();
  // Σ = C Cᵀ  →  Σ⁻¹ = C⁻ᵀ C⁻¹, so W = C⁻¹ whitens: Cov(W e) = I.
  const Eigen::Matrix3d C_inv = C.triangularView<Eigen::Lower>().solve(Eigen::Matrix3d::Identity());
  if (!C_inv.allFinite()) return false;
  *W = C_inv;
  return true;
}

GnssPositionFactor::GnssPositionFactor(const Eigen::Vector3d& z_w,
                                       const Eigen::Matrix3d& cov_w_m2,
                                       const Eigen::Vector3d& l_b_ant)
    : z_w_(z_w), W_(Eigen::Matrix3d::Zero()), l_b_ant_(l_b_ant) {
  const bool ok = whiteningFromCovariance(cov_w_m2, &W_);
  assert(ok && "GnssPositionFactor: covariance must be SPD (use create() for bad data)");
  (void)ok;
}

Result<std::unique_ptr<GnssPositionFactor>> GnssPositionFactor::create(
    const Eigen::Vector3d& z_w, const Eigen::Matrix3d& cov_w_m2, const Eigen::Vector3d& l_b_ant) {
  Eigen::Matrix3d W;
  if (!z_w.allFinite() || !l_b_ant.allFinite()) {
    return Status(StatusCode::kInvalidArgument, "GNSS position factor: non-finite fix or lever arm");
  }
  if (!whiteningFromCovariance(cov_w_m2, &W)) {
    return Status(StatusCode::kInvalidArgument,
                  "GNSS position factor: covariance is not symmetric positive definite");
  }
  return std::make_unique<GnssPositionFactor>(z_w, cov_w_m2, l_b_ant);
}

Eigen::Vector3d GnssPositionFactor::whitenedResidual(const double* pose) const {
  const Eigen::Map<const Eigen::Vector3d> p_w_b(pose);
  const Eigen::Map<const Eigen::Quaterniond> q_w_b(pose + 3);
  return W_ * (p_w_b + q_w_b * l_b_ant_ - z_w_);
}

bool GnssPositionFactor::Evaluate(double const* const* parameters, double* residuals,
                                  double** jacobians) const {
  const double* pose = parameters[0];
  const Eigen::Map<const Eigen::Quaterniond> q_w_b(pose + 3);
  Eigen::Map<Eigen::Vector3d> r(residuals);
  r = whitenedResidual(pose);
  if (jacobians != nullptr && jacobians[0] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 3, kPoseSize, Eigen::RowMajor>> J(jacobians[0]);
    const Eigen::Matrix3d R_w_b = q_w_b.toRotationMatrix();
    J.block<3, 3>(0, 0) = W_;                                      // J_r_δp
    J.block<3, 3>(0, 3) = -W_ * R_w_b * so3::hat(l_b_ant_);        // J_r_δθ
    J.col(6).setZero();                                            // lifted
  }
  return true;
}

GnssPositionLeverFactor::GnssPositionLeverFactor(const Eigen::Vector3d& z_w, const Eigen::Matrix3d& cov_w_m2)
    : z_w_(z_w), W_(Eigen::Matrix3d::Zero()) {
  const bool ok = z_w.allFinite() && whiteningFromCovariance(cov_w_m2, &W_);
  assert(ok && "GnssPositionLeverFactor: finite fix and SPD covariance required");
  (void)ok;
}

bool GnssPositionLeverFactor::Evaluate(double const* const* parameters, double* residuals,
                                       double** jacobians) const {
  const Eigen::Map<const Eigen::Vector3d> p_w_b(parameters[0]);
  const Eigen::Map<const Eigen::Quaterniond> q_w_b(parameters[0] + 3);
  const Eigen::Vector3d l_b_ant = Eigen::Map<const Eigen::Vector3d>(parameters[1]);
  const Eigen::Matrix3d R_w_b = q_w_b.toRotationMatrix();
  Eigen::Map<Eigen::Vector3d> r(residuals);
  r = W_ * (p_w_b + R_w_b * l_b_ant - z_w_);
  if (jacobians == nullptr) return true;
  if (jacobians[0] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 3, kPoseSize, Eigen::RowMajor>> J(jacobians[0]);
    J.block<3, 3>(0, 0) = W_;                                // J_r_δp
    J.block<3, 3>(0, 3) = -W_ * R_w_b * so3::hat(l_b_ant);   // J_r_δθ
    J.col(6).setZero();                                      // lifted
  }
  if (jacobians[1] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 3, kLeverArmSize, Eigen::RowMajor>> J(jacobians[1]);
    J = W_ * R_w_b;                                          // J_r_l
  }
  return true;
}

GnssPositionTimeOffsetFactor::GnssPositionTimeOffsetFactor(const Eigen::Vector3d& z_w, const Eigen::Matrix3d& cov_w_m2,
                                                           const Eigen::Vector3d& w_b_radps, bool estimate_time_offset,
                                                           double t_d_s, bool estimate_lever_arm,
                                                           const Eigen::Vector3d& l_b_ant)
    : z_w_(z_w),
      W_(Eigen::Matrix3d::Zero()),
      w_b_(w_b_radps),
      estimate_time_offset_(estimate_time_offset),
      estimate_lever_arm_(estimate_lever_arm),
      t_d_s_(t_d_s),
      l_b_ant_(l_b_ant) {
  const bool ok = z_w.allFinite() && w_b_radps.allFinite() && std::isfinite(t_d_s) && l_b_ant.allFinite() &&
                  whiteningFromCovariance(cov_w_m2, &W_);
  assert(ok && "GnssPositionTimeOffsetFactor: finite inputs and SPD covariance required");
  (void)ok;
  set_num_residuals(3);
  mutable_parameter_block_sizes()->push_back(kPoseSize);
  mutable_parameter_block_sizes()->push_back(kSpeedBiasSize);
  if (estimate_time_offset_) mutable_parameter_block_sizes()->push_back(kTimeOffsetSize);
  if (estimate_lever_arm_) mutable_parameter_block_sizes()->push_back(kLeverArmSize);
}

bool GnssPositionTimeOffsetFactor::Evaluate(double const* const* parameters, double* residuals,
                                            double** jacobians) const {
  const Eigen::Map<const Eigen::Vector3d> p_w_b(parameters[0]);
  const Eigen::Map<const Eigen::Quaterniond> q_w_b(parameters[0] + 3);
  const Eigen::Map<const Eigen::Vector3d> v_w(parameters[1]);
  int k = 2;
  const int k_td = estimate_time_offset_ ? k++ : -1;
  const int k_lever = estimate_lever_arm_ ? k++ : -1;
  const double t_d = k_td >= 0 ? parameters[k_td][0] : t_d_s_;
  const Eigen::Vector3d l = k_lever >= 0 ? Eigen::Vector3d(Eigen::Map<const Eigen::Vector3d>(parameters[k_lever])) : l_b_ant_;
  const Eigen::Matrix3d R_w_b = q_w_b.toRotationMatrix();
  const Eigen::Vector3d w_x_l = w_b_.cross(l);
  const Eigen::Vector3d v_ant_w = v_w + R_w_b * w_x_l;
  Eigen::Map<Eigen::Vector3d> r(residuals);
  r = W_ * (p_w_b + R_w_b * l + t_d * v_ant_w - z_w_);
  if (jacobians == nullptr) return true;
  if (jacobians[0] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 3, kPoseSize, Eigen::RowMajor>> J(jacobians[0]);
    J.block<3, 3>(0, 0) = W_;                                                        // J_r_δp
    J.block<3, 3>(0, 3) = -W_ * R_w_b * (so3::hat(l) + t_d * so3::hat(w_x_l));       // J_r_δθ
    J.col(6).setZero();                                                              // lifted
  }
  if (jacobians[1] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 3, kSpeedBiasSize, Eigen::RowMajor>> J(jacobians[1]);
    J.setZero();
    J.block<3, 3>(0, 0) = t_d * W_;                                                  // J_r_δv (biases: 0)
  }
  if (k_td >= 0 && jacobians[k_td] != nullptr) {
    Eigen::Map<Eigen::Vector3d> J(jacobians[k_td]);
    J = W_ * v_ant_w;                                                                // J_r_t_d
  }
  if (k_lever >= 0 && jacobians[k_lever] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 3, kLeverArmSize, Eigen::RowMajor>> J(jacobians[k_lever]);
    J = W_ * R_w_b * (Eigen::Matrix3d::Identity() + t_d * so3::hat(w_b_));          // J_r_l
  }
  return true;
}

}  // namespace rtfgo

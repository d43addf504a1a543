#include "estimator/factors/gnss_position_factor.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <cassert>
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

}  // namespace rtfgo

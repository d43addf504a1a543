#include "estimator/factors/range_rate_factor.h"

#include <Eigen/Geometry>
#include <cassert>
#include <cmath>

#include "estimator/factors/pseudorange_factor.h"
#include "estimator/math/so3.h"

namespace rtfgo {

RangeRateFactor::RangeRateFactor(std::vector<RangeRateRow> rows, const Eigen::Vector3d& l_b_ant_m,
                                 const Eigen::Vector3d& w_b_radps)
    : rows_(std::move(rows)), l_b_ant_m_(l_b_ant_m), u_b_mps_(w_b_radps.cross(l_b_ant_m)),
      w_(Eigen::VectorXd::Ones(static_cast<int>(rows_.size()))) {
  setSatelliteWeights(w_);
  assert(Q2t_.rows() > 0 && "RangeRateFactor: needs two satellites (use create() for data that may be bad)");
  set_num_residuals(static_cast<int>(Q2t_.rows()));
  mutable_parameter_block_sizes()->push_back(kPoseSize);
  mutable_parameter_block_sizes()->push_back(kSpeedBiasSize);
}

void RangeRateFactor::setSatelliteWeights(const Eigen::VectorXd& w) {
  const int n = static_cast<int>(rows_.size());
  w_ = w.cwiseMax(1e-3).cwiseMin(1.0);
  Eigen::VectorXd inv_sigma(n);
  for (int i = 0; i < n; ++i) inv_sigma(i) = w_(i) / rows_[i].sigma_mps;
  Q2t_ = clockNullSpace(std::vector<int>(n, 0), inv_sigma).transpose();
}

Eigen::VectorXd RangeRateFactor::satelliteResiduals(const double* pose, const double* speed_bias) const {
  const Eigen::Map<const Eigen::Vector3d> p_w_b(pose);
  const Eigen::Map<const Eigen::Quaterniond> q_w_b(pose + 3);
  const Eigen::Map<const Eigen::Vector3d> v_w(speed_bias);
  const Eigen::Vector3d p_ant = p_w_b + q_w_b * l_b_ant_m_;
  const Eigen::Vector3d v_ant = v_w + q_w_b * u_b_mps_;
  const int n = static_cast<int>(rows_.size());
  Eigen::VectorXd e(n);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d u = (rows_[i].p_w_sat_m - p_ant).normalized();
    e(i) = w_(i) * (rows_[i].y_mps - u.dot(rows_[i].v_w_sat_mps - v_ant)) / rows_[i].sigma_mps;
  }
  return (Q2t_.transpose() * (Q2t_ * e)).cwiseQuotient(w_);
}

Result<std::unique_ptr<RangeRateFactor>> RangeRateFactor::create(std::vector<RangeRateRow> rows,
                                                                 const Eigen::Vector3d& l_b_ant_m,
                                                                 const Eigen::Vector3d& w_b_radps) {
  if (!l_b_ant_m.allFinite() || !w_b_radps.allFinite()) {
    return Status(StatusCode::kInvalidArgument, "range-rate factor: non-finite lever arm or rate");
  }
  for (const RangeRateRow& r : rows) {
    if (!r.p_w_sat_m.allFinite() || !r.v_w_sat_mps.allFinite() || !std::isfinite(r.y_mps) || !(r.sigma_mps > 0.0) ||
        !std::isfinite(r.sigma_mps)) {
      return Status(StatusCode::kInvalidArgument, "range-rate factor: a satellite row is not finite or has sigma <= 0");
    }
  }
  if (rows.size() < 2) return Status(StatusCode::kInvalidArgument, "range-rate factor: needs two satellites");
  return std::make_unique<RangeRateFactor>(std::move(rows), l_b_ant_m, w_b_radps);
}

bool RangeRateFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const Eigen::Map<const Eigen::Vector3d> p_w_b(parameters[0]);
  const Eigen::Map<const Eigen::Quaterniond> q_w_b(parameters[0] + 3);
  const Eigen::Map<const Eigen::Vector3d> v_w(parameters[1]);
  const Eigen::Matrix3d R_w_b = q_w_b.toRotationMatrix();
  const Eigen::Vector3d p_ant = p_w_b + R_w_b * l_b_ant_m_;
  const Eigen::Vector3d v_ant = v_w + R_w_b * u_b_mps_;
  const int n = static_cast<int>(rows_.size());
  Eigen::VectorXd e(n);
  Eigen::MatrixXd J_e_p(n, 3), J_e_v(n, 3);  // ∂e/∂p_ant, ∂e/∂v_ant
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d d = rows_[i].p_w_sat_m - p_ant;
    const double rho = d.norm();
    if (!(rho > 0.0)) return false;
    const Eigen::Vector3d u = d / rho;
    const Eigen::Vector3d dv = rows_[i].v_w_sat_mps - v_ant;
    const double s = rows_[i].sigma_mps / w_(i);
    e(i) = (rows_[i].y_mps - u.dot(dv)) / s;
    // u·Δv with ∂u/∂p_ant = −(I − u uᵀ)/ρ and ∂Δv/∂v_ant = −I.
    J_e_p.row(i) = (dv - u * u.dot(dv)).transpose() / (rho * s);
    J_e_v.row(i) = u.transpose() / s;
  }
  const int m = static_cast<int>(Q2t_.rows());
  Eigen::Map<Eigen::VectorXd>(residuals, m) = Q2t_ * e;
  if (jacobians == nullptr) return true;
  const Eigen::MatrixXd J_r_p = Q2t_ * J_e_p;  // w.r.t. the antenna position
  const Eigen::MatrixXd J_r_v = Q2t_ * J_e_v;  // w.r.t. the antenna velocity
  if (jacobians[0] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, kPoseSize, Eigen::RowMajor>> J(jacobians[0], m, kPoseSize);
    J.setZero();
    J.leftCols<3>() = J_r_p;
    // p_ant = p + R l and v_ant = v + R u_b: ∂/∂δθ = −R hat(l), −R hat(u_b).
    J.middleCols<3>(3) = -J_r_p * R_w_b * so3::hat(l_b_ant_m_) - J_r_v * R_w_b * so3::hat(u_b_mps_);
  }
  if (jacobians[1] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, kSpeedBiasSize, Eigen::RowMajor>> J(jacobians[1], m,
                                                                                          kSpeedBiasSize);
    J.setZero();  // biases: 0 (ω fixed)
    J.leftCols<3>() = J_r_v;
  }
  return true;
}

}  // namespace rtfgo

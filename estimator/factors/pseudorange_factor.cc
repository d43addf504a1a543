#include "estimator/factors/pseudorange_factor.h"

#include <Eigen/Geometry>
#include <Eigen/QR>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <set>

#include "estimator/math/so3.h"

namespace rtfgo {

Eigen::MatrixXd clockNullSpace(const std::vector<int>& groups, const Eigen::VectorXd& inv_sigma) {
  const int n = static_cast<int>(groups.size());
  std::vector<int> used(groups.begin(), groups.end());
  std::sort(used.begin(), used.end());
  used.erase(std::unique(used.begin(), used.end()), used.end());
  const int k = static_cast<int>(used.size());
  if (n - k <= 0) return Eigen::MatrixXd(n, 0);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, k);
  for (int i = 0; i < n; ++i) {
    const int col = static_cast<int>(std::lower_bound(used.begin(), used.end(), groups[i]) - used.begin());
    A(i, col) = inv_sigma(i);
  }
  // A has full column rank (disjoint non-empty supports): the last n − k columns of the
  // Householder Q span the orthogonal complement of its range.
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(A);
  const Eigen::MatrixXd Q = qr.householderQ() * Eigen::MatrixXd::Identity(n, n);
  return Q.rightCols(n - k);
}

int PseudorangeFactor::residualCount(const std::vector<PseudorangeRow>& rows) {
  std::set<int> groups;
  for (const PseudorangeRow& r : rows) groups.insert(r.clock_group);
  return static_cast<int>(rows.size()) - static_cast<int>(groups.size());
}

PseudorangeFactor::PseudorangeFactor(std::vector<PseudorangeRow> rows, const Eigen::Vector3d& l_b_ant_m)
    : rows_(std::move(rows)), l_b_ant_m_(l_b_ant_m), w_(Eigen::VectorXd::Ones(static_cast<int>(rows_.size()))) {
  setSatelliteWeights(w_);
  assert(Q2t_.rows() > 0 && "PseudorangeFactor: no residual (use create() for data that may be bad)");
  set_num_residuals(static_cast<int>(Q2t_.rows()));
  mutable_parameter_block_sizes()->push_back(kPoseSize);
}

void PseudorangeFactor::setSatelliteWeights(const Eigen::VectorXd& w) {
  const int n = static_cast<int>(rows_.size());
  w_ = w.cwiseMax(1e-3).cwiseMin(1.0);
  std::vector<int> groups(n);
  Eigen::VectorXd inv_sigma(n);
  for (int i = 0; i < n; ++i) {
    groups[i] = rows_[i].clock_group;
    inv_sigma(i) = w_(i) / rows_[i].sigma_m;
  }
  Q2t_ = clockNullSpace(groups, inv_sigma).transpose();
}

Result<std::unique_ptr<PseudorangeFactor>> PseudorangeFactor::create(std::vector<PseudorangeRow> rows,
                                                                     const Eigen::Vector3d& l_b_ant_m) {
  if (!l_b_ant_m.allFinite()) return Status(StatusCode::kInvalidArgument, "pseudorange factor: non-finite lever arm");
  for (const PseudorangeRow& r : rows) {
    if (!r.p_w_sat_m.allFinite() || !std::isfinite(r.y_m) || !(r.sigma_m > 0.0) || !std::isfinite(r.sigma_m) ||
        r.clock_group < 0) {
      return Status(StatusCode::kInvalidArgument,
                    "pseudorange factor: a satellite row is not finite, has sigma <= 0 or a negative clock group");
    }
  }
  if (residualCount(rows) <= 0) {
    return Status(StatusCode::kInvalidArgument,
                  "pseudorange factor: no constellation has two satellites (every row is absorbed by a clock)");
  }
  return std::make_unique<PseudorangeFactor>(std::move(rows), l_b_ant_m);
}

namespace {

// The antenna position p_w_b + R_w_b l_b (and R_w_b).
Eigen::Vector3d antenna(const double* pose, const Eigen::Vector3d& l_b, Eigen::Matrix3d* R_w_b) {
  const Eigen::Map<const Eigen::Vector3d> p_w_b(pose);
  const Eigen::Map<const Eigen::Quaterniond> q_w_b(pose + 3);
  *R_w_b = q_w_b.toRotationMatrix();
  return p_w_b + *R_w_b * l_b;
}

}  // namespace

bool PseudorangeFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  Eigen::Matrix3d R_w_b;
  const Eigen::Vector3d p_ant = antenna(parameters[0], l_b_ant_m_, &R_w_b);
  const int n = static_cast<int>(rows_.size());
  Eigen::VectorXd e(n);
  Eigen::MatrixXd U(n, 3);  // ∂e/∂p_ant
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d d = rows_[i].p_w_sat_m - p_ant;
    const double rho = d.norm();
    if (!(rho > 0.0)) return false;
    e(i) = w_(i) * (rows_[i].y_m - rho) / rows_[i].sigma_m;
    U.row(i) = w_(i) * d.transpose() / (rho * rows_[i].sigma_m);
  }
  const int m = static_cast<int>(Q2t_.rows());
  Eigen::Map<Eigen::VectorXd>(residuals, m) = Q2t_ * e;
  if (jacobians != nullptr && jacobians[0] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, kPoseSize, Eigen::RowMajor>> J(jacobians[0], m, kPoseSize);
    const Eigen::MatrixXd J_r_p = Q2t_ * U;
    J.setZero();  // lifted column 7: 0 (state_layout.h)
    J.leftCols<3>() = J_r_p;
    J.middleCols<3>(3) = -J_r_p * R_w_b * so3::hat(l_b_ant_m_);
  }
  return true;
}

Eigen::VectorXd PseudorangeFactor::satelliteResiduals(const double* pose) const {
  Eigen::Matrix3d R_w_b;
  const Eigen::Vector3d p_ant = antenna(pose, l_b_ant_m_, &R_w_b);
  const int n = static_cast<int>(rows_.size());
  Eigen::VectorXd e(n);
  for (int i = 0; i < n; ++i) e(i) = w_(i) * (rows_[i].y_m - (rows_[i].p_w_sat_m - p_ant).norm()) / rows_[i].sigma_m;
  // e − A ĉ is the projection of e onto the complement: Q₂ Q₂ᵀ e.
  return (Q2t_.transpose() * (Q2t_ * e)).cwiseQuotient(w_);
}

}  // namespace rtfgo

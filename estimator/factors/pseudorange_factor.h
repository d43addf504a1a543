// Tightly coupled GNSS: the code pseudoranges of one epoch as one factor on the node's
// pose, with the receiver clock of each constellation profiled out.
//
// Model of satellite i (corrected as in gnss/satellite_measurement.h, world frame w):
//   y_i = |p_w_sat_i − p_w_ant| + c·dt_rx(g_i) + ε_i,   p_w_ant = p_w_b + R_w_b l_b_ant,
// ε_i ~ N(0, σ_i²), g_i the clock group (one receiver clock bias per constellation).
// The clock biases are nuisance parameters that change every epoch (u-blox receivers
// steer their clock in millisecond jumps; a random walk on them would have to be wide
// enough to be no constraint). Eliminating them exactly, rather than carrying them as
// states, keeps the node's 15-dim tangent (state_layout.h) and the block-tridiagonal
// chain solver: with e = W(y − ρ(x)), W = diag(1/σ_i), A = W G (G the n×k
// satellite-to-group incidence) and Q₂ an orthonormal basis of the complement of A's
// range (QR of A),
//   min_c ½|e − A c|² = ½|Q₂ᵀ e|²,
// so r = Q₂ᵀ e (n − k rows) is the profile likelihood of the epoch: a least-squares
// solution with explicit clock states is reproduced exactly (Golub & Van Loan §5.3
// "variable projection" for a linear nuisance; the same elimination as between-
// satellite single differences, with the correlation of the differences whitened).
// A constellation with one satellite adds no row (its clock absorbs it); two
// satellites of one constellation give one row: information where no fix exists.
// Jacobians (right perturbation): ∂e_i/∂p_ant = u_iᵀ/σ_i (u_i the unit vector
// antenna → satellite), ∂p_ant/∂δp = I, ∂p_ant/∂δθ = −R_w_b hat(l_b_ant).
#pragma once

#include <ceres/cost_function.h>

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "estimator/state_layout.h"
#include "rtfgo/status.h"

namespace rtfgo {

// One satellite's corrected pseudorange in the world frame.
struct PseudorangeRow {
  Eigen::Vector3d p_w_sat_m = Eigen::Vector3d::Zero();  // satellite at transmit time, world frame, m
  double y_m = 0.0;                                     // pseudorange − sagnac + c·dt_sat − iono − tropo, m
  double sigma_m = 3.0;                                 // σ of y, m
  int clock_group = 0;                                  // receiver clock index, 0 .. num_groups−1
};

// Orthonormal basis (n × (n − k)) of the complement of range(W G): the rows left once
// the k clock columns are profiled out. k counts only groups that have a satellite.
// Empty (0 columns) when no group has two satellites.
Eigen::MatrixXd clockNullSpace(const std::vector<int>& groups, const Eigen::VectorXd& inv_sigma);

class PseudorangeFactor : public ceres::CostFunction {
 public:
  // Caller guarantees finite rows, σ > 0, groups >= 0 and at least one residual
  // (residualCount(rows) > 0); use create() for data that may be bad.
  PseudorangeFactor(std::vector<PseudorangeRow> rows, const Eigen::Vector3d& l_b_ant_m);
  static Result<std::unique_ptr<PseudorangeFactor>> create(std::vector<PseudorangeRow> rows,
                                                           const Eigen::Vector3d& l_b_ant_m);
  // Residual rows the satellites give: n minus the number of clock groups they use.
  static int residualCount(const std::vector<PseudorangeRow>& rows);

  // parameters = {pose[7]}.
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

  // Whitened, clock-free residuals of each satellite at a pose (e − A ĉ with ĉ the
  // weighted least-squares clocks), divided by the satellite's weight: per-satellite
  // diagnostics and the robust reweighting's input, 1.
  Eigen::VectorXd satelliteResiduals(const double* pose) const;
  // Variance of each of those residuals for unit whitened noise, clocks removed
  // (diag(Q₂Q₂ᵀ) ÷ w²), 1: the normaliser of a per-satellite test.
  Eigen::VectorXd satelliteResidualVariance() const {
    return (Q2t_.transpose() * Q2t_).diagonal().cwiseQuotient(w_.cwiseAbs2());
  }
  // Per-satellite weights w_i in (0, 1] on the whitened errors (e_i → w_i e_i, the
  // clocks profiled out with the weighted columns): the robust loss of each
  // satellite as iteratively reweighted least squares across the smoother's updates
  // (smoother_factors.cc). The residual count does not change.
  void setSatelliteWeights(const Eigen::VectorXd& w);
  const Eigen::VectorXd& satelliteWeights() const { return w_; }
  const std::vector<PseudorangeRow>& rows() const { return rows_; }

 private:
  std::vector<PseudorangeRow> rows_;
  Eigen::Vector3d l_b_ant_m_;
  Eigen::VectorXd w_;    // per-satellite weights, 1
  Eigen::MatrixXd Q2t_;  // (n − k) × n
};

}  // namespace rtfgo

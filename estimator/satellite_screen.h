// Per-satellite χ² screening of one epoch's tightly coupled measurements against the
// IMU prediction, before any of them reaches the window (and so before anything is
// marginalized with them).
//
// Input: the whitened innovations e (e_i = (y_i − h_i(x̂))/σ_i), their Jacobian H
// w.r.t. the 15-dim error state, each satellite's clock group and 1/σ_i (the clock
// enters e_i as c/σ_i) and the predicted
// covariance P. The receiver clock of each group is unknown, so the innovations are
// judged after it is profiled out (factors/pseudorange_factor.h): ν = Q₂ᵀ e, Q₂ the
// orthonormal complement of the clock columns, with covariance S = Q₂ᵀ(I + H P Hᵀ)Q₂.
// Each satellite gets Baarda's w-test statistic (the normalised projection of ν on
// that satellite's fault direction through S⁻¹, N(0, 1) without a fault): with the
// full S a large common prediction error does not hide one satellite that disagrees
// with the rest. The worst beyond the gate is excluded and the rest judged again
// (fault detection and exclusion) while at least one row remains. A satellite alone in its group gives no row and is
// dropped (its clock absorbs it).
#pragma once

#include <Eigen/Core>
#include <vector>

namespace rtfgo {

struct SatelliteScreenResult {
  std::vector<bool> keep;       // per satellite
  int excluded = 0;             // by the test (not counting lone satellites)
  double max_normalized = 0.0;  // largest |w| (the w-test statistic) among the kept, 1
  double nis = 0.0;             // νᵀS⁻¹ν of the kept (χ² with their row count), 1
};

SatelliteScreenResult screenSatellites(const Eigen::VectorXd& e, const Eigen::MatrixXd& H,
                                       const std::vector<int>& groups, const Eigen::VectorXd& inv_sigma,
                                       const Eigen::MatrixXd& P, double gate_sigma);

}  // namespace rtfgo

// Tightly coupled GNSS: the Doppler range rates of one epoch as one factor on the
// node's pose and velocity, with the receiver clock drift profiled out.
//
// Model of satellite i (gnss/satellite_measurement.h, world frame w, Earth-fixed):
//   ẏ_i = u_i · (v_w_sat_i − v_w_ant) + c·ḋt_rx + ε̇_i,
//   v_w_ant = v_w + R_w_b (ω_b × l_b_ant),  u_i = (p_w_sat_i − p_w_ant)/|·|,
// ẏ_i = −λ D_i − Sagnac rate + c·ḋt_sat_i. One oscillator drives every constellation, so one drift
// for all satellites; it is eliminated as the clock biases are in pseudorange_factor.h
// (r = Q₂ᵀ e, Q₂ the complement of W·1), exact for a drift free at every epoch.
// ω_b (measured rate − gyro bias at factor creation) is held fixed, as in
// gnss_velocity_factor.h.
// Jacobians (right perturbation), e_i = (ẏ_i − u_i·Δv_i)/σ_i, Δv_i = v_sat_i − v_ant:
//   ∂e_i/∂v_w   = u_iᵀ/σ_i
//   ∂e_i/∂p_ant = Δv_iᵀ (I − u_i u_iᵀ) / (ρ_i σ_i)        (the line of sight turns)
//   ∂e_i/∂δθ    = ∂e_i/∂p_ant (−R hat(l)) + ∂e_i/∂v_ant (−R hat(ω × l)),
// with ∂e_i/∂v_ant = u_iᵀ/σ_i = ∂e_i/∂v_w.
#pragma once

#include <ceres/cost_function.h>

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "estimator/state_layout.h"
#include "rtfgo/status.h"

namespace rtfgo {

struct RangeRateRow {
  Eigen::Vector3d p_w_sat_m = Eigen::Vector3d::Zero();    // satellite at transmit time, world frame, m
  Eigen::Vector3d v_w_sat_mps = Eigen::Vector3d::Zero();  // its Earth-fixed velocity, world frame, m/s
  double y_mps = 0.0;                                     // −λ D − Sagnac rate + c·ḋt_sat, m/s
  double sigma_mps = 0.1;                                 // σ of y, m/s
};

class RangeRateFactor : public ceres::CostFunction {
 public:
  // Caller guarantees finite rows, σ > 0 and at least two rows; use create() for data
  // that may be bad.
  RangeRateFactor(std::vector<RangeRateRow> rows, const Eigen::Vector3d& l_b_ant_m, const Eigen::Vector3d& w_b_radps);
  static Result<std::unique_ptr<RangeRateFactor>> create(std::vector<RangeRateRow> rows,
                                                         const Eigen::Vector3d& l_b_ant_m,
                                                         const Eigen::Vector3d& w_b_radps);

  // parameters = {pose[7], speed_bias[9]}.
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  const std::vector<RangeRateRow>& rows() const { return rows_; }
  // As PseudorangeFactor: drift-free residuals per satellite (÷ weight), and weights.
  Eigen::VectorXd satelliteResiduals(const double* pose, const double* speed_bias) const;
  void setSatelliteWeights(const Eigen::VectorXd& w);

 private:
  std::vector<RangeRateRow> rows_;
  Eigen::Vector3d l_b_ant_m_;
  Eigen::Vector3d u_b_mps_;  // ω_b × l_b_ant
  Eigen::VectorXd w_;        // per-satellite weights, 1
  Eigen::MatrixXd Q2t_;      // (n − 1) × n
};

}  // namespace rtfgo

// Bias random-walk factor; see bias_factor.h.
#include "estimator/factors/bias_factor.h"

#include <Eigen/Core>
#include <cmath>

#include "estimator/state_layout.h"

namespace rtfgo {

BiasRandomWalkFactor::BiasRandomWalkFactor(double dt_s, const ImuNoise& noise) {
  const bool dt_ok = dt_s > 0.0 && std::isfinite(dt_s);
  const double tau_s = noise.bias_tau_s;
  // Variance of the driving noise over dt, per unit density²: dt (random walk),
  // τ/2 (1 − φ²) (Gauss–Markov; -expm1 keeps it exact for dt << τ).
  double var_per_q2 = 0.0;
  if (dt_ok && tau_s > 0.0 && std::isfinite(tau_s)) {
    phi_ = std::exp(-dt_s / tau_s);
    var_per_q2 = 0.5 * tau_s * -std::expm1(-2.0 * dt_s / tau_s);
  } else if (dt_ok && tau_s == 0.0) {
    var_per_q2 = dt_s;
  }
  const double sqrt_var = std::sqrt(var_per_q2);
  sigma_a_ = noise.accel_bias_rw_mps3_sqrthz * sqrt_var;
  sigma_g_ = noise.gyro_bias_rw_radps2_sqrthz * sqrt_var;
  valid_ = std::isfinite(sigma_a_) && std::isfinite(sigma_g_) && sigma_a_ > 0.0 && sigma_g_ > 0.0;
  if (valid_) {
    inv_sigma_a_ = 1.0 / sigma_a_;
    inv_sigma_g_ = 1.0 / sigma_g_;
  }
}

bool BiasRandomWalkFactor::Evaluate(double const* const* parameters, double* residuals,
                                    double** jacobians) const {
  if (!valid_) return false;
  using Eigen::Map;
  using Eigen::Vector3d;
  const double* sb_i = parameters[0];
  const double* sb_j = parameters[1];
  Map<Vector3d>{residuals} = inv_sigma_a_ * (Map<const Vector3d>(sb_j + 3) - phi_ * Map<const Vector3d>(sb_i + 3));
  Map<Vector3d>{residuals + 3} = inv_sigma_g_ * (Map<const Vector3d>(sb_j + 6) - phi_ * Map<const Vector3d>(sb_i + 6));
  if (!Map<const Eigen::Matrix<double, 6, 1>>(residuals).allFinite()) return false;
  if (jacobians == nullptr) return true;

  // ∂r/∂[v, b_a, b_g]: zero for v; −φI/σ (i) and I/σ (j) on the bias blocks.
  using RowMajor69 = Eigen::Matrix<double, 6, kSpeedBiasSize, Eigen::RowMajor>;
  const double sign[2] = {-phi_, 1.0};
  for (int k = 0; k < 2; ++k) {
    if (jacobians[k] == nullptr) continue;
    Map<RowMajor69> J(jacobians[k]);
    J.setZero();
    J.block<3, 3>(0, 3).diagonal().setConstant(sign[k] * inv_sigma_a_);
    J.block<3, 3>(3, 6).diagonal().setConstant(sign[k] * inv_sigma_g_);
  }
  return true;
}

}  // namespace rtfgo

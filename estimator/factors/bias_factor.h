// Bias evolution factor between consecutive nodes i and j.
//
// Random walk (ImuNoise::bias_tau_s = 0): ḃ = η (white, the *_bias_rw
// densities q of ImuNoise), so over dt_s b_j − b_i ~ N(0, σ² I) per axis with
// σ = q sqrt(dt_s) (Forster et al. 2017 T-RO, the bias model following eq. 45).
// First-order Gauss–Markov (bias_tau_s = τ > 0): ḃ = −b/τ + η, the same q
// driving it (steady-state sigma q sqrt(τ/2)), so b_j − φ b_i ~ N(0, σ² I) with
// φ = exp(−dt/τ), σ² = q² τ/2 (1 − φ²) (→ q² dt as τ → ∞); the bias then
// decays towards 0 between fixes, which suits a bias whose turn-on part was
// calibrated out (a large turn-on bias wants the random walk).
//
// Parameter blocks: speed_bias_i[9], speed_bias_j[9] = {v, b_a, b_g}.
// Residual (whitened) r = [(b_a_j − φ b_a_i)/σ_a, (b_g_j − φ b_g_i)/σ_g].
#pragma once

#include <ceres/sized_cost_function.h>

#include "rtfgo/options.h"

namespace rtfgo {

class BiasRandomWalkFactor : public ceres::SizedCostFunction<6, 9, 9> {
 public:
  BiasRandomWalkFactor(double dt_s, const ImuNoise& noise);

  // False for dt_s <= 0 or non-positive / non-finite densities; Evaluate()
  // then returns false.
  bool valid() const { return valid_; }
  double sigma_a() const { return sigma_a_; }  // m/s^2
  double sigma_g() const { return sigma_g_; }  // rad/s
  double phi() const { return phi_; }          // 1 for the random walk

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  double sigma_a_ = 0.0, sigma_g_ = 0.0;
  double inv_sigma_a_ = 0.0, inv_sigma_g_ = 0.0;
  double phi_ = 1.0;
  bool valid_ = false;
};

}  // namespace rtfgo

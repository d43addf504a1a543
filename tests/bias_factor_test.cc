// BiasRandomWalkFactor: residual values, sigma scaling with sqrt(dt),
// analytic vs numeric Jacobians and the guards.
#include "estimator/factors/bias_factor.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <limits>
#include <random>

#include "estimator/state_layout.h"

namespace rtfgo {
namespace {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using SpeedBias = std::array<double, kSpeedBiasSize>;
using Jac = Eigen::Matrix<double, 6, kSpeedBiasSize, Eigen::RowMajor>;

SpeedBias randomSpeedBias(std::mt19937& rng) {
  std::uniform_real_distribution<double> v(-10.0, 10.0), ba(-0.3, 0.3), bg(-0.02, 0.02);
  return {v(rng), v(rng), v(rng), ba(rng), ba(rng), ba(rng), bg(rng), bg(rng), bg(rng)};
}

Vec6 evaluate(const BiasRandomWalkFactor& f, const SpeedBias& i, const SpeedBias& j) {
  const double* params[2] = {i.data(), j.data()};
  Vec6 r;
  EXPECT_TRUE(f.Evaluate(params, r.data(), nullptr));
  return r;
}

TEST(BiasRandomWalkFactor, SigmaScalesWithSqrtDt) {
  ImuNoise noise;
  noise.accel_bias_rw_mps3_sqrthz = 2e-4;
  noise.gyro_bias_rw_radps2_sqrthz = 3e-5;
  const BiasRandomWalkFactor f1(1.0, noise), f4(4.0, noise);
  EXPECT_DOUBLE_EQ(f1.sigma_a(), 2e-4);
  EXPECT_DOUBLE_EQ(f1.sigma_g(), 3e-5);
  EXPECT_DOUBLE_EQ(f4.sigma_a(), 4e-4);
  EXPECT_DOUBLE_EQ(f4.sigma_g(), 6e-5);
}

TEST(BiasRandomWalkFactor, ResidualIsTheWhitenedBiasChange) {
  ImuNoise noise;
  const double dt = 0.5;
  const BiasRandomWalkFactor f(dt, noise);
  std::mt19937 rng(3);
  const SpeedBias i = randomSpeedBias(rng), j = randomSpeedBias(rng);
  const Vec6 r = evaluate(f, i, j);
  const double sa = noise.accel_bias_rw_mps3_sqrthz * std::sqrt(dt);
  const double sg = noise.gyro_bias_rw_radps2_sqrthz * std::sqrt(dt);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(r[k], (j[3 + k] - i[3 + k]) / sa, 1e-9 * std::abs(r[k]));
    EXPECT_NEAR(r[3 + k], (j[6 + k] - i[6 + k]) / sg, 1e-9 * std::abs(r[3 + k]));
  }
  // Equal biases (any velocities) give a zero residual.
  SpeedBias j_same = i;
  j_same[0] += 5.0;
  EXPECT_EQ(evaluate(f, i, j_same).norm(), 0.0);
}

TEST(BiasRandomWalkFactor, AnalyticJacobiansMatchNumeric) {
  for (unsigned seed : {1u, 2u, 3u}) {
    std::mt19937 rng(seed);
    const BiasRandomWalkFactor f(0.2 + 0.3 * seed, ImuNoise{});
    SpeedBias sb[2] = {randomSpeedBias(rng), randomSpeedBias(rng)};
    const double* params[2] = {sb[0].data(), sb[1].data()};
    Vec6 r;
    Jac J[2];
    double* jac[2] = {J[0].data(), J[1].data()};
    ASSERT_TRUE(f.Evaluate(params, r.data(), jac));
    for (int k = 0; k < 2; ++k) {
      Jac Jn;
      const double h = 1e-6;
      for (int c = 0; c < kSpeedBiasSize; ++c) {
        SpeedBias p[2] = {sb[0], sb[1]}, m[2] = {sb[0], sb[1]};
        p[k][c] += h;
        m[k][c] -= h;
        Jn.col(c) = (evaluate(f, p[0], p[1]) - evaluate(f, m[0], m[1])) / (2 * h);
      }
      const double scale = J[k].cwiseAbs().maxCoeff();
      EXPECT_GT(scale, 100.0);  // 1/σ is large: the Jacobian is not trivially zero
      EXPECT_LT((J[k] - Jn).cwiseAbs().maxCoeff(), 1e-6 * scale) << "block " << k << "\n"
                                                                  << J[k] << "\n\n" << Jn;
      EXPECT_EQ(J[k].leftCols(3).cwiseAbs().maxCoeff(), 0.0);  // velocity does not enter
    }
    EXPECT_EQ((J[0] + J[1]).cwiseAbs().maxCoeff(), 0.0);  // depends on b_j − b_i only
  }
}

// Gauss–Markov (ImuNoise::bias_tau_s): b_j − φ b_i whitened by
// q sqrt(τ/2 (1 − φ²)); the random walk's σ as τ → ∞; Jacobians checked numerically.
TEST(BiasRandomWalkFactor, GaussMarkovDecaysTheBiasAndMatchesTheWalkForShortSteps) {
  ImuNoise noise;
  noise.bias_tau_s = 300.0;
  const double dt = 1.0;
  const BiasRandomWalkFactor f(dt, noise);
  ASSERT_TRUE(f.valid());
  const double phi = std::exp(-dt / 300.0);
  EXPECT_DOUBLE_EQ(f.phi(), phi);
  EXPECT_NEAR(f.sigma_g(), noise.gyro_bias_rw_radps2_sqrthz * std::sqrt(150.0 * (1.0 - phi * phi)), 1e-18);
  EXPECT_NEAR(f.sigma_g() / BiasRandomWalkFactor(dt, ImuNoise{}).sigma_g(), 1.0, 2e-3);  // dt << τ: the walk's
  std::mt19937 rng(5);
  SpeedBias i = randomSpeedBias(rng), j = randomSpeedBias(rng);
  const Vec6 r = evaluate(f, i, j);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(r[k], (j[3 + k] - phi * i[3 + k]) / f.sigma_a(), 1e-9 * std::abs(r[k]));
    EXPECT_NEAR(r[3 + k], (j[6 + k] - phi * i[6 + k]) / f.sigma_g(), 1e-9 * std::abs(r[3 + k]));
  }
  // A bias that decayed as the model says leaves no residual.
  SpeedBias decayed = i;
  for (int c = 3; c < 9; ++c) decayed[c] = phi * i[c];
  EXPECT_LT(evaluate(f, i, decayed).norm(), 1e-9);

  const double* params[2] = {i.data(), j.data()};
  Vec6 r0;
  Jac J[2];
  double* jac[2] = {J[0].data(), J[1].data()};
  ASSERT_TRUE(f.Evaluate(params, r0.data(), jac));
  for (int k = 0; k < 2; ++k) {
    Jac Jn;
    const double h = 1e-6;
    for (int c = 0; c < kSpeedBiasSize; ++c) {
      SpeedBias p[2] = {i, j}, m[2] = {i, j};
      p[k][c] += h;
      m[k][c] -= h;
      Jn.col(c) = (evaluate(f, p[0], p[1]) - evaluate(f, m[0], m[1])) / (2 * h);
    }
    const double scale = J[k].cwiseAbs().maxCoeff();
    EXPECT_LT((J[k] - Jn).cwiseAbs().maxCoeff(), 1e-6 * scale) << "block " << k;
  }
  EXPECT_NEAR((J[0] + phi * J[1]).cwiseAbs().maxCoeff(), 0.0, 1e-9 * J[1].cwiseAbs().maxCoeff());

  ImuNoise bad = noise;
  bad.bias_tau_s = -1.0;
  EXPECT_FALSE(BiasRandomWalkFactor(dt, bad).valid());
}

TEST(BiasRandomWalkFactor, GuardsAgainstBadInput) {
  const ImuNoise noise;
  EXPECT_TRUE(BiasRandomWalkFactor(0.1, noise).valid());
  EXPECT_FALSE(BiasRandomWalkFactor(0.0, noise).valid());
  EXPECT_FALSE(BiasRandomWalkFactor(-1.0, noise).valid());
  EXPECT_FALSE(BiasRandomWalkFactor(std::numeric_limits<double>::quiet_NaN(), noise).valid());
  ImuNoise zero = noise;
  zero.gyro_bias_rw_radps2_sqrthz = 0.0;
  EXPECT_FALSE(BiasRandomWalkFactor(1.0, zero).valid());

  std::mt19937 rng(9);
  SpeedBias i = randomSpeedBias(rng), j = randomSpeedBias(rng);
  const double* params[2] = {i.data(), j.data()};
  Vec6 r;
  EXPECT_FALSE(BiasRandomWalkFactor(0.0, noise).Evaluate(params, r.data(), nullptr));
  const BiasRandomWalkFactor f(1.0, noise);
  EXPECT_TRUE(f.Evaluate(params, r.data(), nullptr));
  j[4] = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(f.Evaluate(params, r.data(), nullptr));
}

}  // namespace
}  // namespace rtfgo

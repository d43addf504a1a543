// Benchmarks of the unary factors, the linear prior and marginalize().
#include <benchmark/benchmark.h>
#include <ceres/loss_function.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <random>
#include <vector>

#include "estimator/factors/bias_factor.h"
#include "estimator/factors/gnss_position_factor.h"
#include "estimator/factors/gnss_velocity_factor.h"
#include "estimator/factors/motion_factors.h"
#include "estimator/factors/linear_prior_factor.h"
#include "estimator/marginalization.h"

namespace rtfgo {
namespace {

Eigen::VectorXd randomVector(std::mt19937& rng, int n, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = u(rng);
  return v;
}

Eigen::VectorXd randomPose(std::mt19937& rng) {
  const Eigen::VectorXd p = randomVector(rng, 3, 30.0);
  const Eigen::VectorXd aa = randomVector(rng, 3, 1.5);
  const Eigen::Quaterniond q(Eigen::AngleAxisd(aa.norm(), aa.normalized()));
  Eigen::VectorXd x(7);
  x << p, q.x(), q.y(), q.z(), q.w();
  return x;
}

Eigen::MatrixXd randomSqrtInfo(std::mt19937& rng, int rows, int cols) {
  Eigen::MatrixXd A = randomVector(rng, rows * cols, 1.0).reshaped(rows, cols);
  for (int i = 0; i < std::min(rows, cols); ++i) A(i, i) += 3.0;
  return A;
}

void BM_GnssPositionEvaluate(benchmark::State& state) {
  std::mt19937 rng(1);
  const Eigen::VectorXd pose = randomPose(rng);
  Eigen::Matrix3d cov;
  cov << 0.04, 0.01, 0.0, 0.01, 0.05, 0.002, 0.0, 0.002, 0.2;
  GnssPositionFactor f(randomVector(rng, 3, 30.0), cov, Eigen::Vector3d(0.3, -0.1, 1.2));
  const double* params[1] = {pose.data()};
  double r[3], J[21];
  double* jacs[1] = {J};
  for (auto _ : state) {
    f.Evaluate(params, r, jacs);
    benchmark::DoNotOptimize(r);
    benchmark::DoNotOptimize(J);
  }
}
BENCHMARK(BM_GnssPositionEvaluate);

// Evaluates a cost function with all Jacobians (buffers sized from the cost).
void evaluateLoop(benchmark::State& state, const ceres::CostFunction& f, const std::vector<Eigen::VectorXd>& x) {
  std::vector<const double*> params;
  for (const Eigen::VectorXd& b : x) params.push_back(b.data());
  std::vector<double> r(f.num_residuals());
  std::vector<std::vector<double>> J;
  std::vector<double*> jacs;
  for (int size : f.parameter_block_sizes()) J.emplace_back(static_cast<std::size_t>(size * f.num_residuals()));
  for (auto& j : J) jacs.push_back(j.data());
  for (auto _ : state) {
    f.Evaluate(params.data(), r.data(), jacs.data());
    benchmark::DoNotOptimize(r.data());
    benchmark::DoNotOptimize(jacs.data());
  }
}

Eigen::VectorXd randomSpeedBias(std::mt19937& rng) {
  Eigen::VectorXd sb(9);
  sb << randomVector(rng, 3, 15.0), randomVector(rng, 3, 0.1), randomVector(rng, 3, 0.01);
  return sb;
}

void BM_GnssPositionLeverEvaluate(benchmark::State& state) {
  std::mt19937 rng(2);
  const GnssPositionLeverFactor f(randomVector(rng, 3, 30.0), Eigen::Vector3d(0.04, 0.05, 0.2).asDiagonal());
  evaluateLoop(state, f, {randomPose(rng), randomVector(rng, 3, 1.0)});
}
BENCHMARK(BM_GnssPositionLeverEvaluate);

void BM_GnssVelocityEvaluate(benchmark::State& state) {
  std::mt19937 rng(3);
  const GnssVelocityFactor f(randomVector(rng, 3, 15.0), Eigen::Vector3d(0.01, 0.01, 0.04).asDiagonal(),
                             Eigen::Vector3d(0.3, -0.1, 1.2), Eigen::Vector3d(0.01, -0.02, 0.3));
  evaluateLoop(state, f, {randomPose(rng), randomSpeedBias(rng)});
}
BENCHMARK(BM_GnssVelocityEvaluate);

void BM_BiasRandomWalkEvaluate(benchmark::State& state) {
  std::mt19937 rng(4);
  const BiasRandomWalkFactor f(1.0, ImuNoise{});
  evaluateLoop(state, f, {randomSpeedBias(rng), randomSpeedBias(rng)});
}
BENCHMARK(BM_BiasRandomWalkEvaluate);

void BM_ZeroVelocityEvaluate(benchmark::State& state) {
  std::mt19937 rng(5);
  const ZeroVelocityFactor f(0.1);
  evaluateLoop(state, f, {randomSpeedBias(rng)});
}
BENCHMARK(BM_ZeroVelocityEvaluate);

void BM_NonHolonomicEvaluate(benchmark::State& state) {
  std::mt19937 rng(6);
  const NonHolonomicFactor f(Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal(), 0.11);
  evaluateLoop(state, f, {randomPose(rng), randomSpeedBias(rng)});
}
BENCHMARK(BM_NonHolonomicEvaluate);

// A 15 x 15 prior on one node {pose, speed-bias}, evaluated with Jacobians.
void BM_LinearPriorOneNode(benchmark::State& state) {
  std::mt19937 rng(2);
  const Eigen::VectorXd x0p = randomPose(rng), x0s = randomVector(rng, 9, 3.0);
  LinearPriorFactor f({BlockKind::kPose, BlockKind::kSpeedBias}, {x0p, x0s},
                      randomSqrtInfo(rng, 15, 15), randomVector(rng, 15, 1.0));
  const Eigen::VectorXd pose = randomPose(rng), sb = randomVector(rng, 9, 3.0);
  const double* params[2] = {pose.data(), sb.data()};
  double r[15], J0[15 * 7], J1[15 * 9];
  double* jacs[2] = {J0, J1};
  for (auto _ : state) {
    f.Evaluate(params, r, jacs);
    benchmark::DoNotOptimize(r);
    benchmark::DoNotOptimize(J0);
    benchmark::DoNotOptimize(J1);
  }
}
BENCHMARK(BM_LinearPriorOneNode);

// Marginalize node k of a chain: prior on k, a 15-row binary factor k -> k+1
// (LinearPriorFactor stand-in for the IMU factor) and a Huber GNSS factor on k.
void BM_MarginalizeChainNode(benchmark::State& state) {
  std::mt19937 rng(3);
  Eigen::VectorXd pose_k = randomPose(rng), sb_k = randomVector(rng, 9, 3.0);
  Eigen::VectorXd pose_k1 = randomPose(rng), sb_k1 = randomVector(rng, 9, 3.0);
  LinearPriorFactor prior({BlockKind::kPose, BlockKind::kSpeedBias}, {randomPose(rng), randomVector(rng, 9, 3.0)},
                          randomSqrtInfo(rng, 15, 15), randomVector(rng, 15, 1.0));
  LinearPriorFactor between(
      {BlockKind::kPose, BlockKind::kSpeedBias, BlockKind::kPose, BlockKind::kSpeedBias},
      {randomPose(rng), randomVector(rng, 9, 3.0), randomPose(rng), randomVector(rng, 9, 3.0)},
      randomSqrtInfo(rng, 15, 30), randomVector(rng, 15, 1.0));
  GnssPositionFactor gnss(randomVector(rng, 3, 30.0), 0.05 * Eigen::Matrix3d::Identity(),
                          Eigen::Vector3d(0.3, -0.1, 1.2));
  ceres::HuberLoss huber(1.0);
  const std::vector<MargBlock> blocks = {{0, BlockKind::kPose, pose_k.data(), true},
                                         {0, BlockKind::kSpeedBias, sb_k.data(), true},
                                         {1, BlockKind::kPose, pose_k1.data(), false},
                                         {1, BlockKind::kSpeedBias, sb_k1.data(), false}};
  const std::vector<MargFactor> factors = {{&prior, nullptr, {0, 1}},
                                           {&between, nullptr, {0, 1, 2, 3}},
                                           {&gnss, &huber, {0}}};
  for (auto _ : state) {
    auto res = marginalize(blocks, factors);
    benchmark::DoNotOptimize(res);
    if (!res.ok()) state.SkipWithError("marginalize failed");
  }
}
BENCHMARK(BM_MarginalizeChainNode);

}  // namespace
}  // namespace rtfgo

// ChainSolver: a Levenberg-Marquardt solver specialised to the smoother's
// window, which is a chain: every factor touches one node or two consecutive
// nodes (IMU, bias random walk, unary GNSS/ZUPT/NHC, priors on the oldest
// node). The Gauss-Newton normal equations are then block tridiagonal with
// 15x15 blocks (node tangent [δp δθ δv δb_a δb_g], state_layout.h), solved in
// O(n) by block Cholesky (the Thomas recursion):
//   S_0 = D_0,  S_i = D_i − U_{i−1}ᵀ S_{i−1}⁻¹ U_{i−1},
//   y_i = −g_i − U_{i−1}ᵀ S_{i−1}⁻¹ y_{i−1},   δ_n = S_n⁻¹ y_n,
//   δ_i = S_i⁻¹ (y_i − U_i δ_{i+1}),
// with D_i, U_i the diagonal / super-diagonal blocks of JᵀJ (+ λ diag(JᵀJ)).
//
// It evaluates the same ceres::CostFunction / LossFunction objects the
// ceres::Problem holds (analytic Jacobians, pose Jacobians "lifted": the
// tangent Jacobian is the first 6 of 7 columns, state_layout.h), so the cost
// is Ceres' ½ Σ ρ(|r|²). A robust loss enters by iteratively reweighted least
// squares: r and J of a factor are scaled by √ρ'(|r|²) (Triggs' first-order
// correction without its curvature term); the fixed point is the same
// stationary point. Steps go through PoseManifold::Plus (right perturbation).
//
// Why not ceres::Solve: on a 10-node window Ceres spends ~0.5 ms per Solve,
// mostly in per-call preprocessing (program reduction, ordering, symbolic
// factorization), for one or two 150x150 block-tridiagonal solves; this
// solver does the same iterations in a few tens of microseconds. The smoother
// falls back to Ceres whenever a factor breaks the chain structure (e.g. the
// graph-wide lever-arm block) or this solver reports an unusable result.
#pragma once

#include <ceres/cost_function.h>
#include <ceres/loss_function.h>

#include <string>
#include <vector>

#include "estimator/factors/linear_prior_factor.h"

namespace rtfgo {

struct ChainBlock {
  int node = 0;                          // index in the window (0 = oldest)
  BlockKind kind = BlockKind::kPose;     // kPose or kSpeedBias
};

struct ChainFactor {
  const ceres::CostFunction* cost = nullptr;  // not owned
  const ceres::LossFunction* loss = nullptr;  // nullable, not owned
  std::vector<ChainBlock> blocks;             // in the cost's parameter order
};

struct ChainSolverOptions {
  int max_iterations = 10;            // LM iterations (successful or not)
  double function_tolerance = 1e-6;   // stop when |Δcost| / cost falls below this, 1
  double parameter_tolerance = 1e-8;  // stop when |δ| <= tol (|x| + tol) (Ceres' default), 1
  double max_time_s = 0.05;           // wall-time cap, s
  double initial_lambda = 1e-8;       // LM damping relative to diag(JᵀJ), 1 (≈ Gauss-Newton)
};

struct ChainSolverSummary {
  int iterations = 0;                 // LM iterations (successful or not)
  double initial_cost = 0.0, final_cost = 0.0;
  std::string termination;            // "CONVERGENCE", "NO_CONVERGENCE", "FAILURE", "NOT_A_CHAIN"
  bool usable = false;                // the blocks hold a valid (not worse) solution
};

// Optimizes the window in place: poses[i] (ambient 7) and speed_biases[i]
// (ambient 9) of node i. Returns usable = false (blocks untouched) when a
// factor is not a chain factor or the first evaluation fails.
ChainSolverSummary solveChain(const std::vector<double*>& poses, const std::vector<double*>& speed_biases,
                              const std::vector<ChainFactor>& factors, const ChainSolverOptions& options);

}  // namespace rtfgo

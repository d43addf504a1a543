// ChainSolver: a Levenberg-Marquardt solver specialised to the smoother's
// window, which is a chain: every factor touches one node or two consecutive
// nodes (IMU, bias random walk, unary GNSS/ZUPT/NHC, priors on the oldest
// node). The Gauss-Newton normal equations are then block tridiagonal with
// 15x15 blocks (node tangent [δp δθ δv δb_a δb_g], state_layout.h), solved in
// O(n) by block Cholesky (block_tridiagonal.h).
//
// It evaluates the same ceres::CostFunction / LossFunction objects the
// ceres::Problem holds (analytic Jacobians, pose Jacobians "lifted": the
// tangent Jacobian is the first 6 of 7 columns, state_layout.h), so the cost
// is Ceres' ½ Σ ρ(|r|²). A robust loss enters by iteratively reweighted least
// squares: r and J of a factor are scaled by √ρ'(|r|²) (Triggs' first-order
// correction without its curvature term, which is what Ceres' corrector does
// for ρ'' <= 0); the fixed point is the same stationary point. Steps go
// through PoseManifold::Plus (right perturbation). IRLS over-states the
// curvature of a factor on the linear arm of the loss, so an undamped step that
// gains clearly more than its model predicted is extrapolated along its
// direction by a one-evaluation parabolic line search (chain_solver.cc): on
// UrbanNav at a 30 s lag the worst updates take 4 iterations instead of 8.
//
// The normal equations are assembled from 3x3 sub-blocks ([δp δθ δv δb_a δb_g]
// are 3-vectors), skipping the structural zeros of the factor Jacobians (an
// IMU factor has 21 non-zero 3x3 blocks of 30), into buffers kept across
// solves (ChainSolver).
//
// Graph-wide blocks (the online lever arm, the IMU-to-GNSS time offset) touch
// factors of every node: they border the system, H = [T B; Bᵀ C] with T block
// tridiagonal and C small (G = their total size, ≤ kMaxGlobalSize), which is
// solved by the Schur complement on them: X = T⁻¹B and x₁ = −T⁻¹g by G + 1
// block-tridiagonal solves, S = C − BᵀX, δy = S⁻¹(−g_y − Bᵀx₁), δx = x₁ − Xδy
// (Golub & Van Loan §4.5 bordered systems), so the solve stays O(n).
//
// Why not ceres::Solve: on a 10-node window Ceres spends ~0.5 ms per Solve,
// mostly in per-call preprocessing (program reduction, ordering, symbolic
// factorization), for one or two 150x150 block-tridiagonal solves; this
// solver does the same iterations in a few tens of microseconds. The smoother
// falls back to Ceres whenever a factor breaks the chain structure or this
// solver reports an unusable result.
#pragma once

#include <ceres/cost_function.h>
#include <ceres/loss_function.h>

#include <memory>
#include <string>
#include <vector>

#include "estimator/factors/linear_prior_factor.h"

namespace rtfgo {

struct ChainBlock {
  int node = 0;                          // index in the window (0 = oldest); for a global block, index in `globals`
  BlockKind kind = BlockKind::kPose;     // kPose or kSpeedBias (node blocks); kLeverArm or kTimeOffset (global)
};

// A graph-wide (Euclidean) parameter block: the lever arm or the time offset.
struct ChainGlobal {
  double* data = nullptr;
  BlockKind kind = BlockKind::kTimeOffset;
};

constexpr int kMaxGlobalSize = 4;  // total tangent size of the global blocks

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
  double initial_lambda = 1e-8;       // LM damping relative to diag(H), 1 (≈ Gauss-Newton)
};

struct ChainSolverSummary {
  int iterations = 0;                 // LM iterations (successful or not)
  double initial_cost = 0.0, final_cost = 0.0;
  std::string termination;            // "CONVERGENCE", "NO_CONVERGENCE", "FAILURE", "NOT_A_CHAIN"
  bool usable = false;                // the blocks hold a valid (not worse) solution
};

// A solver with its work space (normal equations, factors, trial copies,
// factor-evaluation buffers) kept across solves: once grown to the window
// size a solve allocates nothing. Not thread-safe; one per smoother.
class ChainSolver {
 public:
  ChainSolver();
  ~ChainSolver();
  ChainSolver(const ChainSolver&) = delete;
  ChainSolver& operator=(const ChainSolver&) = delete;

  // Optimizes the window in place: poses[i] (ambient 7) and speed_biases[i]
  // (ambient 9) of node i. Returns usable = false (blocks untouched) when a
  // factor is not a chain factor or the first evaluation fails.
  ChainSolverSummary solve(const std::vector<double*>& poses, const std::vector<double*>& speed_biases,
                           const std::vector<ChainFactor>& factors, const ChainSolverOptions& options,
                           const std::vector<ChainGlobal>& globals = {});

 private:
  struct Workspace;
  std::unique_ptr<Workspace> ws_;
};

// One-shot solve (a temporary ChainSolver).
ChainSolverSummary solveChain(const std::vector<double*>& poses, const std::vector<double*>& speed_biases,
                              const std::vector<ChainFactor>& factors, const ChainSolverOptions& options,
                              const std::vector<ChainGlobal>& globals = {});

}  // namespace rtfgo

#include "estimator/chain_solver.h"

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>

#include "estimator/chain_solver_workspace.h"
#include "estimator/factors/pose_manifold.h"
#include "estimator/state_layout.h"

namespace rtfgo {

using chain_detail::isNodeBlock;
using chain_detail::Vec15;

namespace {

// Step extrapolation (ChainSolver::Workspace::extrapolate): tried when an
// undamped step gained more than kExtrapolateRatio times the model's
// prediction, at most kMaxExtrapolation times the step.
constexpr double kExtrapolateRatio = 1.2;
constexpr double kMaxExtrapolation = 4.0;

}  // namespace

void ChainSolver::Workspace::place(const std::vector<double*>& poses, const std::vector<double*>& sbs,
                                   double alpha) const {
  const PoseManifold manifold;
  for (int k = 0; k < static_cast<int>(y_save.size()); ++k) {
    for (int c = 0; c < globalSize(k); ++c) globalData(k)[c] = y_save[k][c] + alpha * dy[global_offset[k] + c];
  }
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const Vec15 d = alpha * delta[i];
    double plus[kPoseSize];
    manifold.Plus(pose_save[i].data(), d.data(), plus);
    std::copy(plus, plus + kPoseSize, poses[i]);
    Eigen::Map<Eigen::Matrix<double, kSpeedBiasSize, 1>> sb_i(sbs[i]);
    sb_i = sb_save[i] + d.tail<kSpeedBiasSize>();
  }
}

// The accepted undamped step x ⊕ δ gained more than the model predicted: the
// IRLS weights over-state the curvature of factors on the linear arm of a
// robust loss (ρ'' < 0 is dropped, as in Ceres' corrector), so the step is
// short and LM converges only linearly (UrbanNav, 30 s lag: up to 8
// iterations). Fit the cost along the step by the parabola through f(0),
// f'(0) = gᵀδ = −2p (p = predicted = −½ gᵀδ) and f(1):
//   f(α) ≈ f(0) − 2pα + cα²,  c = f(1) − f(0) + 2p,  minimum at α* = p / c,
// try α* (kMaxExtrapolation if c <= 0 or beyond) with one cost-only
// evaluation, and keep it if it is lower (a line search along the LM step
// with the same stationary points; Nocedal & Wright 2006, "Numerical
// Optimization", §3.5 quadratic interpolation). Returns the cost kept.
double ChainSolver::Workspace::extrapolate(const std::vector<double*>& poses, const std::vector<double*>& sbs,
                                           const std::vector<ChainFactor>& factors, double cost0, double cost1,
                                           double predicted) {
  const double c = cost1 - cost0 + 2.0 * predicted;
  const double alpha = c > 0.0 ? std::min(kMaxExtrapolation, predicted / c) : kMaxExtrapolation;
  if (!(alpha > 1.0)) return cost1;
  place(poses, sbs, alpha);
  double cost_alpha = 0.0;
  if (evaluate(poses, sbs, factors, &cost_alpha, false) && cost_alpha < cost1) return cost_alpha;
  place(poses, sbs, 1.0);
  return cost1;
}

ChainSolver::ChainSolver() : ws_(std::make_unique<Workspace>()) {}
ChainSolver::~ChainSolver() = default;

ChainSolverSummary ChainSolver::solve(const std::vector<double*>& poses, const std::vector<double*>& speed_biases,
                                      const std::vector<ChainFactor>& factors, const ChainSolverOptions& options,
                                      const std::vector<ChainGlobal>& globals) {
  ChainSolverSummary sum;
  const auto t0 = std::chrono::steady_clock::now();
  const int n = static_cast<int>(poses.size());
  const int n_globals = static_cast<int>(globals.size());
  Workspace& ws = *ws_;
  ws.globals = &globals;
  ws.global_offset.clear();
  ws.G = 0;
  bool ok = true;
  for (const ChainGlobal& gb : globals) {
    ok = ok && gb.data != nullptr && !isNodeBlock(gb.kind);
    ws.global_offset.push_back(ws.G);
    ws.G += tangentSize(gb.kind);
  }
  for (const ChainFactor& f : factors) {
    int lo = n, hi = -1;
    ok = ok && !f.blocks.empty();
    for (const ChainBlock& b : f.blocks) {
      if (!isNodeBlock(b.kind)) {
        ok = ok && b.node >= 0 && b.node < n_globals && globals[b.node].kind == b.kind;
        continue;
      }
      ok = ok && b.node >= 0 && b.node < n;
      lo = std::min(lo, b.node);
      hi = std::max(hi, b.node);
    }
    ok = ok && hi - lo <= 1;
  }
  if (!ok || ws.G > kMaxGlobalSize) {
    ws.G = 0;
    sum.termination = "NOT_A_CHAIN";
    return sum;
  }
  ws.resize(n);
  ws.y_save.resize(globals.size());
  double cost = 0.0;
  if (n == 0 || !ws.evaluate(poses, speed_biases, factors, &cost, true)) {
    sum.termination = "FAILURE";
    return sum;
  }
  sum.initial_cost = sum.final_cost = cost;
  sum.usable = true;
  sum.termination = "NO_CONVERGENCE";
  const PoseManifold manifold;
  double lambda = options.initial_lambda;
  double prev_decrease = 0.0;  // gain of the previous accepted step
  const std::vector<Vec15>& delta = ws.delta;
  while (sum.iterations < options.max_iterations) {
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > options.max_time_s) break;
    ++sum.iterations;
    if (!ws.linearSolve(lambda)) {
      lambda = std::max(lambda * 10.0, 1e-6);
      continue;
    }
    // The model's decrease of the step, −gᵀδ − ½ δᵀHδ ≈ −½ gᵀδ for a
    // Gauss-Newton step: when even that is below the function tolerance the
    // window has converged (saves evaluating a step that cannot matter).
    double predicted = 0.0;
    for (int i = 0; i < n; ++i) predicted -= 0.5 * ws.g[i].dot(delta[i]);
    predicted -= 0.5 * ws.gy.dot(ws.dy);
    if (predicted <= options.function_tolerance * std::max(cost, 1e-12)) {
      sum.termination = "CONVERGENCE";
      break;
    }
    // Ceres' parameter tolerance: a step this small relative to the state ends it.
    double step2 = 0.0, x2 = 0.0;
    for (int i = 0; i < n; ++i) {
      step2 += delta[i].squaredNorm();
      x2 += Eigen::Map<const Eigen::Vector3d>(poses[i]).squaredNorm() +
            Eigen::Map<const Eigen::Matrix<double, kSpeedBiasSize, 1>>(speed_biases[i]).squaredNorm();
    }
    step2 += ws.dy.squaredNorm();
    for (int k = 0; k < n_globals; ++k) {
      x2 += Eigen::Map<const Eigen::VectorXd>(globals[k].data, ws.globalSize(k)).squaredNorm();
    }
    if (std::sqrt(step2) <= options.parameter_tolerance * (std::sqrt(x2) + options.parameter_tolerance)) {
      sum.termination = "CONVERGENCE";
      break;
    }
    for (int k = 0; k < n_globals; ++k) {
      ws.y_save[k].setZero();
      for (int c = 0; c < ws.globalSize(k); ++c) {
        ws.y_save[k][c] = globals[k].data[c];
        globals[k].data[c] += ws.dy[ws.global_offset[k] + c];
      }
    }
    for (int i = 0; i < n; ++i) {
      ws.pose_save[i] = Eigen::Map<const Eigen::Matrix<double, kPoseSize, 1>>(poses[i]);
      ws.sb_save[i] = Eigen::Map<const Eigen::Matrix<double, kSpeedBiasSize, 1>>(speed_biases[i]);
      double plus[kPoseSize];
      manifold.Plus(poses[i], delta[i].data(), plus);
      std::copy(plus, plus + kPoseSize, poses[i]);
      Eigen::Map<Eigen::Matrix<double, kSpeedBiasSize, 1>> sb_i(speed_biases[i]);
      sb_i += delta[i].tail<kSpeedBiasSize>();
    }
    // Cost only first: a rejected step, or the last one, needs no Jacobians.
    double new_cost = 0.0;
    if (ws.evaluate(poses, speed_biases, factors, &new_cost, false) && new_cost <= cost) {
      const double lambda_used = lambda;
      // Relative model error of the (undamped) step, before any extrapolation.
      const double eps = std::abs((cost - new_cost) - predicted) / std::max(predicted, 1e-300);
      if (lambda_used <= 1e-6 && cost - new_cost > kExtrapolateRatio * predicted) {
        new_cost = ws.extrapolate(poses, speed_biases, factors, cost, new_cost, predicted);
      }
      const double decrease = cost - new_cost;
      cost = new_cost;
      lambda = std::max(lambda / 10.0, 1e-12);
      // Converged when the step changed little, or when the next step is
      // expected to gain less than the tolerance: after an (undamped) Gauss-
      // Newton step with relative model error ε the next one gains about ε²
      // times this one (quadratic convergence), unless the gains so far shrink
      // more slowly (linear convergence: IRLS weights, residuals nonlinear
      // beyond the Gauss-Newton model), then by their observed ratio.
      const double tol_cost = options.function_tolerance * std::max(cost, 1e-12);
      const double rate = prev_decrease > 0.0 ? decrease / prev_decrease : 0.0;
      prev_decrease = decrease;
      const bool small = decrease <= tol_cost;
      const bool next_small = lambda_used <= 1e-6 && std::max(eps * eps, rate) * decrease <= tol_cost;
      if (small || next_small) {
        sum.termination = "CONVERGENCE";
        break;
      }
      if (sum.iterations >= options.max_iterations) break;
      double c = 0.0;
      if (!ws.evaluate(poses, speed_biases, factors, &c, true)) break;  // keep the (valid, better) point
    } else {
      // Reject the step: restore and damp harder.
      for (int k = 0; k < n_globals; ++k) {
        for (int c = 0; c < ws.globalSize(k); ++c) globals[k].data[c] = ws.y_save[k][c];
      }
      for (int i = 0; i < n; ++i) {
        std::copy(ws.pose_save[i].data(), ws.pose_save[i].data() + kPoseSize, poses[i]);
        std::copy(ws.sb_save[i].data(), ws.sb_save[i].data() + kSpeedBiasSize, speed_biases[i]);
      }
      lambda = std::max(lambda * 10.0, 1e-6);
    }
  }
  sum.final_cost = cost;
  return sum;
}

ChainSolverSummary solveChain(const std::vector<double*>& poses, const std::vector<double*>& speed_biases,
                              const std::vector<ChainFactor>& factors, const ChainSolverOptions& options,
                              const std::vector<ChainGlobal>& globals) {
  ChainSolver solver;
  return solver.solve(poses, speed_biases, factors, options, globals);
}

}  // namespace rtfgo

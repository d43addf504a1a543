#include "estimator/chain_solver.h"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>

#include "estimator/block_tridiagonal.h"
#include "estimator/factors/pose_manifold.h"
#include "estimator/state_layout.h"

namespace rtfgo {

namespace {

constexpr int kN = kStateTangentSize;  // 15 per node
using Mat15 = BlockTridiagonalSolver::Block;
using Vec15 = BlockTridiagonalSolver::Vector;

// A factor's tangent Jacobian as a grid of 3x3 sub-blocks: rows in groups of 3
// (the last one zero-padded), columns [δp δθ δv δb_a δb_g] of its first node
// (q = 0..4) then of its second (q = 5..9).
constexpr int kMaxRows = 33;
constexpr int kMaxRowBlocks = kMaxRows / 3;
constexpr int kColBlocks = 2 * kN / 3;

// Step extrapolation (ChainSolver::Workspace::extrapolate): tried when an
// undamped step gained more than kExtrapolateRatio times the model's
// prediction, at most kMaxExtrapolation times the step.
constexpr double kExtrapolateRatio = 1.2;
constexpr double kMaxExtrapolation = 4.0;

// First 3-column block of a parameter block inside its node's tangent.
int firstColBlock(BlockKind kind) { return kind == BlockKind::kPose ? kIdxP / 3 : kIdxV / 3; }

bool isNodeBlock(BlockKind kind) { return kind == BlockKind::kPose || kind == BlockKind::kSpeedBias; }

using GlobalVec = Eigen::Matrix<double, kMaxGlobalSize, 1>;
using GlobalMat = Eigen::Matrix<double, kMaxGlobalSize, kMaxGlobalSize>;
using BorderBlock = Eigen::Matrix<double, kN, kMaxGlobalSize>;

}  // namespace

struct ChainSolver::Workspace {
  std::vector<Mat15> D;  // diagonal blocks of H
  std::vector<Mat15> U;  // U[i]: rows of node i, columns of node i+1
  std::vector<Vec15> g;  // gradient
  std::vector<Vec15> delta;
  // Global blocks (header): offsets in y, the border B (rows of node i, columns of
  // y), C, g_y, the step δy, and the Schur work space.
  const std::vector<ChainGlobal>* globals = nullptr;
  std::vector<int> global_offset;
  int G = 0;
  std::vector<BorderBlock> B;
  GlobalMat C = GlobalMat::Zero();
  GlobalVec gy = GlobalVec::Zero(), dy = GlobalVec::Zero();
  std::vector<GlobalVec> y_save;
  std::vector<Vec15> x1, rhs;
  std::vector<std::vector<Vec15>> X;
  BlockTridiagonalSolver linear;  // (H + λ diag(H)) δ = −g
  std::vector<Eigen::Matrix<double, kPoseSize, 1>> pose_save;
  std::vector<Eigen::Matrix<double, kSpeedBiasSize, 1>> sb_save;
  // One factor's evaluation.
  std::vector<const double*> params;
  std::vector<double*> jac_ptrs;
  std::vector<double> jac_buf, r;
  Eigen::Matrix3d J[kMaxRowBlocks][kColBlocks];
  bool nz[kMaxRowBlocks][kColBlocks];
  Eigen::Vector3d rb[kMaxRowBlocks];

  void resize(int n) {
    D.resize(n);
    U.resize(std::max(n - 1, 0));
    g.resize(n);
    delta.resize(n);
    pose_save.resize(n);
    sb_save.resize(n);
    if (G > 0) {
      B.resize(n);
      x1.resize(n);
      rhs.resize(n);
      X.resize(G);
      for (auto& x : X) x.resize(n);
    }
  }
  double* globalData(int k) const { return (*globals)[k].data; }
  int globalSize(int k) const { return tangentSize((*globals)[k].kind); }
  bool linearSolve(double lambda);
  bool evaluate(const std::vector<double*>& poses, const std::vector<double*>& sbs,
                const std::vector<ChainFactor>& factors, double* cost, bool with_normal);
  bool addFactor(const ChainFactor& f, int lo, int m, const double rho[3]);
  // x ← x_save ⊕ α δ.
  void place(const std::vector<double*>& poses, const std::vector<double*>& sbs, double alpha) const;
  double extrapolate(const std::vector<double*>& poses, const std::vector<double*>& sbs,
                     const std::vector<ChainFactor>& factors, double cost0, double cost1, double predicted);
};

// ½ Σ ρ(|r|²) at the current blocks; with_normal: also the normal equations
// (D, U, g). False if a cost function fails or gives non-finite values.
bool ChainSolver::Workspace::evaluate(const std::vector<double*>& poses, const std::vector<double*>& sbs,
                                      const std::vector<ChainFactor>& factors, double* cost, bool with_normal) {
  const int n = static_cast<int>(poses.size());
  if (with_normal) {
    for (int i = 0; i < n; ++i) {
      D[i].setZero();
      g[i].setZero();
      if (i + 1 < n) U[i].setZero();
      if (G > 0) B[i].setZero();
    }
    C.setZero();
    gy.setZero();
  }
  *cost = 0.0;
  for (const ChainFactor& f : factors) {
    const int m = f.cost->num_residuals();
    if (m > kMaxRows) return false;
    const auto& sizes = f.cost->parameter_block_sizes();
    params.clear();
    jac_ptrs.clear();
    std::size_t need = 0;
    for (std::size_t k = 0; k < f.blocks.size(); ++k) need += static_cast<std::size_t>(m * sizes[k]);
    if (jac_buf.size() < need) jac_buf.resize(need);
    std::size_t off = 0;
    int lo = n;
    for (std::size_t k = 0; k < f.blocks.size(); ++k) {
      const ChainBlock& b = f.blocks[k];
      params.push_back(b.kind == BlockKind::kPose        ? poses[b.node]
                       : b.kind == BlockKind::kSpeedBias ? sbs[b.node]
                                                         : globalData(b.node));
      jac_ptrs.push_back(jac_buf.data() + off);
      off += static_cast<std::size_t>(m * sizes[k]);
      if (isNodeBlock(b.kind)) lo = std::min(lo, b.node);
    }
    if (r.size() < static_cast<std::size_t>(m)) r.resize(m);
    if (!f.cost->Evaluate(params.data(), r.data(), with_normal ? jac_ptrs.data() : nullptr)) return false;
    const Eigen::Map<const Eigen::VectorXd> rv(r.data(), m);
    if (!rv.allFinite()) return false;
    const double s = rv.squaredNorm();
    double rho[3] = {s, 1.0, 0.0};
    if (f.loss != nullptr) f.loss->Evaluate(s, rho);
    *cost += 0.5 * rho[0];
    if (with_normal && rho[1] > 0.0 && !addFactor(f, lo, m, rho)) return false;
  }
  return std::isfinite(*cost);
}

// Adds one evaluated factor (r, J in r / jac_ptrs) to D, U, g with its IRLS
// weight ρ' > 0 (header): g += ρ' Jᵀ r, H += J̃ᵀ J̃ with J̃ = √ρ' J.
bool ChainSolver::Workspace::addFactor(const ChainFactor& f, int lo, int m, const double rho[3]) {
  const auto& sizes = f.cost->parameter_block_sizes();
  const int nrb = (m + 2) / 3;
  for (int a = 0; a < nrb; ++a) {
    std::fill(nz[a], nz[a] + kColBlocks, false);
    rb[a].setZero();
    for (int i = 0; i < 3 && 3 * a + i < m; ++i) rb[a][i] = r[3 * a + i];
  }
  // Scatter the ambient row-major Jacobians into the 3x3 grid (tangent columns only).
  bool touched[kColBlocks] = {};
  bool has_global = false;
  for (std::size_t k = 0; k < f.blocks.size(); ++k) {
    const ChainBlock& b = f.blocks[k];
    if (!isNodeBlock(b.kind)) {
      has_global = true;
      continue;
    }
    const int stride = sizes[k];
    const int q0 = 5 * (b.node - lo) + firstColBlock(b.kind);
    const int nq = tangentSize(b.kind) / 3;
    for (int c = 0; c < nq; ++c) {
      const int q = q0 + c;
      assert(!touched[q] && "a factor lists one block twice");
      touched[q] = true;
      for (int a = 0; a < nrb; ++a) {
        Eigen::Matrix3d& Jq = J[a][q];
        Jq.setZero();
        for (int i = 0; i < 3 && 3 * a + i < m; ++i) {
          const double* row = jac_ptrs[k] + static_cast<std::ptrdiff_t>(3 * a + i) * stride + 3 * c;
          Jq(i, 0) = row[0];
          Jq(i, 1) = row[1];
          Jq(i, 2) = row[2];
        }
        if (!Jq.allFinite()) return false;
        nz[a][q] = !Jq.isZero(0.0);
      }
    }
  }
  // Gradient ρ' Jᵀ r.
  for (int q = 0; q < kColBlocks; ++q) {
    if (!touched[q]) continue;
    Eigen::Vector3d gq = Eigen::Vector3d::Zero();
    for (int a = 0; a < nrb; ++a) {
      if (nz[a][q]) gq.noalias() += J[a][q].transpose() * rb[a];
    }
    g[lo + q / 5].segment<3>(3 * (q % 5)) += rho[1] * gq;
  }
  const double sw = std::sqrt(rho[1]);
  for (int a = 0; a < nrb; ++a) {
    for (int q = 0; q < kColBlocks; ++q) {
      if (nz[a][q]) J[a][q] *= sw;
    }
  }
  if (has_global) {
    // Columns of the global blocks, weighted: J̃_y (rows padded to whole 3-blocks).
    Eigen::Matrix<double, kMaxRows, kMaxGlobalSize> Jy = Eigen::Matrix<double, kMaxRows, kMaxGlobalSize>::Zero();
    for (std::size_t k = 0; k < f.blocks.size(); ++k) {
      const ChainBlock& b = f.blocks[k];
      if (isNodeBlock(b.kind)) continue;
      const int size = sizes[k], c0 = global_offset[b.node];
      for (int i = 0; i < m; ++i) {
        for (int c = 0; c < size; ++c) Jy(i, c0 + c) = sw * jac_ptrs[k][static_cast<std::ptrdiff_t>(i) * size + c];
      }
    }
    if (!Jy.allFinite()) return false;
    const Eigen::Map<const Eigen::VectorXd> rv(r.data(), m);
    gy.noalias() += sw * Jy.topRows(m).transpose() * rv;  // ρ' J_yᵀ r
    C.noalias() += Jy.topRows(m).transpose() * Jy.topRows(m);
    for (int a = 0; a < nrb; ++a) {
      for (int q = 0; q < kColBlocks; ++q) {
        if (nz[a][q]) {
          B[lo + q / 5].block<3, kMaxGlobalSize>(3 * (q % 5), 0) +=
              J[a][q].transpose() * Jy.block<3, kMaxGlobalSize>(3 * a, 0);
        }
      }
    }
  }
  // H += J̃ᵀ J̃ by non-zero 3x3 block pairs (q ≤ p: first node before second).
  for (int a = 0; a < nrb; ++a) {
    for (int q = 0; q < kColBlocks; ++q) {
      if (!nz[a][q]) continue;
      const int nq = lo + q / 5, cq = 3 * (q % 5);
      for (int p = q; p < kColBlocks; ++p) {
        if (!nz[a][p]) continue;
        const int np = lo + p / 5, cp = 3 * (p % 5);
        const Eigen::Matrix3d Hqp = J[a][q].transpose() * J[a][p];
        if (nq == np) {
          D[nq].block<3, 3>(cq, cp) += Hqp;
          if (p != q) D[nq].block<3, 3>(cp, cq) += Hqp.transpose();
        } else {
          U[nq].block<3, 3>(cq, cp) += Hqp;
        }
      }
    }
  }
  return true;
}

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

// (H + λ diag(H)) [δ; δy] = −[g; g_y] (header: Schur complement on the global
// blocks, C damped like T).
bool ChainSolver::Workspace::linearSolve(double lambda) {
  if (G == 0) return linear.solve(D, U, g, lambda, &delta);
  const int n = static_cast<int>(D.size());
  if (!linear.solve(D, U, g, lambda, &x1)) return false;  // x₁ = −T⁻¹ g
  for (int c = 0; c < G; ++c) {
    for (int i = 0; i < n; ++i) rhs[i] = -B[i].col(c);
    if (!linear.resolve(rhs, &X[c])) return false;  // X_c = T⁻¹ B_c (T factored above)
  }
  Eigen::MatrixXd S = C.topLeftCorner(G, G);
  for (int r = 0; r < G; ++r) S(r, r) += lambda * std::max(C(r, r), 1e-12);
  Eigen::VectorXd b = -gy.head(G);
  for (int i = 0; i < n; ++i) {
    for (int r = 0; r < G; ++r) {
      b[r] -= B[i].col(r).dot(x1[i]);
      for (int c = 0; c < G; ++c) S(r, c) -= B[i].col(r).dot(X[c][i]);
    }
  }
  const Eigen::LLT<Eigen::MatrixXd> llt(0.5 * (S + S.transpose()));
  if (llt.info() != Eigen::Success) return false;
  const Eigen::VectorXd y = llt.solve(b);
  if (!y.allFinite()) return false;
  dy.setZero();
  dy.head(G) = y;
  for (int i = 0; i < n; ++i) {
    delta[i] = x1[i];
    for (int c = 0; c < G; ++c) delta[i] -= X[c][i] * y[c];
  }
  return true;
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

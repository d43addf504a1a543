#include "estimator/chain_solver.h"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>

#include "estimator/factors/pose_manifold.h"
#include "estimator/state_layout.h"

namespace rtfgo {

namespace {

constexpr int kN = kStateTangentSize;  // 15 per node
using Mat15 = Eigen::Matrix<double, kN, kN>;
using Vec15 = Eigen::Matrix<double, kN, 1>;
using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Column offset of a block inside its node's 15-dim tangent.
int tangentOffset(BlockKind kind) { return kind == BlockKind::kPose ? 0 : kPoseTangentSize; }

struct Window {
  const std::vector<double*>& poses;
  const std::vector<double*>& sbs;
  double* data(const ChainBlock& b) const { return b.kind == BlockKind::kPose ? poses[b.node] : sbs[b.node]; }
};

struct Normal {
  std::vector<Mat15> D;  // diagonal blocks of JᵀJ
  std::vector<Mat15> U;  // U[i]: rows of node i, columns of node i+1
  std::vector<Vec15> g;  // Jᵀr
};

// ½ Σ ρ(|r|²) at the current blocks; with `normal`, also the IRLS-weighted
// normal equations. False if a cost function fails or gives non-finite values.
bool evaluate(const Window& w, const std::vector<ChainFactor>& factors, double* cost, Normal* normal) {
  const int n = static_cast<int>(w.poses.size());
  if (normal != nullptr) {
    normal->D.assign(n, Mat15::Zero());
    normal->U.assign(std::max(n - 1, 0), Mat15::Zero());
    normal->g.assign(n, Vec15::Zero());
  }
  *cost = 0.0;
  // Work space reused across factors (no allocation per factor once grown).
  std::vector<const double*> params;
  std::vector<double*> jac_ptrs;
  std::vector<double> jac_buf, r;
  // Per-block tangent Jacobians: at most kMaxRows x 9, fixed capacity, so the
  // products below stay small and inline.
  constexpr int kMaxRows = 32;
  using BlockJac = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, kMaxRows, kSpeedBiasSize>;
  using BlockHess = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, kSpeedBiasSize, kSpeedBiasSize>;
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
    for (std::size_t k = 0; k < f.blocks.size(); ++k) {
      params.push_back(w.data(f.blocks[k]));
      jac_ptrs.push_back(jac_buf.data() + off);
      off += static_cast<std::size_t>(m * sizes[k]);
    }
    if (r.size() < static_cast<std::size_t>(m)) r.resize(m);
    if (!f.cost->Evaluate(params.data(), r.data(), normal != nullptr ? jac_ptrs.data() : nullptr)) return false;
    const Eigen::Map<const Eigen::VectorXd> rv(r.data(), m);
    if (!rv.allFinite()) return false;
    const double s = rv.squaredNorm();
    double rho[3] = {s, 1.0, 0.0};
    if (f.loss != nullptr) f.loss->Evaluate(s, rho);
    *cost += 0.5 * rho[0];
    if (normal == nullptr) continue;
    // IRLS: scale r and J by √ρ'(s).
    const double sw = std::sqrt(std::max(rho[1], 0.0));
    if (sw == 0.0) continue;
    // Scatter JᵀJ and Jᵀr block pair by block pair (only the non-zero parts:
    // a GNSS factor is 3x6, an IMU factor 9x(6+9+6+9)).
    for (std::size_t k = 0; k < f.blocks.size(); ++k) {
      const ChainBlock& bk = f.blocks[k];
      const int tk = tangentSize(bk.kind), ok = tangentOffset(bk.kind);
      const Eigen::Map<const RowMajorMatrix> Jk_full(jac_ptrs[k], m, sizes[k]);
      const BlockJac Jk = sw * Jk_full.leftCols(tk);
      if (!Jk.allFinite()) return false;
      normal->g[bk.node].segment(ok, tk).noalias() += Jk.transpose() * (sw * rv);
      for (std::size_t l = k; l < f.blocks.size(); ++l) {
        const ChainBlock& bl = f.blocks[l];
        const int tl = tangentSize(bl.kind), ol = tangentOffset(bl.kind);
        const Eigen::Map<const RowMajorMatrix> Jl_full(jac_ptrs[l], m, sizes[l]);
        const BlockJac Jl = sw * Jl_full.leftCols(tl);
        const BlockHess Hkl = Jk.transpose().lazyProduct(Jl);
        if (bk.node == bl.node) {
          normal->D[bk.node].block(ok, ol, tk, tl) += Hkl;
          if (k != l) normal->D[bk.node].block(ol, ok, tl, tk) += Hkl.transpose();
        } else if (bk.node < bl.node) {
          normal->U[bk.node].block(ok, ol, tk, tl) += Hkl;
        } else {
          normal->U[bl.node].block(ol, ok, tl, tk) += Hkl.transpose();
        }
      }
    }
  }
  return std::isfinite(*cost);
}

// Solves (JᵀJ + λ diag(JᵀJ)) δ = −g by the block Thomas recursion. False if a
// pivot block is not positive definite.
bool solveTridiagonal(const Normal& ne, double lambda, std::vector<Vec15>* delta) {
  const int n = static_cast<int>(ne.D.size());
  std::vector<Eigen::LLT<Mat15>> S(n);
  std::vector<Vec15> y(n);
  for (int i = 0; i < n; ++i) {
    Mat15 Si = ne.D[i];
    Si.diagonal() += lambda * ne.D[i].diagonal().cwiseMax(1e-12);
    Vec15 yi = -ne.g[i];
    if (i > 0) {
      const Mat15 X = S[i - 1].solve(ne.U[i - 1]);  // S_{i−1}⁻¹ U_{i−1}
      Si.noalias() -= ne.U[i - 1].transpose() * X;
      yi.noalias() -= X.transpose() * y[i - 1];
    }
    S[i].compute(Si);
    if (S[i].info() != Eigen::Success) return false;
    y[i] = yi;
  }
  delta->assign(n, Vec15::Zero());
  for (int i = n - 1; i >= 0; --i) {
    Vec15 rhs = y[i];
    if (i + 1 < n) rhs.noalias() -= ne.U[i] * (*delta)[i + 1];
    (*delta)[i] = S[i].solve(rhs);
    if (!(*delta)[i].allFinite()) return false;
  }
  return true;
}

}  // namespace

ChainSolverSummary solveChain(const std::vector<double*>& poses, const std::vector<double*>& speed_biases,
                              const std::vector<ChainFactor>& factors, const ChainSolverOptions& options) {
  ChainSolverSummary sum;
  const auto t0 = std::chrono::steady_clock::now();
  const int n = static_cast<int>(poses.size());
  for (const ChainFactor& f : factors) {
    int lo = n, hi = -1;
    for (const ChainBlock& b : f.blocks) {
      if (b.node < 0 || b.node >= n || b.kind == BlockKind::kLeverArm) lo = -1;
      lo = std::min(lo, b.node);
      hi = std::max(hi, b.node);
    }
    if (f.blocks.empty() || lo < 0 || hi - lo > 1) {
      sum.termination = "NOT_A_CHAIN";
      return sum;
    }
  }
  const Window w{poses, speed_biases};
  Normal ne;
  double cost = 0.0;
  if (n == 0 || !evaluate(w, factors, &cost, &ne)) {
    sum.termination = "FAILURE";
    return sum;
  }
  sum.initial_cost = sum.final_cost = cost;
  sum.usable = true;
  sum.termination = "NO_CONVERGENCE";
  // Trial copies of the ambient blocks.
  std::vector<Eigen::Matrix<double, kPoseSize, 1>> pose_save(n);
  std::vector<Eigen::Matrix<double, kSpeedBiasSize, 1>> sb_save(n);
  const PoseManifold manifold;
  double lambda = options.initial_lambda;
  std::vector<Vec15> delta;
  while (sum.iterations < options.max_iterations) {
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > options.max_time_s) break;
    ++sum.iterations;
    if (!solveTridiagonal(ne, lambda, &delta)) {
      lambda = std::max(lambda * 10.0, 1e-6);
      continue;
    }
    // The model's decrease of the step, −gᵀδ − ½ δᵀ(JᵀJ)δ ≈ −½ gᵀδ for a
    // Gauss-Newton step: when even that is below the function tolerance the
    // window has converged (saves evaluating a step that cannot matter).
    double predicted = 0.0;
    for (int i = 0; i < n; ++i) predicted -= 0.5 * ne.g[i].dot(delta[i]);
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
    if (std::sqrt(step2) <= options.parameter_tolerance * (std::sqrt(x2) + options.parameter_tolerance)) {
      sum.termination = "CONVERGENCE";
      break;
    }
    for (int i = 0; i < n; ++i) {
      pose_save[i] = Eigen::Map<const Eigen::Matrix<double, kPoseSize, 1>>(poses[i]);
      sb_save[i] = Eigen::Map<const Eigen::Matrix<double, kSpeedBiasSize, 1>>(speed_biases[i]);
      double plus[kPoseSize];
      manifold.Plus(poses[i], delta[i].data(), plus);
      std::copy(plus, plus + kPoseSize, poses[i]);
      Eigen::Map<Eigen::Matrix<double, kSpeedBiasSize, 1>> sb_i(speed_biases[i]);
      sb_i += delta[i].tail<kSpeedBiasSize>();
    }
    // Cost only first: a rejected step, or the last one, needs no Jacobians.
    double new_cost = 0.0;
    if (evaluate(w, factors, &new_cost, nullptr) && new_cost <= cost) {
      const double decrease = cost - new_cost;
      const double lambda_used = lambda;
      cost = new_cost;
      lambda = std::max(lambda / 10.0, 1e-12);
      // Converged when the step changed little, or when an (undamped)
      // Gauss-Newton step did nearly what the quadratic model predicted: with
      // a relative model error ε the next step would gain about ε² times this
      // one (quadratic convergence), so stop if even that is below tolerance.
      const double tol_cost = options.function_tolerance * std::max(cost, 1e-12);
      const double eps = std::abs(decrease - predicted) / std::max(predicted, 1e-300);
      const bool small = decrease <= tol_cost;
      const bool model_exact = lambda_used <= 1e-6 && eps * eps * decrease <= tol_cost;
      if (small || model_exact) {
        sum.termination = "CONVERGENCE";
        break;
      }
      if (sum.iterations >= options.max_iterations) break;
      double c = 0.0;
      if (!evaluate(w, factors, &c, &ne)) break;  // keep the (valid, better) point
    } else {
      // Reject the step: restore and damp harder.
      for (int i = 0; i < n; ++i) {
        std::copy(pose_save[i].data(), pose_save[i].data() + kPoseSize, poses[i]);
        std::copy(sb_save[i].data(), sb_save[i].data() + kSpeedBiasSize, speed_biases[i]);
      }
      lambda = std::max(lambda * 10.0, 1e-6);
    }
  }
  sum.final_cost = cost;
  return sum;
}

}  // namespace rtfgo

// ChainSolver::Workspace::evaluate / addFactor: the cost ½ Σ ρ(|r|²) and the
// normal equations (D, U, g; with global blocks also B, C, g_y) assembled from
// 3x3 sub-blocks with IRLS weights (chain_solver.h).
#include <Eigen/Core>
#include <algorithm>
#include <cassert>
#include <cmath>

#include "estimator/chain_solver_workspace.h"

namespace rtfgo {

using chain_detail::firstColBlock;
using chain_detail::isNodeBlock;
using chain_detail::kColBlocks;
using chain_detail::kMaxRows;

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

}  // namespace rtfgo

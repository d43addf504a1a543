// ChainSolver::Workspace (private to the chain solver, chain_solver.h): the
// normal-equation buffers kept across solves and the per-factor scratch. Its
// members are defined by concept:
//   chain_normal_equations.cc  evaluate, addFactor: cost and the 3x3 sub-block
//                              assembly of (D, U, g) and the border (B, C, g_y)
//   chain_bordered_solve.cc    linearSolve: the (bordered) damped linear solve
//   chain_solver.cc            place, extrapolate and the LM loop (solve)
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <vector>

#include "estimator/block_tridiagonal.h"
#include "estimator/chain_solver.h"
#include "estimator/state_layout.h"

namespace rtfgo {

namespace chain_detail {

constexpr int kN = kStateTangentSize;  // 15 per node
using Mat15 = BlockTridiagonalSolver::Block;
using Vec15 = BlockTridiagonalSolver::Vector;

// A factor's tangent Jacobian as a grid of 3x3 sub-blocks: rows in groups of 3
// (the last one zero-padded), columns [δp δθ δv δb_a δb_g] of its first node
// (q = 0..4) then of its second (q = 5..9).
constexpr int kMaxRows = 33;
constexpr int kMaxRowBlocks = kMaxRows / 3;
constexpr int kColBlocks = 2 * kN / 3;

// First 3-column block of a parameter block inside its node's tangent.
inline int firstColBlock(BlockKind kind) { return kind == BlockKind::kPose ? kIdxP / 3 : kIdxV / 3; }

inline bool isNodeBlock(BlockKind kind) { return kind == BlockKind::kPose || kind == BlockKind::kSpeedBias; }

using GlobalVec = Eigen::Matrix<double, kMaxGlobalSize, 1>;
using GlobalMat = Eigen::Matrix<double, kMaxGlobalSize, kMaxGlobalSize>;
using BorderBlock = Eigen::Matrix<double, kN, kMaxGlobalSize>;

}  // namespace chain_detail

struct ChainSolver::Workspace {
  std::vector<chain_detail::Mat15> D;  // diagonal blocks of H
  std::vector<chain_detail::Mat15> U;  // U[i]: rows of node i, columns of node i+1
  std::vector<chain_detail::Vec15> g;  // gradient
  std::vector<chain_detail::Vec15> delta;
  // Global blocks (header): offsets in y, the border B (rows of node i, columns of
  // y), C, g_y, the step δy, and the Schur work space.
  const std::vector<ChainGlobal>* globals = nullptr;
  std::vector<int> global_offset;
  int G = 0;
  std::vector<chain_detail::BorderBlock> B;
  chain_detail::GlobalMat C = chain_detail::GlobalMat::Zero();
  chain_detail::GlobalVec gy = chain_detail::GlobalVec::Zero(), dy = chain_detail::GlobalVec::Zero();
  std::vector<chain_detail::GlobalVec> y_save;
  std::vector<chain_detail::Vec15> x1, rhs;
  std::vector<std::vector<chain_detail::Vec15>> X;
  BlockTridiagonalSolver linear;  // (H + λ diag(H)) δ = −g
  std::vector<Eigen::Matrix<double, kPoseSize, 1>> pose_save;
  std::vector<Eigen::Matrix<double, kSpeedBiasSize, 1>> sb_save;
  // One factor's evaluation.
  std::vector<const double*> params;
  std::vector<double*> jac_ptrs;
  std::vector<double> jac_buf, r;
  Eigen::Matrix3d J[chain_detail::kMaxRowBlocks][chain_detail::kColBlocks];
  bool nz[chain_detail::kMaxRowBlocks][chain_detail::kColBlocks];
  Eigen::Vector3d rb[chain_detail::kMaxRowBlocks];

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

}  // namespace rtfgo

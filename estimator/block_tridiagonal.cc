#include "estimator/block_tridiagonal.h"

#include <cassert>
#include <cmath>

namespace rtfgo {

namespace {

constexpr int kN = BlockTridiagonalSolver::kBlock;
using Block = BlockTridiagonalSolver::Block;
using Vector = BlockTridiagonalSolver::Vector;

// In-place Cholesky A = L Lᵀ of a symmetric positive definite block, reading
// and writing the lower triangle only. False if a pivot is not positive.
bool choleskyInPlace(Block* A) {
  Block& a = *A;
  for (int j = 0; j < kN; ++j) {
    double d = a(j, j);
    for (int k = 0; k < j; ++k) d -= a(j, k) * a(j, k);
    if (!(d > 0.0)) return false;
    d = std::sqrt(d);
    a(j, j) = d;
    for (int i = j + 1; i < kN; ++i) {
      double v = a(i, j);
      for (int k = 0; k < j; ++k) v -= a(i, k) * a(j, k);
      a(i, j) = v / d;
    }
  }
  return true;
}

// X ← L⁻¹ X (forward substitution, L lower triangular).
void forwardSolve(const Block& L, Block* X) {
  for (int c = 0; c < kN; ++c) {
    X->row(c) /= L(c, c);
    if (c + 1 < kN) X->bottomRows(kN - 1 - c).noalias() -= L.col(c).tail(kN - 1 - c) * X->row(c);
  }
}
void forwardSolve(const Block& L, Vector* x) {
  for (int c = 0; c < kN; ++c) {
    (*x)[c] /= L(c, c);
    for (int r = c + 1; r < kN; ++r) (*x)[r] -= L(r, c) * (*x)[c];
  }
}
// x ← L⁻ᵀ x (back substitution with the transpose).
void backSolveTransposed(const Block& L, Vector* x) {
  for (int c = kN - 1; c >= 0; --c) {
    double v = (*x)[c];
    for (int r = c + 1; r < kN; ++r) v -= L(r, c) * (*x)[r];
    (*x)[c] = v / L(c, c);
  }
}

}  // namespace

bool BlockTridiagonalSolver::solve(const std::vector<Block>& D, const std::vector<Block>& U,
                                   const std::vector<Vector>& g, double lambda, std::vector<Vector>* delta) {
  const int n = static_cast<int>(D.size());
  assert(static_cast<int>(g.size()) == n && static_cast<int>(U.size()) >= n - 1);
  L_.resize(n);
  W_.resize(n);
  z_.resize(n);
  delta->resize(n);
  for (int i = 0; i < n; ++i) {
    Block& Si = L_[i];  // factored in place into L_i
    Si = D[i];
    Si.diagonal() += lambda * D[i].diagonal().cwiseMax(1e-12);
    Vector yi = -g[i];
    if (i > 0) {
      const Block& Wp = W_[i - 1];
      for (int c = 0; c < kN; ++c) {
        for (int r = c; r < kN; ++r) Si(r, c) -= Wp.col(r).dot(Wp.col(c));
      }
      yi -= Wp.transpose().lazyProduct(z_[i - 1]);
    }
    if (!choleskyInPlace(&Si)) return false;
    forwardSolve(Si, &yi);
    z_[i] = yi;
    if (i + 1 < n) {
      W_[i] = U[i];
      forwardSolve(Si, &W_[i]);
    }
  }
  return backSweep(delta);
}

bool BlockTridiagonalSolver::resolve(const std::vector<Vector>& g, std::vector<Vector>* delta) {
  const int n = static_cast<int>(L_.size());
  assert(static_cast<int>(g.size()) == n);
  delta->resize(n);
  for (int i = 0; i < n; ++i) {
    Vector yi = -g[i];
    if (i > 0) yi -= W_[i - 1].transpose().lazyProduct(z_[i - 1]);
    forwardSolve(L_[i], &yi);
    z_[i] = yi;
  }
  return backSweep(delta);
}

// δ_i = L_i⁻ᵀ (z_i − W_i δ_{i+1}), from the last block up.
bool BlockTridiagonalSolver::backSweep(std::vector<Vector>* delta) const {
  const int n = static_cast<int>(L_.size());
  for (int i = n - 1; i >= 0; --i) {
    Vector rhs = z_[i];
    if (i + 1 < n) rhs -= W_[i].lazyProduct((*delta)[i + 1]);
    backSolveTransposed(L_[i], &rhs);
    if (!rhs.allFinite()) return false;
    (*delta)[i] = rhs;
  }
  return true;
}

}  // namespace rtfgo

// ChainSolver::Workspace::linearSolve: the damped block-tridiagonal solve,
// bordered by the graph-wide blocks (Schur complement on them, chain_solver.h).
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>

#include "estimator/chain_solver_workspace.h"

namespace rtfgo {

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

}  // namespace rtfgo

// Block-tridiagonal symmetric positive definite systems with 15x15 blocks (one
// block row per window node, state_layout.h): the chain solver's normal
// equations (H + λ diag(H)) δ = −g, solved in O(n) by block Cholesky (the
// block Thomas recursion), written with the Cholesky factors S_i = L_i L_iᵀ,
// W_i = L_i⁻¹ U_i and z_i = L_i⁻¹ y_i:
//   S_0 = D_0,  S_i = D_i − W_{i−1}ᵀ W_{i−1}   (= D_i − U_{i−1}ᵀ S_{i−1}⁻¹ U_{i−1}),
//   y_i = −g_i − W_{i−1}ᵀ z_{i−1},   δ_n = L_n⁻ᵀ z_n,   δ_i = L_i⁻ᵀ (z_i − W_i δ_{i+1}),
// with D_i, U_i the diagonal / super-diagonal blocks of H (Golub & Van Loan,
// "Matrix Computations", 4th ed., §4.5 block tridiagonal systems). Small
// fixed-size loops instead of Eigen's blocked GEMM / triangular kernels (15x15
// is below their break-even), and only the lower triangle of S_i.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace rtfgo {

class BlockTridiagonalSolver {
 public:
  static constexpr int kBlock = 15;
  using Block = Eigen::Matrix<double, kBlock, kBlock>;
  using Vector = Eigen::Matrix<double, kBlock, 1>;

  // D: n diagonal blocks (symmetric), U: n − 1 blocks (U[i]: rows of block i,
  // columns of block i + 1), g: n; λ >= 0 damps by λ·max(diag(D), 1e-12).
  // Fills delta (n). False if a pivot block is not positive definite or δ is
  // not finite. The factors are kept in this object (no allocation once grown).
  bool solve(const std::vector<Block>& D, const std::vector<Block>& U, const std::vector<Vector>& g,
             double lambda, std::vector<Vector>* delta);
  // The same system (the factors of the last successful solve()) for another
  // right-hand side g (n blocks): two triangular sweeps, no factorization.
  bool resolve(const std::vector<Vector>& g, std::vector<Vector>* delta);

 private:
  bool backSweep(std::vector<Vector>* delta) const;
  std::vector<Block> L_, W_;
  std::vector<Vector> z_;
};

}  // namespace rtfgo

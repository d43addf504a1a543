// BlockTridiagonalSolver (estimator/block_tridiagonal.h) against a dense
// Cholesky solve of the same damped system; a non-positive-definite pivot is
// reported; one solver reused across sizes gives the same answers.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <random>

#include "estimator/block_tridiagonal.h"

namespace rtfgo {
namespace {

using Block = BlockTridiagonalSolver::Block;
using Vector = BlockTridiagonalSolver::Vector;
constexpr int kB = BlockTridiagonalSolver::kBlock;

struct System {
  std::vector<Block> D, U;
  std::vector<Vector> g;
};

// H = AᵀA for a random banded A (two block columns per block row), so H is
// block tridiagonal and positive definite.
System randomSystem(int n, std::mt19937& rng) {
  std::normal_distribution<double> N(0.0, 1.0);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(2 * kB * n, kB * n);
  for (int i = 0; i < n; ++i) {
    for (int r = 0; r < 2 * kB; ++r) {
      for (int c = 0; c < kB; ++c) {
        A(2 * kB * i + r, kB * i + c) = N(rng) * (c < 3 ? 10.0 : 0.1);  // mixed units
        if (i + 1 < n && r < kB) A(2 * kB * i + r, kB * (i + 1) + c) = 0.5 * N(rng);
      }
    }
  }
  const Eigen::MatrixXd H = A.transpose() * A;
  System s;
  for (int i = 0; i < n; ++i) {
    s.D.push_back(H.block<kB, kB>(kB * i, kB * i));
    if (i + 1 < n) s.U.push_back(H.block<kB, kB>(kB * i, kB * (i + 1)));
    Vector g;
    for (int k = 0; k < kB; ++k) g[k] = N(rng);
    s.g.push_back(g);
  }
  return s;
}

Eigen::VectorXd denseSolve(const System& s, double lambda) {
  const int n = static_cast<int>(s.D.size());
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(kB * n, kB * n);
  Eigen::VectorXd g(kB * n);
  for (int i = 0; i < n; ++i) {
    H.block<kB, kB>(kB * i, kB * i) = s.D[i];
    H.block<kB, kB>(kB * i, kB * i).diagonal() += lambda * s.D[i].diagonal();
    if (i + 1 < n) {
      H.block<kB, kB>(kB * i, kB * (i + 1)) = s.U[i];
      H.block<kB, kB>(kB * (i + 1), kB * i) = s.U[i].transpose();
    }
    g.segment<kB>(kB * i) = s.g[i];
  }
  return H.llt().solve(-g);
}

TEST(BlockTridiagonal, MatchesDenseCholeskyAndIsReusable) {
  BlockTridiagonalSolver solver;
  for (int trial = 0; trial < 6; ++trial) {
    std::mt19937 rng(40 + trial);
    const int n = trial % 2 == 0 ? 12 : 3;  // the work space grows and shrinks
    const System s = randomSystem(n, rng);
    const double lambda = trial < 3 ? 0.0 : 1e-2;
    std::vector<Vector> delta;
    ASSERT_TRUE(solver.solve(s.D, s.U, s.g, lambda, &delta));
    ASSERT_EQ(static_cast<int>(delta.size()), n);
    const Eigen::VectorXd ref = denseSolve(s, lambda);
    for (int i = 0; i < n; ++i) {
      EXPECT_LT((delta[i] - ref.segment<kB>(kB * i)).norm(), 1e-9 * (1.0 + ref.norm())) << "trial " << trial << " block " << i;
    }
  }
}

// resolve(): the factors of the last solve() with another right-hand side (the
// chain solver's bordered system solves T X = B for each graph-wide block).
TEST(BlockTridiagonal, ResolveReusesTheFactors) {
  std::mt19937 rng(77);
  System s = randomSystem(9, rng);
  const double lambda = 1e-3;
  BlockTridiagonalSolver solver;
  std::vector<Vector> delta;
  ASSERT_TRUE(solver.solve(s.D, s.U, s.g, lambda, &delta));
  std::normal_distribution<double> N(0.0, 1.0);
  for (int k = 0; k < 3; ++k) {
    for (Vector& g : s.g) {
      for (int j = 0; j < kB; ++j) g[j] = N(rng);
    }
    std::vector<Vector> again;
    ASSERT_TRUE(solver.resolve(s.g, &again));
    const Eigen::VectorXd ref = denseSolve(s, lambda);
    for (int i = 0; i < 9; ++i) {
      EXPECT_LT((again[i] - ref.segment<kB>(kB * i)).norm(), 1e-9 * (1.0 + ref.norm())) << "rhs " << k << " block " << i;
    }
  }
}

TEST(BlockTridiagonal, SingleBlock) {
  std::mt19937 rng(3);
  const System s = randomSystem(1, rng);
  BlockTridiagonalSolver solver;
  std::vector<Vector> delta;
  ASSERT_TRUE(solver.solve(s.D, s.U, s.g, 0.0, &delta));
  EXPECT_LT((delta[0] - denseSolve(s, 0.0)).norm(), 1e-9);
}

TEST(BlockTridiagonal, ReportsIndefinitePivot) {
  std::mt19937 rng(9);
  System s = randomSystem(4, rng);
  s.D[2](5, 5) = -1.0;  // not positive definite
  BlockTridiagonalSolver solver;
  std::vector<Vector> delta;
  EXPECT_FALSE(solver.solve(s.D, s.U, s.g, 0.0, &delta));
  s.D[2] = Block::Zero();  // singular pivot, no damping
  EXPECT_FALSE(solver.solve(s.D, s.U, s.g, 0.0, &delta));
}

}  // namespace
}  // namespace rtfgo

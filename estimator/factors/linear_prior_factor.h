// LinearPriorFactor: a Gaussian prior linear in the tangent-space deviation of
// a list of blocks from their linearization points,
//   r = r0 + J · [x_1 ⊟ x0_1; …; x_n ⊟ x0_n],
// with ⊟ the pose Minus of pose_manifold.h (pose blocks, tangent 6) or plain
// subtraction (speed-bias blocks, tangent 9; lever-arm blocks, tangent 3). Used as the initial prior
// (J = sqrt information, r0 = 0) and for marginalization priors (r0, J from
// marginalization.h).
//
// Jacobian of a pose block's deviation w.r.t. its own right perturbation: with
// φ = Log(q0⁻¹ q), Log(q0⁻¹ q Exp(δθ)) ≈ φ + Jr⁻¹(φ) δθ (Forster et al. 2017
// T-RO eq. 9), so d r / d[δp, δθ] = J_block · diag(I3, Jr⁻¹(φ)); it is written
// lifted into the m x 7 ambient block (column 7 = 0, state_layout.h).
#pragma once

#include <ceres/cost_function.h>

#include <Eigen/Core>
#include <vector>

#include "estimator/state_layout.h"

namespace rtfgo {

// pose: ambient 7 / tangent 6; speed-bias: 9 / 9; lever arm (the antenna
// lever arm l_b_ant when estimated online, one block for the whole graph): 3 / 3.
enum class BlockKind { kPose, kSpeedBias, kLeverArm, kTimeOffset };

constexpr int ambientSize(BlockKind kind) {
  return kind == BlockKind::kPose        ? kPoseSize
         : kind == BlockKind::kSpeedBias ? kSpeedBiasSize
         : kind == BlockKind::kLeverArm  ? kLeverArmSize
                                         : kTimeOffsetSize;
}
constexpr int tangentSize(BlockKind kind) {
  return kind == BlockKind::kPose ? kPoseTangentSize : ambientSize(kind);
}

class LinearPriorFactor : public ceres::CostFunction {
 public:
  // kinds[i] and x0[i] (ambient, size ambientSize(kinds[i])) describe block i;
  // J is m x Σ tangentSize(kinds[i]), r0 has m >= 1 rows, all finite (asserted).
  LinearPriorFactor(std::vector<BlockKind> kinds, std::vector<Eigen::VectorXd> x0,
                    Eigen::MatrixXd J, Eigen::VectorXd r0);

  // parameters[i] = block i (ambient).
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

  const std::vector<BlockKind>& kinds() const { return kinds_; }
  const std::vector<Eigen::VectorXd>& x0() const { return x0_; }
  const Eigen::MatrixXd& J() const { return J_; }
  const Eigen::VectorXd& r0() const { return r0_; }

 private:
  std::vector<BlockKind> kinds_;
  std::vector<Eigen::VectorXd> x0_;
  std::vector<int> tangent_offset_;  // column of block i in J_
  Eigen::MatrixXd J_;
  Eigen::VectorXd r0_;
};

}  // namespace rtfgo

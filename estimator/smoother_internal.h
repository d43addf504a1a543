// Private to the FixedLagSmoother implementation (smoother.cc, smoother_factors.cc,
// smoother_solve.cc, smoother_marginalize.cc): the window node and factor record,
// and small helpers shared by those files.
#pragma once

#include <algorithm>
#include <memory>
#include <utility>
#include <vector>

#include "estimator/smoother.h"
#include "estimator/state_layout.h"

namespace rtfgo {

struct FixedLagSmoother::Node {
  std::int64_t id = -1;
  TimeNs t_ns = 0;
  bool is_gnss_epoch = false;
  bool has_fix = false;  // an accepted GNSS position factor is attached
  int gnss_seq = 0;  // GNSS epochs up to and including this node
  int slot = -1;     // index in the window (0 = oldest), refreshed before each chain solve
  double pose[kPoseSize];
  double sb[kSpeedBiasSize];
  double lever[kLeverArmSize];  // the lever-arm node only (kLeverArmStateId)
  double td[kTimeOffsetSize];   // the time-offset node only (kTimeOffsetStateId)
  NavState x_cache;  // pose/sb as a value, refreshed after each solve
  Matrix15d P = Matrix15d::Identity();
  bool smoothed_released = false;
  double* data(BlockKind kind) {
    return kind == BlockKind::kPose        ? pose
           : kind == BlockKind::kSpeedBias ? sb
           : kind == BlockKind::kLeverArm  ? lever
                                           : td;
  }
  void sync() {
    x_cache.fromBlocks(pose, sb);
    x_cache.t_ns = t_ns;
  }
};

struct FixedLagSmoother::FactorRecord {
  ceres::ResidualBlockId rid = nullptr;
  const ceres::CostFunction* cost = nullptr;
  const ceres::LossFunction* loss = nullptr;
  ceres::LossFunctionWrapper* gnss_loss = nullptr;  // GNSS position factors: the loss the batch refinement swaps
  double gnss_sigma_m = 0.0;                         // ... and the fix's rms per-axis sigma, m
  double gnss_noise_scale = 1.0;                     // ... and the online noise scale in its covariance, 1
  std::vector<std::pair<Node*, BlockKind>> blocks;
  std::shared_ptr<Preintegration> pre;  // IMU factors only (for re-integration)
  // Tightly coupled factors: their per-satellite robust weights are refreshed after each
  // solve (reweightSatellites()).
  PseudorangeFactor* pseudorange = nullptr;
  RangeRateFactor* range_rate = nullptr;
  bool touches(const Node* n) const {
    return std::any_of(blocks.begin(), blocks.end(), [n](const auto& b) { return b.first == n; });
  }
};

inline Eigen::VectorXd poseVector(const double* pose) { return Eigen::Map<const Eigen::Matrix<double, 7, 1>>(pose); }
inline Eigen::VectorXd sbVector(const double* sb) { return Eigen::Map<const Eigen::Matrix<double, 9, 1>>(sb); }

inline Matrix15d symmetrize(const Matrix15d& P) { return 0.5 * (P + P.transpose()); }

}  // namespace rtfgo

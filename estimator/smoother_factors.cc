// FixedLagSmoother: the measurement factors of a node (GNSS position with the
// lever-arm / time-offset blocks, GNSS velocity, ZUPT, NHC) and the Kalman update
// of the node's filter covariance for each.
#include <optional>
#include <utility>
#include <vector>

#include "estimator/factors/gnss_position_factor.h"
#include "estimator/factors/gnss_velocity_factor.h"
#include "estimator/factors/motion_factors.h"
#include "estimator/math/so3.h"
#include <cmath>

#include "estimator/smoother.h"
#include "estimator/smoother_internal.h"

namespace rtfgo {

void FixedLagSmoother::kalmanUpdate(Node* node, const Eigen::MatrixXd& H, const Eigen::MatrixXd& R) {
  // Covariance-only Kalman update (the mean comes from the optimizer), Joseph form.
  const Eigen::MatrixXd S = H * node->P * H.transpose() + R;
  const Eigen::MatrixXd K = node->P * H.transpose() * S.ldlt().solve(Eigen::MatrixXd::Identity(S.rows(), S.cols()));
  const Eigen::MatrixXd IKH = Eigen::MatrixXd::Identity(15, 15) - K * H;
  node->P = symmetrize(IKH * node->P * IKH.transpose() + K * R * K.transpose());
}

void FixedLagSmoother::addGnssPositionFactor(Node* n, const GnssMeasurement& g) {
  auto* loss = new ceres::LossFunctionWrapper(makeGnssLoss(), ceres::TAKE_OWNERSHIP);
  const Eigen::Vector3d l_b_ant = leverArm();
  const double t_d = timeOffset();
  if (time_offset_ || t_d != 0.0) {
    std::vector<std::pair<Node*, BlockKind>> blocks = {{n, BlockKind::kPose}, {n, BlockKind::kSpeedBias}};
    if (time_offset_) blocks.emplace_back(time_offset_.get(), BlockKind::kTimeOffset);
    if (lever_) blocks.emplace_back(lever_.get(), BlockKind::kLeverArm);
    addFactor(new GnssPositionTimeOffsetFactor(g.z_w, g.cov_w_m2, g.w_b_radps, time_offset_ != nullptr,
                                               t_d, lever_ != nullptr, l_b_ant),
              loss, std::move(blocks));
  } else if (lever_) {
    addFactor(new GnssPositionLeverFactor(g.z_w, g.cov_w_m2), loss,
              {{n, BlockKind::kPose}, {lever_.get(), BlockKind::kLeverArm}});
  } else {
    addFactor(new GnssPositionFactor(g.z_w, g.cov_w_m2, l_b_ant), loss, {{n, BlockKind::kPose}});
  }
  factors_.back()->gnss_loss = loss;  // the batch refinement swaps position losses only
  factors_.back()->gnss_sigma_m = std::sqrt(g.cov_w_m2.trace() / 3.0);
  factors_.back()->gnss_noise_scale = g.noise_scale;
}

void FixedLagSmoother::addUnaryFactors(Node* n, const std::optional<GnssMeasurement>& gnss, bool zupt,
                                       const Eigen::Vector3d& w_b_radps) {
  n->sync();
  const Eigen::Matrix3d R_w_b = n->x_cache.q_w_b.toRotationMatrix();
  if (gnss) {
    addGnssPositionFactor(n, *gnss);
    const Eigen::Vector3d l_b_ant = leverArm();
    const double t_d = timeOffset();
    // (The filter covariance treats the lever arm and the time offset as known.)
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(3, 15);
    H.block<3, 3>(0, kIdxP) = Eigen::Matrix3d::Identity();
    H.block<3, 3>(0, kIdxTheta) = -R_w_b * (so3::hat(l_b_ant) + t_d * so3::hat(gnss->w_b_radps.cross(l_b_ant)));
    H.block<3, 3>(0, kIdxV) = t_d * Eigen::Matrix3d::Identity();
    kalmanUpdate(n, H, gnss->cov_w_m2);
    if (options_.gnss_velocity && gnss->has_velocity) {
      addFactor(new GnssVelocityFactor(gnss->z_v_w, gnss->cov_v_w, l_b_ant, gnss->w_b_radps),
                makeGnssLoss(),
                {{n, BlockKind::kPose}, {n, BlockKind::kSpeedBias}});
      Eigen::MatrixXd Hv = Eigen::MatrixXd::Zero(3, 15);
      Hv.block<3, 3>(0, kIdxV) = Eigen::Matrix3d::Identity();
      kalmanUpdate(n, Hv, gnss->cov_v_w);
    }
  }
  if (zupt && options_.zupt) {
    addFactor(new ZeroVelocityFactor(options_.zupt_sigma_mps), nullptr, {{n, BlockKind::kSpeedBias}});
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(3, 15);
    H.block<3, 3>(0, kIdxV) = Eigen::Matrix3d::Identity();
    kalmanUpdate(n, H,
                 Eigen::Matrix3d::Identity() * options_.zupt_sigma_mps * options_.zupt_sigma_mps);
  }
  if (options_.nhc) {
    // At the non-holonomic point: + ω_b × l_b_nhc (motion_factors.h); the covariance
    // update below is the same (the term does not depend on the state).
    addFactor(new NonHolonomicFactor(options_.R_v_b, options_.nhc_sigma_mps, w_b_radps.cross(options_.l_b_nhc_m)), nullptr,
              {{n, BlockKind::kPose}, {n, BlockKind::kSpeedBias}});
    // v_v = E R_v_b R_w_bᵀ v_w; d/dθ = E R_v_b hat(R_w_bᵀ v_w) (right perturbation).
    Eigen::Matrix<double, 2, 3> E;
    E << 0, 1, 0, 0, 0, 1;
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(2, 15);
    H.block<2, 3>(0, kIdxTheta) = E * options_.R_v_b * so3::hat(Eigen::Vector3d(R_w_b.transpose() * n->x_cache.v_w));
    H.block<2, 3>(0, kIdxV) = E * options_.R_v_b * R_w_b.transpose();
    kalmanUpdate(n, H,
                 Eigen::Matrix2d::Identity() * options_.nhc_sigma_mps * options_.nhc_sigma_mps);
  }
}

// Pseudorange and range-rate factors of a tightly coupled epoch (screened by the
// caller), and the filter covariance updated with their Jacobians at the node's
// prediction (whitened rows: R = I).
void FixedLagSmoother::addSatelliteFactors(Node* n, const SatelliteRows& rows, const Eigen::Vector3d& w_b_radps) {
  const Eigen::Vector3d l_b_ant = leverArm();
  using PoseJacobian = Eigen::Matrix<double, Eigen::Dynamic, kPoseSize, Eigen::RowMajor>;
  using SbJacobian = Eigen::Matrix<double, Eigen::Dynamic, kSpeedBiasSize, Eigen::RowMajor>;
  if (PseudorangeFactor::residualCount(rows.pseudoranges) > 0) {
    auto* f = new PseudorangeFactor(rows.pseudoranges, l_b_ant);
    const int m = f->num_residuals();
    Eigen::VectorXd r(m);
    PoseJacobian J(m, kPoseSize);
    const double* params[] = {n->pose};
    double* jac[] = {J.data()};
    if (f->Evaluate(params, r.data(), jac)) {
      Eigen::MatrixXd H = Eigen::MatrixXd::Zero(m, 15);
      H.leftCols<6>() = J.leftCols<6>();  // [δp δθ] (state_layout.h)
      kalmanUpdate(n, H, Eigen::MatrixXd::Identity(m, m));
    }
    addFactor(f, nullptr, {{n, BlockKind::kPose}});
    factors_.back()->pseudorange = f;
  }
  if (rows.range_rates.size() >= 2) {
    auto* f = new RangeRateFactor(rows.range_rates, l_b_ant, w_b_radps);
    const int m = f->num_residuals();
    Eigen::VectorXd r(m);
    PoseJacobian Jp(m, kPoseSize);
    SbJacobian Jsb(m, kSpeedBiasSize);
    const double* params[] = {n->pose, n->sb};
    double* jac[] = {Jp.data(), Jsb.data()};
    if (f->Evaluate(params, r.data(), jac)) {
      Eigen::MatrixXd H = Eigen::MatrixXd::Zero(m, 15);
      H.leftCols<6>() = Jp.leftCols<6>();
      H.middleCols<3>(kIdxV) = Jsb.leftCols<3>();
      kalmanUpdate(n, H, Eigen::MatrixXd::Identity(m, m));
    }
    addFactor(f, nullptr, {{n, BlockKind::kPose}, {n, BlockKind::kSpeedBias}});
    factors_.back()->range_rate = f;
  }
}

namespace {
// √ρ'(r²) of the Cauchy loss ρ(s) = c² log(1 + s/c²): the IRLS weight on a residual.
Eigen::VectorXd cauchyWeights(const Eigen::VectorXd& r, double c) {
  return (1.0 + (r / c).array().square()).rsqrt().matrix();
}
}  // namespace

void FixedLagSmoother::reweightSatellites() {
  for (const auto& rec : factors_) {
    if (rec->pseudorange != nullptr) {
      const Node* n = rec->blocks[0].first;
      rec->pseudorange->setSatelliteWeights(
          cauchyWeights(rec->pseudorange->satelliteResiduals(n->pose), kSatelliteCauchyScale));
    } else if (rec->range_rate != nullptr) {
      const Node* n = rec->blocks[0].first;
      rec->range_rate->setSatelliteWeights(
          cauchyWeights(rec->range_rate->satelliteResiduals(n->pose, n->sb), kSatelliteCauchyScale));
    }
  }
}

ceres::LossFunction* FixedLagSmoother::makeGnssLoss() const {
  if (options_.gnss_loss == RobustLoss::kHuber) return new ceres::HuberLoss(options_.gnss_loss_scale);
  if (options_.gnss_loss == RobustLoss::kCauchy) return new ceres::CauchyLoss(options_.gnss_loss_scale);
  return nullptr;
}

}  // namespace rtfgo

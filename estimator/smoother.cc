#include "estimator/smoother.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "estimator/chain_solver.h"
#include "estimator/factors/bias_factor.h"
#include "estimator/factors/gnss_position_factor.h"
#include "estimator/factors/gnss_velocity_factor.h"
#include "estimator/factors/imu_factor.h"
#include "estimator/factors/motion_factors.h"
#include "estimator/factors/pose_manifold.h"
#include "estimator/marginalization.h"
#include "estimator/math/so3.h"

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
  ceres::LossFunctionWrapper* gnss_loss = nullptr;  // GNSS factors: the loss the batch refinement swaps
  std::vector<std::pair<Node*, BlockKind>> blocks;
  std::shared_ptr<Preintegration> pre;  // IMU factors only (for re-integration)
  bool touches(const Node* n) const {
    return std::any_of(blocks.begin(), blocks.end(), [n](const auto& b) { return b.first == n; });
  }
};

namespace {

// Explicit state id of the graph-wide lever-arm block (node ids count from 0).
constexpr std::int64_t kLeverArmStateId = -2;
// ... and of the graph-wide IMU-to-GNSS time-offset block.
constexpr std::int64_t kTimeOffsetStateId = -3;

using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

Eigen::VectorXd poseVector(const double* pose) { return Eigen::Map<const Eigen::Matrix<double, 7, 1>>(pose); }
Eigen::VectorXd sbVector(const double* sb) { return Eigen::Map<const Eigen::Matrix<double, 9, 1>>(sb); }

// Whitened Jacobians of the stacked [IMU(9); bias(6)] residual w.r.t. the
// 15-dim tangent of node i (A) and node j (B), plus the residual r.
bool transitionJacobians(const ImuFactor& imu, const BiasRandomWalkFactor& bias, const double* pose_i,
                         const double* sb_i, const double* pose_j, const double* sb_j, Matrix15d* A,
                         Matrix15d* B) {
  Eigen::Matrix<double, 9, 7, Eigen::RowMajor> Ji_p, Jj_p;
  Eigen::Matrix<double, 9, 9, Eigen::RowMajor> Ji_sb, Jj_sb;
  double r9[9];
  const double* params_imu[4] = {pose_i, sb_i, pose_j, sb_j};
  double* jac_imu[4] = {Ji_p.data(), Ji_sb.data(), Jj_p.data(), Jj_sb.data()};
  if (!imu.Evaluate(params_imu, r9, jac_imu)) return false;
  Eigen::Matrix<double, 6, 9, Eigen::RowMajor> Jbi, Jbj;
  double r6[6];
  const double* params_bias[2] = {sb_i, sb_j};
  double* jac_bias[2] = {Jbi.data(), Jbj.data()};
  if (!bias.Evaluate(params_bias, r6, jac_bias)) return false;
  A->setZero();
  B->setZero();
  A->block<9, 6>(0, 0) = Ji_p.leftCols<6>();
  A->block<9, 9>(0, 6) = Ji_sb;
  A->block<6, 9>(9, 6) = Jbi;
  B->block<9, 6>(0, 0) = Jj_p.leftCols<6>();
  B->block<9, 9>(0, 6) = Jj_sb;
  B->block<6, 9>(9, 6) = Jbj;
  return A->allFinite() && B->allFinite();
}

Matrix15d symmetrize(const Matrix15d& P) { return 0.5 * (P + P.transpose()); }

// Adds the variance q (s²) to the time-offset column `c` of a marginalization prior
// r = J δx + r0 (information H = JᵀJ, b = Jᵀr0, mean −H⁺b): the random walk of
// t_d over the marginalized interval. In information form (Woodbury, valid for a
// singular H): H' = H − h hᵀ/(h_c + 1/q), b' = b − h b_c/(h_c + 1/q), h = H e_c,
// which keeps the mean; then J', r0' from H' = D⁻¹ V S Vᵀ D⁻¹ (Jacobi-scaled
// eigen-decomposition, as in marginalization.cc): J' = S^½ Vᵀ D⁻¹, r0' = S^-½ Vᵀ D b'.
bool inflateColumn(Eigen::MatrixXd* J, Eigen::VectorXd* r0, int c, double q) {
  const Eigen::MatrixXd H = J->transpose() * *J;
  const Eigen::VectorXd b = J->transpose() * *r0;
  const Eigen::VectorXd h = H.col(c);
  const double den = H(c, c) + 1.0 / q;
  const Eigen::MatrixXd H1 = H - h * h.transpose() / den;
  const Eigen::VectorXd b1 = b - h * (b[c] / den);
  // Jacobi scale, 1 where the diagonal is not clearly positive (a rounding remnant of
  // the subtraction must not be blown up into a direction of its own).
  const double diag_max = H1.diagonal().maxCoeff();
  Eigen::VectorXd d = Eigen::VectorXd::Ones(H1.rows());
  for (Eigen::Index i = 0; i < H1.rows(); ++i) {
    if (diag_max > 0.0 && H1(i, i) > 1e-12 * diag_max) d[i] = 1.0 / std::sqrt(H1(i, i));
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(d.asDiagonal() * H1 * d.asDiagonal());
  if (es.info() != Eigen::Success) return false;
  const Eigen::VectorXd& s = es.eigenvalues();
  const double s_max = s.maxCoeff();
  std::vector<int> keep;
  for (int i = static_cast<int>(s.size()) - 1; i >= 0; --i) {
    if (s_max > 0.0 && s[i] > kMarginalizationEigenEps * s_max) keep.push_back(i);
  }
  Eigen::MatrixXd J1(keep.size(), H.cols());
  Eigen::VectorXd r1(keep.size());
  const Eigen::VectorXd Db = d.cwiseProduct(b1);
  for (std::size_t row = 0; row < keep.size(); ++row) {
    const auto v = es.eigenvectors().col(keep[row]);
    const double sqrt_s = std::sqrt(s[keep[row]]);
    J1.row(static_cast<Eigen::Index>(row)) = sqrt_s * v.cwiseQuotient(d).transpose();
    r1[static_cast<Eigen::Index>(row)] = v.dot(Db) / sqrt_s;
  }
  if (!J1.allFinite() || !r1.allFinite()) return false;
  *J = std::move(J1);
  *r0 = std::move(r1);
  return true;
}

}  // namespace

FixedLagSmoother::FixedLagSmoother(const EstimatorOptions& options, const Eigen::Vector3d& g_w)
    : options_(options),
      g_w_(g_w),
      lever_estimate_(options.l_b_ant_m),
      time_offset_estimate_(options.time_offset_s),
      chain_solver_(std::make_unique<ChainSolver>()) {
  problem_options_.enable_fast_removal = true;
  problem_options_.manifold_ownership = ceres::TAKE_OWNERSHIP;
  clear();
}

FixedLagSmoother::~FixedLagSmoother() = default;

const NavState& FixedLagSmoother::newest() const { return nodes_.back()->x_cache; }
const Matrix15d& FixedLagSmoother::newestCovariance() const { return nodes_.back()->P; }
TimeNs FixedLagSmoother::newestTime() const { return nodes_.back()->t_ns; }
std::int64_t FixedLagSmoother::newestId() const { return nodes_.back()->id; }

Eigen::Vector3d FixedLagSmoother::leverArm() const {
  return lever_ ? Eigen::Vector3d(Eigen::Map<const Eigen::Vector3d>(lever_->lever)) : lever_estimate_;
}

double FixedLagSmoother::timeOffset() const { return time_offset_ ? time_offset_->td[0] : time_offset_estimate_; }

void FixedLagSmoother::clear() {
  // The lever arm and time offset estimates survive a reset (properties of the
  // vehicle and its logger); their graph blocks and priors are rebuilt by initialize().
  lever_estimate_ = leverArm();
  time_offset_estimate_ = timeOffset();
  factors_.clear();
  problem_ = std::make_unique<ceres::Problem>(problem_options_);
  nodes_.clear();
  lever_.reset();
  time_offset_.reset();
  gnss_epochs_ = 0;
}

void FixedLagSmoother::addFactor(ceres::CostFunction* cost, ceres::LossFunction* loss,
                                 std::vector<std::pair<Node*, BlockKind>> blocks,
                                 std::shared_ptr<Preintegration> pre) {
  std::vector<double*> ptrs;
  for (auto& b : blocks) ptrs.push_back(b.first->data(b.second));
  auto rec = std::make_unique<FactorRecord>();
  rec->rid = problem_->AddResidualBlock(cost, loss, ptrs);
  rec->cost = cost;
  rec->loss = loss;
  rec->gnss_loss = dynamic_cast<ceres::LossFunctionWrapper*>(loss);
  rec->blocks = std::move(blocks);
  rec->pre = std::move(pre);
  factors_.push_back(std::move(rec));
}

void FixedLagSmoother::initialize(const NavState& x0, const Matrix15d& P0, bool is_gnss_epoch,
                                  const std::optional<GnssMeasurement>& gnss) {
  clear();
  auto node = std::make_unique<Node>();
  node->id = next_id_++;
  node->t_ns = x0.t_ns;
  node->is_gnss_epoch = is_gnss_epoch;
  node->has_fix = gnss.has_value();
  gnss_epochs_ = is_gnss_epoch ? 1 : 0;
  node->gnss_seq = gnss_epochs_;
  x0.toBlocks(node->pose, node->sb);
  node->P = symmetrize(P0);
  Node* n = node.get();
  nodes_.push_back(std::move(node));
  problem_->AddParameterBlock(n->pose, kPoseSize, new PoseManifold());
  problem_->AddParameterBlock(n->sb, kSpeedBiasSize);
  if (options_.estimate_lever_arm) {
    // One lever-arm block for the whole graph with the configured prior
    // l_b_ant_m ± lever_arm_sigma_m (never marginalized: it touches no node).
    lever_ = std::make_unique<Node>();
    lever_->id = kLeverArmStateId;
    Eigen::Map<Eigen::Vector3d>(lever_->lever) = lever_estimate_;
    problem_->AddParameterBlock(lever_->lever, kLeverArmSize);
    addFactor(new LinearPriorFactor({BlockKind::kLeverArm}, {Eigen::VectorXd(options_.l_b_ant_m)},
                                    Eigen::Matrix3d::Identity() / options_.lever_arm_sigma_m, Eigen::VectorXd::Zero(3)),
              nullptr, {{lever_.get(), BlockKind::kLeverArm}});
  }
  if (options_.estimate_time_offset) {
    // One time-offset block for the whole graph, prior time_offset_s ± time_offset_sigma_s
    // (never marginalized, like the lever arm).
    time_offset_ = std::make_unique<Node>();
    time_offset_->id = kTimeOffsetStateId;
    time_offset_->td[0] = time_offset_estimate_;
    problem_->AddParameterBlock(time_offset_->td, kTimeOffsetSize);
    addFactor(new LinearPriorFactor({BlockKind::kTimeOffset}, {Eigen::VectorXd::Constant(1, options_.time_offset_s)},
                                    Eigen::MatrixXd::Constant(1, 1, 1.0 / options_.time_offset_sigma_s),
                                    Eigen::VectorXd::Zero(1)),
              nullptr, {{time_offset_.get(), BlockKind::kTimeOffset}});
  }
  // Prior: r = L⁻¹ (x ⊟ x0) with P0 = L Lᵀ, so rᵀr = δxᵀ P0⁻¹ δx.
  const Eigen::LLT<Eigen::MatrixXd> llt(n->P);
  Eigen::MatrixXd J = llt.matrixL().solve(Eigen::MatrixXd::Identity(15, 15));
  addFactor(new LinearPriorFactor({BlockKind::kPose, BlockKind::kSpeedBias}, {poseVector(n->pose), sbVector(n->sb)},
                                  J, Eigen::VectorXd::Zero(15)),
            nullptr, {{n, BlockKind::kPose}, {n, BlockKind::kSpeedBias}});
  addUnaryFactors(n, gnss, false, gnss ? gnss->w_b_radps : Eigen::Vector3d::Zero());
  n->sync();
  UpdateSummary dummy;
  solve(&dummy);
  releaseSmoothed();
}

void FixedLagSmoother::predict(const std::shared_ptr<const Preintegration>& pre, NavState* x, Matrix15d* P) const {
  const Node& i = *nodes_.back();
  *x = pre->predict(i.x_cache, g_w_);
  // Linearized covariance recursion through the factors (see header).
  ImuFactor imu(pre, g_w_);
  BiasRandomWalkFactor bias(pre->dt_s(), options_.imu);
  double pose_j[kPoseSize], sb_j[kSpeedBiasSize];
  x->toBlocks(pose_j, sb_j);
  Matrix15d A, B;
  if (!transitionJacobians(imu, bias, i.pose, i.sb, pose_j, sb_j, &A, &B)) {
    *P = i.P + Matrix15d::Identity();  // should not happen; stay conservative
    return;
  }
  const Matrix15d Binv = B.inverse();
  *P = symmetrize(Binv * (A * i.P * A.transpose() + Matrix15d::Identity()) * Binv.transpose());
}

void FixedLagSmoother::kalmanUpdate(Node* node, const Eigen::MatrixXd& H,
                                    const Eigen::MatrixXd& R) {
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
                new ceres::LossFunctionWrapper(makeGnssLoss(), ceres::TAKE_OWNERSHIP),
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

void FixedLagSmoother::addNode(const NodeInput& input, UpdateSummary* summary) {
  const auto t_start = Clock::now();
  Node* i = nodes_.back().get();
  auto node = std::make_unique<Node>();
  node->id = next_id_++;
  node->t_ns = input.t_ns;
  node->is_gnss_epoch = input.is_gnss_epoch;
  node->has_fix = input.gnss.has_value();
  if (input.is_gnss_epoch) ++gnss_epochs_;
  node->gnss_seq = gnss_epochs_;
  NavState x_pred;
  predict(input.pre, &x_pred, &node->P);
  x_pred.t_ns = input.t_ns;
  x_pred.toBlocks(node->pose, node->sb);
  Node* j = node.get();
  nodes_.push_back(std::move(node));
  problem_->AddParameterBlock(j->pose, kPoseSize, new PoseManifold());
  problem_->AddParameterBlock(j->sb, kSpeedBiasSize);
  addFactor(new ImuFactor(input.pre, g_w_), nullptr,
            {{i, BlockKind::kPose}, {i, BlockKind::kSpeedBias}, {j, BlockKind::kPose}, {j, BlockKind::kSpeedBias}},
            input.pre);
  addFactor(new BiasRandomWalkFactor(input.pre->dt_s(), options_.imu), nullptr,
            {{i, BlockKind::kSpeedBias}, {j, BlockKind::kSpeedBias}});
  addUnaryFactors(j, input.gnss, input.zupt, input.w_b_radps);
  reintegrateIfNeeded();
  summary->build_time_s = secondsSince(t_start);

  const auto t_solve = Clock::now();
  solve(summary);
  summary->solve_time_s = secondsSince(t_solve);

  const auto t_marg = Clock::now();
  const double lag_s = options_.lag_s;
  while (nodes_.size() > 2 && std::isfinite(lag_s) &&
         nsToSeconds(nodes_.back()->t_ns - nodes_[1]->t_ns) >= lag_s) {
    marginalizeOldest(summary);
  }
  summary->marginalization_time_s = secondsSince(t_marg);
  summary->state_id = j->id;
  summary->window_size = windowSize();
  releaseSmoothed();
  summary->total_time_s = secondsSince(t_start);
}

void FixedLagSmoother::reintegrateIfNeeded() {
  // Re-preintegrate when node i's bias left the linearization point by more than
  // the threshold (accel: thr m/s^2, gyro: thr/10 rad/s); below it the first-order
  // correction (Forster eq. 44) is accurate.
  const double thr_a = options_.reintegrate_bias_threshold;
  const double thr_g = 0.1 * options_.reintegrate_bias_threshold;
  for (auto& rec : factors_) {
    if (!rec->pre) continue;
    Node* i = rec->blocks[0].first;
    const Eigen::Map<const Eigen::Vector3d> b_a(i->sb + 3), b_g(i->sb + 6);
    if ((b_a - rec->pre->b_a_lin()).norm() > thr_a || (b_g - rec->pre->b_g_lin()).norm() > thr_g) {
      rec->pre->reintegrate(b_a, b_g);
    }
  }
}

bool FixedLagSmoother::solve(UpdateSummary* summary) {
  if (options_.chain_solver) {
    // The window is a chain (chain_solver.h), bordered by the graph-wide lever-arm
    // and time-offset blocks when they are estimated: solve it directly; Ceres
    // below is the fallback.
    chain_poses_.clear();
    chain_sbs_.clear();
    chain_globals_.clear();
    for (std::size_t i = 0; i < nodes_.size(); ++i) {
      nodes_[i]->slot = static_cast<int>(i);
      chain_poses_.push_back(nodes_[i]->pose);
      chain_sbs_.push_back(nodes_[i]->sb);
    }
    for (Node* gb : {lever_.get(), time_offset_.get()}) {
      if (gb == nullptr) continue;
      const BlockKind kind = gb == lever_.get() ? BlockKind::kLeverArm : BlockKind::kTimeOffset;
      gb->slot = static_cast<int>(chain_globals_.size());  // global block index (ChainBlock::node)
      chain_globals_.push_back(ChainGlobal{gb->data(kind), kind});
    }
    // Reuse the ChainFactor entries (and their block vectors' capacity).
    chain_factors_.resize(factors_.size());
    for (std::size_t f = 0; f < factors_.size(); ++f) {
      const FactorRecord& rec = *factors_[f];
      ChainFactor& cf = chain_factors_[f];
      cf.cost = rec.cost;
      cf.loss = rec.loss;
      cf.blocks.resize(rec.blocks.size());
      for (std::size_t b = 0; b < rec.blocks.size(); ++b) {
        cf.blocks[b] = ChainBlock{rec.blocks[b].first->slot, rec.blocks[b].second};
      }
    }
    ChainSolverOptions co;
    co.max_iterations = options_.max_iterations;
    co.function_tolerance = options_.solver_function_tolerance;
    co.max_time_s = options_.max_solve_time_s;
    const ChainSolverSummary cs = chain_solver_->solve(chain_poses_, chain_sbs_, chain_factors_, co, chain_globals_);
    if (cs.usable) {
      summary->iterations = cs.iterations;
      summary->initial_cost = cs.initial_cost;
      summary->final_cost = cs.final_cost;
      summary->termination = cs.termination;
      summary->solver_usable = true;
      for (auto& n : nodes_) {
        Eigen::Map<Eigen::Quaterniond>(n->pose + 3).normalize();
        n->sync();
      }
      return true;
    }
  }
  ceres::Solver::Options o;
  // Linear solver chosen by measurement (rtfgo-replay on drive-0708 coast, lag 10 s,
  // median update): SPARSE_NORMAL_CHOLESKY 0.66 ms, DENSE_SCHUR 0.74 ms, SPARSE_SCHUR
  // 1.18 ms, DENSE_NORMAL_CHOLESKY 2.2 ms, DENSE_QR 7.1 ms. The window is a chain, so
  // the normal equations are block-tridiagonal and the sparse factorization is cheap.
  o.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  // Powell's dogleg: Levenberg-Marquardt's relative damping of diag(JᵀJ) crawls on
  // this graph (stiff bias random-walk rows next to metre-level GNSS rows); dogleg
  // takes the Gauss-Newton step from the warm start and converges in 1-3 iterations.
  o.trust_region_strategy_type = ceres::DOGLEG;
  o.max_num_iterations = options_.max_iterations;
  o.function_tolerance = options_.solver_function_tolerance;
  o.max_solver_time_in_seconds = options_.max_solve_time_s;
  o.num_threads = 1;
  o.logging_type = ceres::SILENT;
  o.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary s;
  ceres::Solve(o, problem_.get(), &s);
  summary->iterations = static_cast<int>(s.iterations.size()) - 1;
  summary->initial_cost = s.initial_cost;
  summary->final_cost = s.final_cost;
  summary->termination = ceres::TerminationTypeToString(s.termination_type);
  summary->solver_usable = s.IsSolutionUsable();
  for (auto& n : nodes_) {
    Eigen::Map<Eigen::Quaterniond>(n->pose + 3).normalize();
    n->sync();
  }
  return summary->solver_usable;
}

void FixedLagSmoother::marginalizeOldest(UpdateSummary* summary) {
  Node* k = nodes_.front().get();
  std::vector<MargBlock> blocks;
  std::vector<MargFactor> factors;
  auto blockIndex = [&](Node* n, BlockKind kind) {
    for (std::size_t b = 0; b < blocks.size(); ++b) {
      if (blocks[b].state_id == n->id && blocks[b].kind == kind) return static_cast<int>(b);
    }
    blocks.push_back(MargBlock{n->id, kind, n->data(kind), n == k});
    return static_cast<int>(blocks.size()) - 1;
  };
  for (auto& rec : factors_) {
    if (!rec->touches(k)) continue;
    MargFactor f{rec->cost, rec->loss, {}};
    for (auto& b : rec->blocks) f.blocks.push_back(blockIndex(b.first, b.second));
    factors.push_back(std::move(f));
  }
  Result<LinearPrior> prior = marginalize(blocks, factors);
  if (prior.ok() && time_offset_ && options_.time_offset_rw_s_sqrts > 0.0 && nodes_.size() > 1) {
    // The time offset may drift (logger buffering, IMU clock vs GPS time): what the
    // window has learnt about it from the node leaving it is aged by the random walk
    // over that node's interval, q = σ_rw² Δt (the block itself is never marginalized).
    const double q = options_.time_offset_rw_s_sqrts * options_.time_offset_rw_s_sqrts *
                     nsToSeconds(nodes_[1]->t_ns - k->t_ns);
    int col = 0;
    for (std::size_t i = 0; i < prior->kept.size(); ++i) {
      if (prior->kinds[i] == BlockKind::kTimeOffset) {
        if (q > 0.0 && prior->J.rows() > 0) inflateColumn(&prior->J, &prior->r0, col, q);
        break;
      }
      col += tangentSize(prior->kinds[i]);
    }
  }

  // Release k, then remove it (Ceres removes and deletes its residual blocks).
  k->sync();
  if (!k->smoothed_released) {
    smoothed_out_.push_back(output(*k));
    k->smoothed_released = true;
  }
  final_out_.push_back(output(*k));
  summary->marginalized_ids.push_back(k->id);
  factors_.erase(std::remove_if(factors_.begin(), factors_.end(),
                                [k](const std::unique_ptr<FactorRecord>& r) { return r->touches(k); }),
                 factors_.end());
  problem_->RemoveParameterBlock(k->pose);
  problem_->RemoveParameterBlock(k->sb);
  std::unique_ptr<Node> k_owned = std::move(nodes_.front());
  nodes_.pop_front();

  Node* next = nodes_.front().get();
  if (prior.ok() && !prior->kept.empty() && prior->J.rows() > 0) {
    std::vector<std::pair<Node*, BlockKind>> kept;
    for (int idx : prior->kept) {
      if (lever_ && blocks[idx].state_id == lever_->id) kept.emplace_back(lever_.get(), blocks[idx].kind);
      if (time_offset_ && blocks[idx].state_id == time_offset_->id) kept.emplace_back(time_offset_.get(), blocks[idx].kind);
      for (auto& n : nodes_) {
        if (n->id == blocks[idx].state_id) kept.emplace_back(n.get(), blocks[idx].kind);
      }
    }
    addFactor(new LinearPriorFactor(prior->kinds, prior->x0, prior->J, prior->r0), nullptr, std::move(kept));
  } else {
    // Marginalization failed (non-finite linearization): fall back to the filter
    // covariance of the next node as its prior, so no information is invented.
    const Eigen::LLT<Eigen::MatrixXd> llt(next->P);
    Eigen::MatrixXd J = llt.matrixL().solve(Eigen::MatrixXd::Identity(15, 15));
    addFactor(new LinearPriorFactor({BlockKind::kPose, BlockKind::kSpeedBias},
                                    {poseVector(next->pose), sbVector(next->sb)}, J, Eigen::VectorXd::Zero(15)),
              nullptr, {{next, BlockKind::kPose}, {next, BlockKind::kSpeedBias}});
  }
}

NodeOutput FixedLagSmoother::output(const Node& node) const {
  NodeOutput out;
  out.id = node.id;
  out.x = node.x_cache;
  out.P = node.P;
  out.is_gnss_epoch = node.is_gnss_epoch;
  out.has_fix = node.has_fix;
  out.refined_epochs = gnss_epochs_ - node.gnss_seq;
  out.state_cost = stateCost(node);
  return out;
}

double FixedLagSmoother::stateCost(const Node& node) const {
  // The node's share of the objective: ½ Σ ρ(|r_f|²) over the factors f that
  // touch it (IMU and bias factors to its neighbours, its unary factors, a prior
  // on it), at the current solution — the "cost of the state" of RTFGO's per-state
  // analysis. Evaluated only when the node is released.
  double cost = 0.0;
  std::vector<const double*> params;
  std::vector<double> r;
  for (const auto& rec : factors_) {
    if (!rec->touches(&node)) continue;
    params.clear();
    for (const auto& b : rec->blocks) params.push_back(b.first->data(b.second));
    r.resize(static_cast<std::size_t>(rec->cost->num_residuals()));
    if (!rec->cost->Evaluate(params.data(), r.data(), nullptr)) continue;
    double s = 0.0;
    for (double v : r) s += v * v;
    double rho[3] = {s, 1.0, 0.0};
    if (rec->loss != nullptr) rec->loss->Evaluate(s, rho);
    cost += 0.5 * rho[0];
  }
  return cost;
}

void FixedLagSmoother::releaseSmoothed() {
  const long tau = options_.smoothing_latency;
  for (auto& n : nodes_) {
    if (n->smoothed_released) continue;
    if (gnss_epochs_ - n->gnss_seq >= tau) {
      smoothed_out_.push_back(output(*n));
      n->smoothed_released = true;
    }
  }
}

std::vector<NodeOutput> FixedLagSmoother::takeSmoothed() {
  std::vector<NodeOutput> out;
  out.swap(smoothed_out_);
  return out;
}

std::vector<NodeOutput> FixedLagSmoother::takeFinal() {
  std::vector<NodeOutput> out;
  out.swap(final_out_);
  return out;
}

ceres::LossFunction* FixedLagSmoother::makeGnssLoss() const {
  if (options_.gnss_loss == RobustLoss::kHuber) return new ceres::HuberLoss(options_.gnss_loss_scale);
  if (options_.gnss_loss == RobustLoss::kCauchy) return new ceres::CauchyLoss(options_.gnss_loss_scale);
  return nullptr;
}

// Batch refinement (lag inf). The window solves use a convex loss (Huber) because a
// filter cannot come back to a fix it ignored; the batch has the whole trajectory, so
// its last solve may use a redescending Cauchy loss, ρ(s) = c² log(1 + s/c²) on the
// whitened s = |r|², weight 1/(1 + s/c²): fixes the IMU trajectory disproves stop
// pulling (the M8T's 100 m ramps, canyon jumps). A redescending loss has local
// minima, so the scale comes down by graduated non-convexity (Black & Rangarajan
// 1996; Yang et al., RA-L 2020): c = 4c_f, 2c_f, c_f, each solve warm-started from the
// one before, the first from the Huber solution.
FixedLagSmoother::RefineResult FixedLagSmoother::refineRobust() {
  RefineResult result;
  const double c_final = options_.batch_refine_cauchy_scale;
  if (!(c_final > 0.0) || !std::isinf(options_.lag_s) || nodes_.size() < 2) return result;
  // A failed stage leaves the Huber solution, untouched.
  std::vector<std::pair<double*, int>> blocks;
  for (auto& n : nodes_) blocks.insert(blocks.end(), {{n->pose, kPoseSize}, {n->sb, kSpeedBiasSize}});
  if (lever_) blocks.emplace_back(lever_->lever, kLeverArmSize);
  if (time_offset_) blocks.emplace_back(time_offset_->td, kTimeOffsetSize);
  std::vector<double> saved_values;
  for (const auto& [ptr, size] : blocks) saved_values.insert(saved_values.end(), ptr, ptr + size);
  std::vector<ceres::LossFunctionWrapper*> losses;
  for (auto& f : factors_) {
    if (f->gnss_loss != nullptr) losses.push_back(f->gnss_loss);
  }
  const EstimatorOptions saved_options = options_;
  options_.max_iterations = kRefineIterations;
  options_.max_solve_time_s = kRefineSolveTime_s;
  bool ok = !losses.empty();
  for (double c = 4.0 * c_final; ok && c >= c_final * 0.99; c *= 0.5) {
    for (ceres::LossFunctionWrapper* l : losses) l->Reset(new ceres::CauchyLoss(c), ceres::TAKE_OWNERSHIP);
    UpdateSummary s;
    ok = solve(&s) && s.solver_usable;
    for (auto& n : nodes_) ok = ok && Eigen::Map<const Eigen::Matrix<double, kPoseSize, 1>>(n->pose).allFinite() &&
                                 Eigen::Map<const Eigen::Matrix<double, kSpeedBiasSize, 1>>(n->sb).allFinite();
    result.iterations += s.iterations;
    ++result.stages;
  }
  options_ = saved_options;
  for (ceres::LossFunctionWrapper* l : losses) l->Reset(makeGnssLoss(), ceres::TAKE_OWNERSHIP);
  if (!ok) {
    auto it = saved_values.begin();
    for (const auto& [ptr, size] : blocks) {
      std::copy(it, it + size, ptr);
      it += size;
    }
    for (auto& n : nodes_) n->sync();
  }
  result.applied = ok;
  return result;
}

void FixedLagSmoother::finish() {
  last_refine_ = refineRobust();
  for (auto& n : nodes_) {
    n->sync();
    if (!n->smoothed_released) {
      smoothed_out_.push_back(output(*n));
      n->smoothed_released = true;
    }
    final_out_.push_back(output(*n));
  }
  clear();
}

}  // namespace rtfgo

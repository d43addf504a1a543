// FixedLagSmoother: window bookkeeping (initialize, clear, nodes, the graph-wide
// lever-arm and time-offset blocks), IMU prediction and the released outputs.
// Measurement factors: smoother_factors.cc; solving and the batch refinement:
// smoother_solve.cc; marginalization: smoother_marginalize.cc.
#include "estimator/smoother.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "estimator/chain_solver.h"
#include "estimator/factors/bias_factor.h"
#include "estimator/factors/imu_factor.h"
#include "estimator/factors/pose_manifold.h"
#include "estimator/smoother_internal.h"

namespace rtfgo {
namespace {

// Explicit state id of the graph-wide lever-arm block (node ids count from 0).
constexpr std::int64_t kLeverArmStateId = -2;
// ... and of the graph-wide IMU-to-GNSS time-offset block.
constexpr std::int64_t kTimeOffsetStateId = -3;

using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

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

}  // namespace

FixedLagSmoother::FixedLagSmoother(const EstimatorOptions& options, const EarthModel& earth)
    : options_(options),
      earth_(earth),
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
  robust_until_ns_ = 0;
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
  rec->blocks = std::move(blocks);
  rec->pre = std::move(pre);
  factors_.push_back(std::move(rec));
}

bool FixedLagSmoother::initialize(const NavState& x0, const Matrix15d& P0, bool is_gnss_epoch,
                                  const std::optional<GnssMeasurement>& gnss) {
  clear();
  const Eigen::LLT<Eigen::MatrixXd> llt(symmetrize(P0));
  if (!P0.allFinite() || llt.info() != Eigen::Success) return false;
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
  Eigen::MatrixXd J = llt.matrixL().solve(Eigen::MatrixXd::Identity(15, 15));
  addFactor(new LinearPriorFactor({BlockKind::kPose, BlockKind::kSpeedBias}, {poseVector(n->pose), sbVector(n->sb)},
                                  J, Eigen::VectorXd::Zero(15)),
            nullptr, {{n, BlockKind::kPose}, {n, BlockKind::kSpeedBias}});
  addUnaryFactors(n, gnss, false, gnss ? gnss->w_b_radps : Eigen::Vector3d::Zero());
  n->sync();
  UpdateSummary dummy;
  solve(&dummy);
  releaseSmoothed();
  return true;
}

namespace {

// The mean of a Gauss-Markov bias decays by phi over the interval (the bias
// factor's own phi; 1 for the random walk, which leaves the biases as they are).
void decayBiases(double phi, NavState* x) {
  x->b_a *= phi;
  x->b_g *= phi;
}

}  // namespace

NavState FixedLagSmoother::predictState(const Preintegration& pre) const {
  const NavState& i = nodes_.back()->x_cache;
  NavState j = pre.predict(i, earth_.gravityOver(i.p_w_b, i.v_w, pre.dt_s()), earth_.w_ie_w());
  decayBiases(BiasRandomWalkFactor(pre.dt_s(), options_.imu).phi(), &j);
  return j;
}

void FixedLagSmoother::predict(const std::shared_ptr<const Preintegration>& pre, NavState* x, Matrix15d* P) const {
  const Node& i = *nodes_.back();
  const Eigen::Vector3d g_w = earth_.gravityOver(i.x_cache.p_w_b, i.x_cache.v_w, pre->dt_s());
  *x = pre->predict(i.x_cache, g_w, earth_.w_ie_w());
  BiasRandomWalkFactor bias(pre->dt_s(), options_.imu);
  decayBiases(bias.phi(), x);
  // Linearized covariance recursion through the factors (see header).
  ImuFactor imu(pre, g_w, earth_.w_ie_w());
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

void FixedLagSmoother::addNode(const NodeInput& input, UpdateSummary* summary) {
  const auto t_start = Clock::now();
  Node* i = nodes_.back().get();
  auto node = std::make_unique<Node>();
  node->id = next_id_++;
  node->t_ns = input.t_ns;
  node->is_gnss_epoch = input.is_gnss_epoch;
  node->has_fix = input.gnss.has_value() || (input.satellites && !input.satellites->empty());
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
  addFactor(new ImuFactor(input.pre, earth_.gravityOver(i->x_cache.p_w_b, i->x_cache.v_w, input.pre->dt_s()),
                          earth_.w_ie_w()),
            nullptr,
            {{i, BlockKind::kPose}, {i, BlockKind::kSpeedBias}, {j, BlockKind::kPose}, {j, BlockKind::kSpeedBias}},
            input.pre);
  addFactor(new BiasRandomWalkFactor(input.pre->dt_s(), options_.imu), nullptr,
            {{i, BlockKind::kSpeedBias}, {j, BlockKind::kSpeedBias}});
  addUnaryFactors(j, input.gnss, input.zupt, input.w_b_radps);
  if (input.satellites) addSatelliteFactors(j, *input.satellites, input.w_b_radps);
  reintegrateIfNeeded();
  summary->build_time_s = secondsSince(t_start);

  const auto t_solve = Clock::now();
  solve(summary);
  reweightSatellites();
  // Robust window: while fixes are disputed the window is held long and re-solved
  // with the Cauchy loss (smoother_solve.cc). Its solution is the next update's
  // starting point, and the fixes leaving the window are marginalized with their
  // Cauchy weight (a ramp the window rejected must not come back through the prior).
  const bool robust = robustWindowActive(input.t_ns);
  bool cauchy_installed = false;
  if (robust) {
    const RefineResult r = refineRobust(1, options_.robust_window_min_scale_m, /*keep_loss=*/true);
    cauchy_installed = r.applied;
    summary->robust_window = true;
    summary->refine_iterations = r.iterations;
    summary->refine_applied = r.applied;
  }
  summary->solve_time_s = secondsSince(t_solve);

  const auto t_marg = Clock::now();
  const double lag_s = robust ? std::max(options_.lag_s, options_.robust_window_s) : options_.lag_s;
  // A window dropping back from the robust length sheds its surplus over several
  // updates (each marginalization is linear in the window's factors).
  for (int n = 0; n < kMaxMarginalizationsPerUpdate && nodes_.size() > 2 && std::isfinite(lag_s) &&
                  nsToSeconds(nodes_.back()->t_ns - nodes_[1]->t_ns) >= lag_s;
       ++n) {
    marginalizeOldest(summary);
  }
  if (cauchy_installed) restoreGnssLosses();
  summary->marginalization_time_s = secondsSince(t_marg);
  summary->state_id = j->id;
  summary->window_size = windowSize();
  releaseSmoothed();
  summary->total_time_s = secondsSince(t_start);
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
  for (const auto& rec : factors_) {
    double s = 0.0;
    if (!rec->touches(&node) || !evaluateSquared(*rec, &s)) continue;
    double rho[3] = {s, 1.0, 0.0};
    if (rec->loss != nullptr) rec->loss->Evaluate(s, rho);
    cost += 0.5 * rho[0];
  }
  return cost;
}

bool FixedLagSmoother::evaluateSquared(const FactorRecord& rec, double* s) const {
  std::vector<const double*>& params = eval_params_;  // scratch kept across calls
  std::vector<double>& r = eval_residuals_;
  params.clear();
  for (const auto& b : rec.blocks) params.push_back(b.first->data(b.second));
  r.resize(static_cast<std::size_t>(rec.cost->num_residuals()));
  if (!rec.cost->Evaluate(params.data(), r.data(), nullptr)) return false;
  *s = 0.0;
  for (double v : r) *s += v * v;
  return true;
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

void FixedLagSmoother::finish() {
  last_refine_ = std::isinf(options_.lag_s) ? refineRobust(kBatchRefineStages, options_.batch_refine_min_scale_m) : RefineResult{};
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

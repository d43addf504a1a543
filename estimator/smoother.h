// FixedLagSmoother: the RTFGO factor graph over a sliding window of nodes.
//
// One node per GNSS epoch (plus outage nodes), each {pose[7], speed_bias[9]}
// (state_layout.h). Factors: linear prior (initial or from marginalization),
// IMU preintegration + bias random walk between consecutive nodes, GNSS
// position (robust), optional GNSS velocity, ZUPT and NHC. States older than
// lag_s are marginalized by Schur complement into a LinearPriorFactor on the
// next node (marginalization.h); the robust weight of a GNSS fix is kept.
//
// A 15x15 "filter" covariance of the newest node is carried alongside by
// linearized recursion (P_j = B⁻¹(A P_i Aᵀ + I)B⁻ᵀ from the whitened IMU+bias
// Jacobians, then a Kalman update per measurement); it feeds chi^2 gating and
// the covariance of the outputs without an expensive marginal covariance solve.
//
// Implemented in smoother.cc (window, prediction, outputs), smoother_factors.cc
// (measurement factors), smoother_solve.cc (solve, batch refinement) and
// smoother_marginalize.cc; Node and FactorRecord: smoother_internal.h.
#pragma once

#include <ceres/ceres.h>

#include <deque>
#include <memory>
#include <optional>
#include <vector>

#include "estimator/chain_solver.h"
#include "estimator/earth_model.h"
#include "estimator/factors/linear_prior_factor.h"
#include "estimator/factors/pseudorange_factor.h"
#include "estimator/factors/range_rate_factor.h"
#include "estimator/math/nav_state.h"
#include "estimator/preintegration.h"
#include "rtfgo/estimator.h"
#include "rtfgo/options.h"

namespace rtfgo {

using Matrix15d = Eigen::Matrix<double, 15, 15>;

// A GNSS position measurement expressed in the world frame.
struct GnssMeasurement {
  Eigen::Vector3d z_w = Eigen::Vector3d::Zero();           // antenna position, m
  Eigen::Matrix3d cov_w_m2 = Eigen::Matrix3d::Identity();  // scaled covariance, m^2
  double noise_scale = 1.0;                                 // the online noise scale in cov_w_m2, 1
  bool has_velocity = false;
  Eigen::Vector3d z_v_w = Eigen::Vector3d::Zero();          // antenna velocity, m/s
  Eigen::Matrix3d cov_v_w = Eigen::Matrix3d::Identity();    // (m/s)^2
  Eigen::Vector3d w_b_radps = Eigen::Vector3d::Zero();      // rate at the epoch (lever-arm term)
};

// A tightly coupled epoch, screened (estimator_satellites.cc): pseudoranges with at
// least one row left after their clocks (or none), range rates of at least two
// satellites (or none). World frame.
struct SatelliteRows {
  std::vector<PseudorangeRow> pseudoranges;
  std::vector<RangeRateRow> range_rates;
  bool empty() const { return PseudorangeFactor::residualCount(pseudoranges) <= 0 && range_rates.size() < 2; }
};

// Everything needed to append one node.
struct NodeInput {
  TimeNs t_ns = 0;
  std::shared_ptr<Preintegration> pre;      // from the newest node to t_ns
  std::optional<GnssMeasurement> gnss;      // accepted fix (after gating)
  bool zupt = false;                        // stationary at the node
  Eigen::Vector3d w_b_radps = Eigen::Vector3d::Zero();  // bias-corrected body rate at t_ns (NHC point term), rad/s
  bool is_gnss_epoch = false;               // a GNSS epoch (counts for tau), even if the fix was gated
  std::shared_ptr<const SatelliteRows> satellites;  // tightly coupled measurements (nullptr: none)
};

// A node as released to the outside world.
struct NodeOutput {
  std::int64_t id = -1;
  NavState x;
  Matrix15d P = Matrix15d::Zero();
  bool is_gnss_epoch = false;
  bool has_fix = false;                      // an accepted GNSS fix is attached
  int refined_epochs = 0;
  double state_cost = 0.0;  // ½Σρ(|r|²) of the factors touching the node, at release, 1
  EstimateLatency latency;
};

class FixedLagSmoother {
 public:
  FixedLagSmoother(const EstimatorOptions& options, const EarthModel& earth);
  const EarthModel& earth() const { return earth_; }
  ~FixedLagSmoother();

  bool initialized() const { return !nodes_.empty(); }
  // Starts the graph with one node and a Gaussian prior (covariance P0, order [p θ v ba bg]).
  // false (and nothing started) if P0 has no Cholesky factor (not positive definite or
  // not finite): its prior would be NaN.
  bool initialize(const NavState& x0, const Matrix15d& P0, bool is_gnss_epoch,
                  const std::optional<GnssMeasurement>& gnss);
  // Drops everything (after a reset). Final states already released are kept by the caller.
  void clear();

  // Newest node state and its filter covariance.
  const NavState& newest() const;
  const Matrix15d& newestCovariance() const;
  TimeNs newestTime() const;
  std::int64_t newestId() const;

  // IMU prediction from the newest node over `pre` (the state only, and with its covariance).
  NavState predictState(const Preintegration& pre) const;
  void predict(const std::shared_ptr<const Preintegration>& pre, NavState* x, Matrix15d* P) const;

  // Appends a node, solves, marginalizes; fills the summary's solver fields.
  void addNode(const NodeInput& input, UpdateSummary* summary);

  // Nodes whose smoothing latency is reached since the last call; and nodes
  // that left the window (final). finish() releases the whole window as final.
  std::vector<NodeOutput> takeSmoothed();
  std::vector<NodeOutput> takeFinal();
  // Releases the whole window; with lag inf first re-solves it with the batch
  // refinement's Cauchy loss (options.batch_refine_cauchy_scale, refineRobust()).
  // With a fixed lag the same loss re-solves every update while the robust window is
  // active (options.robust_window_s; UpdateSummary::robust_window).
  void finish();
  // What the batch refinement of the last finish() did.
  struct RefineResult {
    bool applied = false;  // all stages solved; false: the Huber solution was kept (or refinement off)
    int stages = 0;        // graduated non-convexity stages run
    int iterations = 0;    // solver iterations over all stages
  };
  const RefineResult& lastRefine() const { return last_refine_; }

  int windowSize() const { return static_cast<int>(nodes_.size()); }
  // ½Σρ(|r|²) of the factors touching the newest node, at the current solution.
  double newestStateCost() const { return stateCost(*nodes_.back()); }
  // The antenna lever arm in use: the online estimate when estimate_lever_arm
  // is on (after the last solve), else options.l_b_ant_m. Body frame, m.
  Eigen::Vector3d leverArm() const;
  // The IMU-to-GNSS time offset in use (IMU stamp minus GNSS time of the same
  // instant, s): the online estimate when estimate_time_offset is on, else
  // options.time_offset_s (GnssPositionTimeOffsetFactor).
  double timeOffset() const;
  // Body -> vehicle rotation for the NHC of the nodes added from now on (the online
  // mount calibration refines it; factors already in the window keep theirs).
  void setVehicleRotation(const Eigen::Matrix3d& R_v_b) { options_.R_v_b = R_v_b; }
  // IMU -> non-holonomic point lever arm (body frame, m) for the NHC of the nodes added
  // from now on (refined online like the mount).
  void setNhcPoint(const Eigen::Vector3d& l_b_nhc_m) { options_.l_b_nhc_m = l_b_nhc_m; }

 private:
  struct Node;
  struct FactorRecord;
  void addFactor(ceres::CostFunction* cost, ceres::LossFunction* loss,
                 std::vector<std::pair<Node*, BlockKind>> blocks, std::shared_ptr<Preintegration> pre = nullptr);
  void addGnssPositionFactor(Node* node, const GnssMeasurement& gnss);
  void addUnaryFactors(Node* node, const std::optional<GnssMeasurement>& gnss, bool zupt, const Eigen::Vector3d& w_b_radps);
  void addSatelliteFactors(Node* node, const SatelliteRows& rows, const Eigen::Vector3d& w_b_radps);
  // Per-satellite Cauchy weights of the tightly coupled factors at the current solution
  // (iteratively reweighted least squares over the updates: each node's factor is
  // reweighted at every update it spends in the window).
  void reweightSatellites();
  static constexpr double kSatelliteCauchyScale = 2.0;  // in σ, 1
  void kalmanUpdate(Node* node, const Eigen::MatrixXd& H, const Eigen::MatrixXd& R);
  void reintegrateIfNeeded();
  bool solve(UpdateSummary* summary);
  double solveTimeCap() const;  // per solve, s: options.max_solve_time_s; in batch at least kRefineSolveTime_s
  ceres::LossFunction* makeGnssLoss() const;  // the configured GNSS loss (nullptr: none)
  // Re-solve with the Cauchy loss by continuation over `stages` scales, ending at
  // options.batch_refine_cauchy_scale, per fix at least min_scale_m / sigma_fix;
  // restores the solution if a stage fails.
  // keep_loss: leave the Cauchy losses installed after a successful refinement
  // (restoreGnssLosses() puts the configured loss back).
  RefineResult refineRobust(int stages, double min_scale_m, bool keep_loss = false);
  void restoreGnssLosses();
  static constexpr int kMaxMarginalizationsPerUpdate = 8;  // a shrinking window sheds at most this many nodes per update
  // Robust window (options.robust_window_s): true while the window holds a disputed
  // fix or held one within robust_window_hold_s; updates the hold.
  bool robustWindowActive(TimeNs t_ns);
  bool holdsDisputedFix() const;  // a GNSS position factor beyond robust_window_trigger
  bool evaluateSquared(const FactorRecord& rec, double* s) const;  // |r|² at the current solution
  static constexpr int kBatchRefineStages = 3;        // c = 4c_f, 2c_f, c_f
  static constexpr int kRefineIterations = 30;        // per refinement stage
  static constexpr double kRefineSolveTime_s = 10.0;  // per refinement stage, s
  RefineResult last_refine_;
  TimeNs robust_until_ns_ = 0;  // robust window held until this time (0: not held)
  mutable std::vector<const double*> eval_params_;  // evaluateSquared() scratch
  mutable std::vector<double> eval_residuals_;
  void marginalizeOldest(UpdateSummary* summary);
  void releaseSmoothed();
  NodeOutput output(const Node& node) const;
  double stateCost(const Node& node) const;

  EstimatorOptions options_;
  EarthModel earth_;  // gravity and Earth rate of the world frame (earth_model.h)
  ceres::Problem::Options problem_options_;
  std::unique_ptr<ceres::Problem> problem_;
  std::deque<std::unique_ptr<Node>> nodes_;
  std::unique_ptr<Node> lever_;     // lever-arm block holder (estimate_lever_arm), not a window node
  Eigen::Vector3d lever_estimate_;  // kept across clear()
  std::unique_ptr<Node> time_offset_;  // time-offset block holder (estimate_time_offset), not a window node
  double time_offset_estimate_;        // kept across clear(), s
  std::vector<std::unique_ptr<FactorRecord>> factors_;
  std::int64_t next_id_ = 0;
  int gnss_epochs_ = 0;  // GNSS epochs seen since initialize()
  std::vector<NodeOutput> smoothed_out_, final_out_;
  // Chain solver and its factor list, kept across updates (no allocation per solve).
  std::unique_ptr<ChainSolver> chain_solver_;
  std::vector<ChainFactor> chain_factors_;
  std::vector<double*> chain_poses_, chain_sbs_;
  std::vector<ChainGlobal> chain_globals_;
};

}  // namespace rtfgo

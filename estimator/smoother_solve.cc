// FixedLagSmoother: re-integration, the window solve (chain solver, Ceres as the
// fallback) and the batch refinement of finish() (graduated non-convexity).
#include <algorithm>
#include <cmath>
#include <vector>

#include "estimator/chain_solver.h"
#include "estimator/smoother.h"
#include "estimator/smoother_internal.h"

namespace rtfgo {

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

// The wall-time cap keeps a real-time update bounded; a batch (lag inf) has no deadline,
// and a cap there would make its result depend on the machine's load (a whole-trajectory
// solve at the end of UrbanNav takes ~10 ms per iteration), so it gets kRefineSolveTime_s.
double FixedLagSmoother::solveTimeCap() const {
  return std::isinf(options_.lag_s) ? std::max(options_.max_solve_time_s, kRefineSolveTime_s) : options_.max_solve_time_s;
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
    co.max_time_s = solveTimeCap();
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
  o.max_solver_time_in_seconds = solveTimeCap();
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

// Batch refinement (lag inf). The window solves use a convex loss (Huber) because a
// filter cannot come back to a fix it ignored; the batch has the whole trajectory, so
// its last solve may use a redescending Cauchy loss on the GNSS position factors,
// ρ(s) = c² log(1 + s/c²) on the whitened s = |r|², weight 1/(1 + s/c²): fixes the
// IMU trajectory disproves stop pulling (the M8T's 100 m ramps, canyon jumps). A
// redescending loss has local minima; what keeps it near the right one is the warm
// start from the window's own (Huber) solution and a continuation in the scale,
// c = 4c_f, 2c_f, c_f, each solve starting from the one before (in the spirit of
// graduated non-convexity, Black & Rangarajan 1996, without its convex first stage).
// Per fix the scale is at least batch_refine_min_scale_m / σ_fix: a residual of a few
// centimetres is no outlier, however small the receiver's (floored) σ.
FixedLagSmoother::RefineResult FixedLagSmoother::refineRobust(int stages, double min_scale_m, bool keep_loss) {
  RefineResult result;
  const double c_final = options_.batch_refine_cauchy_scale;
  if (!(c_final > 0.0) || options_.gnss_loss == RobustLoss::kNone || nodes_.size() < 2 || stages < 1) {
    return result;
  }
  // A failed stage leaves the window's solution, untouched.
  std::vector<std::pair<double*, int>> blocks;
  for (auto& n : nodes_) blocks.insert(blocks.end(), {{n->pose, kPoseSize}, {n->sb, kSpeedBiasSize}});
  if (lever_) blocks.emplace_back(lever_->lever, kLeverArmSize);
  if (time_offset_) blocks.emplace_back(time_offset_->td, kTimeOffsetSize);
  std::vector<double> saved_values;
  for (const auto& [ptr, size] : blocks) saved_values.insert(saved_values.end(), ptr, ptr + size);
  auto allFinite = [&blocks]() {
    return std::all_of(blocks.begin(), blocks.end(), [](const auto& b) {
      return std::all_of(b.first, b.first + b.second, [](double x) { return std::isfinite(x); });
    });
  };
  std::vector<std::pair<ceres::LossFunctionWrapper*, double>> losses;  // GNSS position factors, fix σ
  for (auto& f : factors_) {
    if (f->gnss_loss != nullptr) losses.emplace_back(f->gnss_loss, f->gnss_sigma_m);
  }
  const EstimatorOptions saved_options = options_;
  options_.max_iterations = kRefineIterations;
  bool ok = !losses.empty();
  for (double c = std::ldexp(c_final, stages - 1); ok && c >= c_final * 0.99; c *= 0.5) {
    for (auto& [loss, sigma_m] : losses) {
      const double c_fix = sigma_m > 0.0 ? std::max(c, min_scale_m / sigma_m) : c;
      loss->Reset(new ceres::CauchyLoss(c_fix), ceres::TAKE_OWNERSHIP);
    }
    reintegrateIfNeeded();  // the whole trajectory may move the biases past the threshold
    UpdateSummary s;
    ok = solve(&s) && s.solver_usable && allFinite();
    result.iterations += s.iterations;
    ++result.stages;
  }
  options_ = saved_options;
  // Back to the configured loss (the released states' state_cost is evaluated with
  // it), unless the caller marginalizes with the Cauchy weights first.
  if (!ok || !keep_loss) restoreGnssLosses();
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

void FixedLagSmoother::restoreGnssLosses() {
  for (auto& f : factors_) {
    if (f->gnss_loss != nullptr) f->gnss_loss->Reset(makeGnssLoss(), ceres::TAKE_OWNERSHIP);
  }
}

// Robust window (fixed lag). A receiver that ramps away for a minute (the M8T's 6 m/s
// drifts) outvotes the IMU inside a 10 s window, and the convex Huber loss lets it;
// the batch refinement above rejects such ramps because it sees the snap-back that
// disproves them. While the window holds a disputed fix (whitened squared residual
// after the Huber solve above options.robust_window_trigger) and for
// robust_window_hold_s after the last one, the smoother keeps up to robust_window_s
// of states and re-solves every update with one Cauchy stage at the batch scale, so
// the fixes of the last minutes vote against the ramp. Clean receivers (their σ
// honest or conservative, as F9P, RTK and the walk's) never trigger it, and their
// results are those of the plain lag; honest ones (true σ) rarely, at p = 0.999.
bool FixedLagSmoother::holdsDisputedFix() const {
  for (const auto& f : factors_) {
    // s is whitened by the covariance the factor uses: the receiver's × gnss_cov_scale
    // × the online noise scale λ. The test is against the receiver's own claim,
    // s · gnss_cov_scale · λ ~ χ²(3) for an honest receiver (smaller after the solve),
    // since both scales widen exactly when a receiver misbehaves.
    double s = 0.0;
    if (f->gnss_loss != nullptr && evaluateSquared(*f, &s) &&
        s * options_.gnss_cov_scale * f->gnss_noise_scale > options_.robust_window_trigger) {
      return true;
    }
  }
  return false;
}

bool FixedLagSmoother::robustWindowActive(TimeNs t_ns) {
  if (!(options_.robust_window_s > options_.lag_s) || std::isinf(options_.lag_s) ||
      !(options_.batch_refine_cauchy_scale > 0.0) || options_.gnss_loss == RobustLoss::kNone) {
    return false;
  }
  // A window younger than the lag (after a start, reset or re-anchor) has no history
  // for the robust loss to use, and its residuals reflect the initialization, not
  // the receiver: it is not tested.
  const bool young = nsToSeconds(nodes_.back()->t_ns - nodes_.front()->t_ns) < options_.lag_s;
  if (!young && holdsDisputedFix()) robust_until_ns_ = t_ns + secondsToNs(options_.robust_window_hold_s);
  return robust_until_ns_ != 0 && t_ns <= robust_until_ns_;
}

}  // namespace rtfgo

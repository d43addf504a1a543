// Estimator::Impl: the outputs. Real-time (current) estimates from the newest node
// and the running IMU preintegration; smoothed and final estimates from the nodes
// the smoother releases.
#include <algorithm>
#include <chrono>
#include <iterator>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include "estimator/estimator_impl.h"

namespace rtfgo {
namespace {

constexpr double kMaxExtrapolation_s = 0.1;

// Status of a released node: fused (an accepted fix is attached) or propagating
// (IMU/motion only); kNoSolution for a node released by the end of its window
// (reset, re-anchor, end of stream) more than max_propagation_s after the window's
// last accepted fix: no later fix of that window bridges it, so it is a pure
// IMU extrapolation, as the real-time output would say.
EstimateStatus releasedStatus(const NodeOutput& n, TimeNs unbridged_after_ns, double max_propagation_s) {
  if (n.has_fix) return EstimateStatus::kFused;
  if (unbridged_after_ns != std::numeric_limits<TimeNs>::min() &&
      nsToSeconds(n.x.t_ns - unbridged_after_ns) > max_propagation_s) {
    return EstimateStatus::kNoSolution;
  }
  return EstimateStatus::kPropagating;
}

}  // namespace

bool Estimator::Impl::degradedAt(TimeNs t_ns) const {
  // The latest disputed fix at or before t_ns, and whether t_ns is within the hold after it.
  auto it = std::upper_bound(disputed_fix_t_ns.begin(), disputed_fix_t_ns.end(), t_ns);
  if (it == disputed_fix_t_ns.begin()) return false;
  return t_ns - *std::prev(it) <= secondsToNs(EstimateIntegrity::kDegradedHold_s);
}

Estimate Estimator::Impl::toEstimate(const NavState& x, const Matrix15d& P, EstimateStatus status,
                                     EstimateKind kind) const {
  Estimate e;
  e.t_ns = x.t_ns;
  e.status = status;
  e.kind = kind;
  e.q_w_b = x.q_w_b;
  // States live on the IMU clock: the state stamped t is the vehicle at GNSS time
  // t − t_d, so the position at GNSS time t is t_d later (first order, as in
  // GnssPositionTimeOffsetFactor; attitude and velocity change by ω t_d and a t_d,
  // which are not applied).
  e.p_w_b = x.p_w_b + x.q_w_b * options.l_b_out_m + timeOffset() * x.v_w;
  if (frame.valid()) frame.toLlh(e.p_w_b, &e.lat_deg, &e.lon_deg, &e.h_m);
  e.v_w = x.v_w;
  e.b_a = x.b_a;
  e.b_g = x.b_g;
  e.cov_p_m2 = P.block<3, 3>(kIdxP, kIdxP);
  // The smoother weighs its fixes as independent, so its covariance shrinks with every
  // fix; a receiver's error is correlated over minutes (multipath, atmosphere, its own
  // filter), and what it shares from fix to fix no averaging removes. The output
  // therefore keeps the newest fix's covariance on top: a consider term, as for an
  // unestimated bias with that covariance (the estimate itself is unchanged).
  // Tightly coupled, receiver_cov_w_m2 is the newest epoch's own position covariance at
  // the learnt scatter (estimator_satellites.cc).
  if (options.output_consider_gnss_error && receiver_cov_w_m2) e.cov_p_m2 += *receiver_cov_w_m2;
  const Eigen::Matrix2d P_h = e.cov_p_m2.topLeftCorner<2, 2>();
  const double semi_major2 = 0.5 * (P_h.trace() + std::hypot(P_h(0, 0) - P_h(1, 1), 2.0 * P_h(0, 1)));
  e.integrity.protection_h_m = EstimateIntegrity::kH * std::sqrt(std::max(0.0, semi_major2));
  e.integrity.protection_v_m = EstimateIntegrity::kV * std::sqrt(std::max(0.0, e.cov_p_m2(2, 2)));
  e.integrity.degraded = degradedAt(x.t_ns);
  e.cov_theta_rad2 = P.block<3, 3>(kIdxTheta, kIdxTheta);
  // Tightly coupled: the window weighs its range rates at the configured σ while they
  // scatter wider and persist (satellite_noise_scale.h, with its time-correlation
  // inflation); the output velocity covariance carries that scale.
  e.cov_v_m2ps2 = P.block<3, 3>(kIdxV, kIdxV) * satellite_vel_cov_scale;
  e.latency.measurement_t_ns = last_accepted_fix_t_ns == std::numeric_limits<TimeNs>::min() ? 0 : last_accepted_fix_t_ns;
  e.latency.solve_time_s = last_summary.total_time_s;
  e.latency.iterations = last_summary.iterations;
  e.latency.window_size = last_summary.window_size;
  e.latency.tau = options.smoothing_latency;
  e.latency.lag_s = options.lag_s;
  e.latency.since_last_fix_s = last_accepted_fix_t_ns == std::numeric_limits<TimeNs>::min()
                                   ? std::numeric_limits<double>::infinity()
                                   : nsToSeconds(x.t_ns - last_accepted_fix_t_ns);
  e.latency.fixes_rejected = static_cast<int>(counters.gnss_gated);
  e.latency.state_cost = newest_state_cost;  // current: the state it propagates from
  return e;
}

void Estimator::Impl::collectOutputs(TimeNs unbridged_after_ns) {
  auto release = [&](std::vector<NodeOutput> nodes, EstimateKind kind, std::vector<Estimate>* out) {
    for (const NodeOutput& n : nodes) {
      Estimate e = toEstimate(n.x, n.P, releasedStatus(n, unbridged_after_ns, options.max_propagation_s), kind);
      e.state_id = n.id;
      e.latency.refined_epochs = n.refined_epochs;
      e.latency.state_cost = n.state_cost;
      out->push_back(e);
    }
  };
  release(smoother->takeSmoothed(), EstimateKind::kSmoothed, &smoothed_out);
  release(smoother->takeFinal(), EstimateKind::kFinal, &finals);
}

// Ends the window (reset, re-anchor, end of stream): every node is released.
void Estimator::Impl::releaseWindow() {
  smoother->finish();
  const FixedLagSmoother::RefineResult& r = smoother->lastRefine();
  if (r.stages > 0) {
    ++(r.applied ? counters.refinements : counters.refinements_failed);
    counters.refine_iterations += r.iterations;
  }
  collectOutputs(last_accepted_fix_t_ns);
}

Estimate Estimator::current() const {
  return impl_->imu.empty() ? current(0) : current(impl_->imu.newest());
}

Estimate Estimator::current(TimeNs t_ns) const {
  const Impl& m = *impl_;
  if (m.finished_at) {
    // The stream has ended: the last real-time estimate stays readable at its own
    // time; any other time has no solution.
    Estimate e = *m.finished_at;
    if (t_ns != e.t_ns) {
      e.t_ns = t_ns;
      e.status = EstimateStatus::kNoSolution;
    }
    return e;
  }
  if (!m.smoother || !m.smoother->initialized()) {
    Estimate e;
    e.t_ns = t_ns;
    e.status = m.frame.valid() ? EstimateStatus::kInitializing : EstimateStatus::kNoSolution;
    return e;
  }
  const NavState& node = m.smoother->newest();
  NavState x;
  Matrix15d P;
  EstimateStatus status = EstimateStatus::kPropagating;
  if (t_ns <= node.t_ns) {
    x = node;
    P = m.smoother->newestCovariance();
    if (t_ns == node.t_ns && m.newest_node_fused) status = EstimateStatus::kFused;
    if (t_ns < node.t_ns) status = EstimateStatus::kNoSolution;  // the past: ask for smoothed states
  } else if (m.prop && !m.imu.empty() && t_ns == m.imu.newest()) {
    m.smoother->predict(m.prop, &x, &P);
  } else if (m.prop && !m.imu.empty() && t_ns > m.imu.newest()) {
    // Just past the newest sample: extend the running preintegration with the
    // last measurement held (O(1), the common real-time query).
    if (nsToSeconds(t_ns - m.imu.newest()) > kMaxExtrapolation_s) {
      Estimate e;
      e.t_ns = t_ns;
      e.status = EstimateStatus::kNoSolution;
      return e;
    }
    auto ext = std::make_shared<Preintegration>(*m.prop);
    ext->integrate(nsToSeconds(t_ns - m.imu.newest()), m.imu.back().f_b, m.imu.back().w_b);
    m.smoother->predict(ext, &x, &P);
  } else {
    m.smoother->predict(m.preintegrate(t_ns), &x, &P);  // between the newest node and sample
  }
  x.t_ns = t_ns;
  if (nsToSeconds(t_ns - m.last_accepted_fix_t_ns) > m.options.max_propagation_s) status = EstimateStatus::kNoSolution;
  Estimate e = m.toEstimate(x, P, status, EstimateKind::kCurrent);
  if (status == EstimateStatus::kFused) e.state_id = m.smoother->newestId();
  return e;
}

}  // namespace rtfgo

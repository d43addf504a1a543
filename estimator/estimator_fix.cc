// Estimator::Impl, per GNSS fix: cold start from the initializer, screening
// against the IMU prediction (fix_screen.h), re-anchoring, resets, and the online
// mount calibration from the accepted fixes.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "estimator/estimator_impl.h"
#include "estimator/gnss_measurement.h"
#include "estimator/math/so3.h"

namespace rtfgo {
namespace {

// Fixes accepted after a (re)start before the chi^2 gate applies: until the window
// has converged its predicted covariance is not trustworthy enough to reject with.
constexpr int kGateWarmupFixes = 10;

}  // namespace

// Screens and applies one fix, then records it for the next fix's step test.
void Estimator::Impl::processFix(const GnssFix& fix, std::vector<UpdateSummary>* out) {
  const GnssMeasurement m = applyFix(fix, out);
  if (smoother && smoother->initialized() && smoother->newestTime() == fix.t_ns) {
    const NavState& x = smoother->newest();
    screen.remember(fix.t_ns, m.z_w, antennaAtFix(x, m.w_b_radps));
  }
}

GnssMeasurement Estimator::Impl::applyFix(const GnssFix& fix, std::vector<UpdateSummary>* out) {
  UpdateSummary summary;
  summary.t_ns = fix.t_ns;
  summary.from_gnss = true;
  if (!frame.valid()) {
    frame = LocalFrame(fix.lat_deg, fix.lon_deg, fix.h_m);
    g_w = Eigen::Vector3d(0.0, 0.0, -normalGravity(fix.lat_deg, fix.h_m));
    const EarthModel earth = options.earth_rotation ? EarthModel::wgs84(frame) : EarthModel::flat(g_w);
    init = std::make_unique<Initializer>(options, g_w, earth.w_ie_w());
    smoother = std::make_unique<FixedLagSmoother>(options, earth);
  }
  GnssMeasurement m = gnssMeasurement(fix, frame, options, noise_scale.scale(), imu);
  summary.gnss_noise_scale = m.noise_scale;
  recent_fixes.push_back(InitFix{fix.t_ns, m.z_w, m.cov_w_m2, m.has_velocity, m.z_v_w});
  if (recent_fixes.size() > 3) recent_fixes.pop_front();
  if (!smoother->initialized()) {
    // The cold start judges its fixes by the receiver's covariance as configured: a noise
    // scale learnt before a reset would let a run of blunders pass for a line.
    InitFix f{fix.t_ns, m.z_w, fixCovariance(fix, frame, options, 1.0), m.has_velocity, m.z_v_w};
    std::optional<InitResult> r = init->addFix(f, imu);
    if (!r) {
      summary.status = EstimateStatus::kInitializing;
      summary.rejection_reason = "initializing";
      out->push_back(summary);
      return m;
    }
    // The initializer places the IMU at the fix with the configured lever arm; the
    // fix sees the antenna of the lever arm in use, t_d later (antennaAtFix).
    r->x0.p_w_b += m.z_w - antennaAtFix(r->x0, m.w_b_radps);
    // The start was judged by the configured covariance; its prior weighs like the fixes
    // that follow (with the noise scale learnt before a reset).
    r->P0.block<3, 3>(kIdxP, kIdxP) = m.cov_w_m2;
    const auto t0 = std::chrono::steady_clock::now();
    if (!smoother->initialize(r->x0, r->P0, true, m)) {
      summary.status = EstimateStatus::kInitializing;
      summary.rejection_reason = "initial covariance not positive definite";
      out->push_back(summary);
      return m;
    }
    receiver_cov_w_m2 = m.cov_w_m2;
    last_fix_quality = m.quality;
    satellite_vel_cov_scale = 1.0;
    fixes_since_start = 1;
    last_accepted_fix_t_ns = fix.t_ns;
    newest_node_fused = true;
    summary.fix_accepted = true;
    summary.state_id = smoother->newestId();
    summary.window_size = smoother->windowSize();
    summary.total_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    summary.status = EstimateStatus::kFused;
    last_summary = summary;
    newest_state_cost = smoother->initialized() ? smoother->newestStateCost() : 0.0;
    ++counters.gnss_accepted;
    collectOutputs();
    resetPropagation();
    out->push_back(summary);
    return m;
  }
  if (fix.t_ns <= smoother->newestTime()) {
    summary.rejection_reason = "fix older than the newest state";
    ++counters.gnss_rejected_input;
    out->push_back(summary);
    return m;
  }
  addOutageNodes(fix.t_ns, out);
  if (!smoother->initialized()) return m;  // an outage node failed and reset the session
  // Screening against the IMU prediction (antenna position): absolute chi^2 gate
  // and fix-to-fix step test (fix_screen.h).
  NavState x_pred;
  Matrix15d P_pred;
  std::shared_ptr<Preintegration> pre = preintegrate(fix.t_ns);  // reused by the node below
  smoother->predict(pre, &x_pred, &P_pred);
  const Eigen::Matrix3d R_w_b = x_pred.q_w_b.toRotationMatrix();
  Eigen::Matrix<double, 3, 15> H = Eigen::Matrix<double, 3, 15>::Zero();
  H.block<3, 3>(0, kIdxP).setIdentity();
  const Eigen::Vector3d l_b_ant = smoother->leverArm();
  const double t_d = timeOffset();
  H.block<3, 3>(0, kIdxTheta) = -R_w_b * (so3::hat(l_b_ant) + t_d * so3::hat(m.w_b_radps.cross(l_b_ant)));
  H.block<3, 3>(0, kIdxV) = t_d * Eigen::Matrix3d::Identity();
  const Eigen::Vector3d p_ant_pred_w = antennaAtFix(x_pred, m.w_b_radps);
  const Eigen::Vector3d nu = m.z_w - p_ant_pred_w;
  const Eigen::Matrix3d HPHt = H * P_pred * H.transpose();
  const Eigen::Matrix3d S = HPHt + m.cov_w_m2;
  summary.nis = nu.dot(S.ldlt().solve(nu));
  // The noise scale learns from every screened fix, against the covariance as
  // configured (m.cov_w_m2 carries the scale learnt from the fixes before).
  const Eigen::Matrix3d cov_configured = fixCovariance(fix, frame, options, 1.0);
  noise_scale.update(fix.t_ns, nu, HPHt, cov_configured);
  // Fixes that agree with each other, not with the state, win (fix_consensus.h).
  consensus.add(fix.t_ns, nu, cov_configured);
  // Disputed against the receiver's covariance as configured: the learnt noise scale
  // makes a drifted state look consistent with fixes it can no longer follow.
  const Eigen::Matrix3d S_configured = HPHt + cov_configured;
  const bool disputed = options.gnss_chi2_gate > 0.0 && nu.dot(S_configured.ldlt().solve(nu)) > options.gnss_chi2_gate;
  if (disputed) {
    disputed_fix_t_ns.push_back(fix.t_ns);
    if (disputed_fix_t_ns.size() > kMaxDisputedFixes) disputed_fix_t_ns.pop_front();
  }
  std::optional<Consensus> c;
  if (disputed) c = consensus.find(fix.t_ns, HPHt, P_pred.block<3, 3>(kIdxV, kIdxV));
  if (c) {
    screen.clear();
    noise_scale.restart(c->receiver_scale);
    reanchorAtConsensus(fix, m, *c, &summary);
    out->push_back(summary);
    return m;
  }
  const bool gate_on = options.gnss_chi2_gate > 0.0 && fixes_since_start >= kGateWarmupFixes;
  const FixDecision d =
      screen.decide(gate_on ? std::optional<double>(summary.nis) : std::nullopt,
                    screen.stepNis(fix.t_ns, m.z_w, p_ant_pred_w, smoother->newestCovariance().block<3, 3>(kIdxV, kIdxV)),
                    nsToSeconds(fix.t_ns - last_accepted_fix_t_ns));
  if (d.action == FixAction::kReanchor && !d.motion_verified && !m.has_velocity &&
      nsToSeconds(fix.t_ns - last_accepted_fix_t_ns) > options.reanchor_outage_s) {
    // After a long outage the IMU-only velocity and heading are no reference (M8T SPP,
    // 72 s: 150 m/s off with a claimed sigma of 15 m/s), and one fix is no position
    // either: start cold, as at the first fix, from a line of consistent fixes
    // (initializer.h); the noise scale learnt so far is kept, the biases start again.
    reset("no accepted fix for " + std::to_string(nsToSeconds(fix.t_ns - last_accepted_fix_t_ns)) + " s: cold start",
          &summary);
    out->push_back(summary);
    recent_fixes.pop_back();  // applyFix records it again
    return applyFix(fix, out);
  }
  if (d.action == FixAction::kReanchor) {
    reanchor(fix, m, d.reason, !d.motion_verified, &summary);
    out->push_back(summary);
    return m;
  }
  const bool accept = d.action == FixAction::kAccept;
  if (!accept) {
    ++counters.gnss_gated;
    summary.rejection_reason = d.reason;
  }
  addNode(fix.t_ns, accept ? std::optional<GnssMeasurement>(m) : std::nullopt, true, &summary, std::move(pre));
  if (summary.reset) {
    out->push_back(summary);
    return m;
  }
  summary.fix_accepted = accept;
  summary.status = accept ? EstimateStatus::kFused : EstimateStatus::kPropagating;
  if (accept) {
    receiver_cov_w_m2 = m.cov_w_m2;
    last_fix_quality = m.quality;
    satellite_vel_cov_scale = 1.0;
    ++fixes_since_start;
    last_accepted_fix_t_ns = fix.t_ns;
    ++counters.gnss_accepted;
    calibrateMount(fix.t_ns, m.z_w);
    consecutive_high_nis = summary.nis > options.nis_reset_threshold ? consecutive_high_nis + 1 : 0;
    if (consecutive_high_nis >= options.nis_reset_epochs) {
      reset("persistent inconsistency: NIS above " + std::to_string(options.nis_reset_threshold), &summary);
    }
  }
  out->push_back(summary);
  return m;
}

// Restarts the window at `fix` after a long outage or a run of gated fixes: the
// position comes from the fix, velocity from the last two fixes (if recent),
// attitude and biases from the IMU prediction with widened uncertainty.
// velocity_from_fixes: replace the predicted velocity by the last two fixes' (when the
// prediction is not known to move like the fixes); otherwise keep the prediction's.
void Estimator::Impl::reanchor(const GnssFix& fix, const GnssMeasurement& m, const std::string& why,
                               bool velocity_from_fixes, UpdateSummary* summary) {
  const auto t0 = std::chrono::steady_clock::now();
  NavState x;
  Matrix15d P;
  smoother->predict(preintegrate(fix.t_ns), &x, &P);
  x.t_ns = fix.t_ns;
  const NavState x_pred = x;
  double sv = std::max(0.2, std::sqrt(P.block<3, 3>(kIdxV, kIdxV).diagonal().maxCoeff()));
  if (velocity_from_fixes) sv = 5.0;
  if (velocity_from_fixes && recent_fixes.size() >= 2) {
    const InitFix& a = recent_fixes[recent_fixes.size() - 2];
    const InitFix& b = recent_fixes.back();
    const double dt = nsToSeconds(b.t_ns - a.t_ns);
    if (dt > 0.05 && dt < 3.0) {
      x.v_w = (b.z_w - a.z_w) / dt;
      sv = std::sqrt((a.cov_w_m2.trace() + b.cov_w_m2.trace()) / 3.0) / dt + 1.0;
    }
  }
  if (m.has_velocity) {
    x.v_w = m.z_v_w;
    sv = 0.5;
  }
  x.p_w_b += m.z_w - antennaAtFix(x, m.w_b_radps);  // the fix's antenna position
  Matrix15d P0 = Matrix15d::Zero();
  P0.block<3, 3>(kIdxP, kIdxP) = m.cov_w_m2;
  P0.block<3, 3>(kIdxTheta, kIdxTheta) = P.block<3, 3>(kIdxTheta, kIdxTheta);
  P0.block<3, 3>(kIdxV, kIdxV).diagonal().setConstant(sv * sv);
  P0.block<6, 6>(kIdxBa, kIdxBa) = P.block<6, 6>(kIdxBa, kIdxBa);
  restartWindow(x, x_pred, P0, m, "re-anchored at a fix: " + why, t0, summary);
}

// Restarts the window at a consensus of the recent fixes (fix_consensus.h): the
// predicted state moved by the consensus line (position and velocity), attitude and
// biases kept; the fix of this epoch is attached when it is one of the consensus.
void Estimator::Impl::reanchorAtConsensus(const GnssFix& fix, const GnssMeasurement& m, const Consensus& c,
                                          UpdateSummary* summary) {
  const auto t0 = std::chrono::steady_clock::now();
  NavState x;
  Matrix15d P;
  smoother->predict(preintegrate(fix.t_ns), &x, &P);
  x.t_ns = fix.t_ns;
  const NavState x_pred = x;
  x.p_w_b += c.dp_w;
  x.v_w += c.dv_w;
  Matrix15d P0 = Matrix15d::Zero();
  // The line fit's covariance treats the inliers as independent; receiver errors are
  // not, so the position keeps one fix's uncertainty (the fit's times the inliers).
  P0.block<3, 3>(kIdxP, kIdxP) = c.cov_p_m2 * c.inliers;
  P0.block<3, 3>(kIdxTheta, kIdxTheta) = P.block<3, 3>(kIdxTheta, kIdxTheta);
  P0.block<3, 3>(kIdxV, kIdxV) = c.cov_v_m2ps2 * c.inliers + P.block<3, 3>(kIdxV, kIdxV);
  P0.block<6, 6>(kIdxBa, kIdxBa) = P.block<6, 6>(kIdxBa, kIdxBa);
  char why[160];
  std::snprintf(why, sizeof(why), "consensus of %d fixes over %.1f s (%d agreed with the state): moved %.1f m",
                c.inliers, c.span_s, c.agree_with_state, c.dp_w.norm());
  restartWindow(x, x_pred, P0, c.newest_is_inlier ? std::optional<GnssMeasurement>(m) : std::nullopt, why, t0, summary);
  if (!c.newest_is_inlier && smoother->initialized()) {
    summary->fix_accepted = false;
    summary->status = EstimateStatus::kPropagating;
    summary->rejection_reason = "not one of the consensus";
    ++counters.gnss_gated;
    --counters.gnss_accepted;
  }
}

// Starts the window again at x (covariance P0, attitude sigma floored at 0.1 rad),
// with the fix m attached if given: the re-anchor's common end.
void Estimator::Impl::restartWindow(const NavState& x, const NavState& x_pred, Matrix15d P0,
                                    const std::optional<GnssMeasurement>& m, const std::string& why,
                                    std::chrono::steady_clock::time_point t0, UpdateSummary* summary) {
  P0.block<3, 3>(kIdxTheta, kIdxTheta).diagonal() = P0.block<3, 3>(kIdxTheta, kIdxTheta).diagonal().cwiseMax(0.1 * 0.1);
  releaseWindow();
  if (!smoother->initialize(x, P0, true, m)) {
    reset("re-anchor covariance not positive definite (" + why + ")", summary);
    return;
  }
  const NavState& x_new = smoother->newest();  // after the first solve
  consensus.correct(x.t_ns, x_new.p_w_b - x_pred.p_w_b, x_new.v_w - x_pred.v_w);
  fixes_since_start = 1;
  consecutive_high_nis = 0;
  ++counters.resets;
  summary->reset = true;
  summary->reset_reason = why;
  summary->fix_accepted = true;
  summary->state_id = smoother->newestId();
  summary->window_size = smoother->windowSize();
  summary->status = EstimateStatus::kFused;
  summary->total_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  last_summary = *summary;
  newest_state_cost = smoother->initialized() ? smoother->newestStateCost() : 0.0;
  if (m) {
    last_accepted_fix_t_ns = x.t_ns;
    receiver_cov_w_m2 = m->cov_w_m2;
    last_fix_quality = m->quality;
  }
  newest_node_fused = m.has_value();
  ++counters.gnss_accepted;
  collectOutputs();
  resetPropagation();
  imu.dropBefore(x.t_ns - secondsToNs(std::max(2.0, 2.0 * options.init_static_s)));
}

void Estimator::Impl::reset(const std::string& why, UpdateSummary* summary) {
  if (smoother) {
    releaseWindow();
    smoother->clear();
  }
  init->reset();
  prop.reset();
  screen.clear();
  consensus.clear();
  last_accepted_z.reset();
  consecutive_high_nis = 0;
  disputed_satellite_epochs = 0;
  ++counters.resets;
  summary->reset = true;
  summary->reset_reason = why;
}

// Feeds the GNSS velocity between this accepted fix and the previous one (antenna
// displacement / Δt, minus the lever-arm term ω × l) in the newest state's body
// frame, with the mean rate over the interval, to the mount calibration; the refined
// R_v_b and NHC point go to the NHC of the next nodes.
void Estimator::Impl::calibrateMount(TimeNs t_ns, const Eigen::Vector3d& z_w) {
  const auto prev = last_accepted_z;
  last_accepted_z = std::make_pair(t_ns, z_w);
  if (!options.nhc || !(options.nhc_mount_calibration || options.nhc_point_calibration) || !prev ||
      fixes_since_start < kGateWarmupFixes)
    return;
  const double dt_s = nsToSeconds(t_ns - prev->first);
  if (!(dt_s > 0.0)) return;
  const NavState& x = smoother->newest();
  Eigen::Vector3d f_mean, w_mean;
  if (!imu.mean(prev->first, t_ns, &f_mean, &w_mean)) w_mean = imu.at(t_ns).w_b;
  const Eigen::Vector3d w_b = w_mean - x.b_g;
  const Eigen::Vector3d v_ant_w = (z_w - prev->second) / dt_s;
  const Eigen::Vector3d v_b = x.q_w_b.conjugate() * v_ant_w - w_b.cross(smoother->leverArm());
  if (mount.observe(v_b, x.q_w_b.conjugate() * x.v_w, w_b, dt_s, timeOffset())) {
    smoother->setVehicleRotation(mount.R_v_b());
    smoother->setNhcPoint(mount.l_b_nhc());
  }
}

}  // namespace rtfgo

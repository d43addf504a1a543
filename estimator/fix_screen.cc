#include "estimator/fix_screen.h"

#include <Eigen/Cholesky>
#include <cmath>

namespace rtfgo {

std::optional<double> FixScreen::stepNis(TimeNs t_ns, const Eigen::Vector3d& z_w, const Eigen::Vector3d& p_ant_pred_w,
                                         const Eigen::Matrix3d& P_v_w) const {
  if (stepThreshold() <= 0.0 || !previous_) return std::nullopt;
  const double dt_s = nsToSeconds(t_ns - previous_->t_ns);
  if (dt_s <= 0.0 || dt_s > kMaxStepInterval_s) return std::nullopt;
  // δ = Δz − Δp̂: the receiver's error change over the step plus our displacement error.
  const Eigen::Vector3d delta = (z_w - previous_->z_w) - (p_ant_pred_w - previous_->p_ant_est_w);
  Eigen::Matrix3d S = dt_s * dt_s * P_v_w;
  const double sh2 = options_.gnss_step_sigma_h_m * options_.gnss_step_sigma_h_m;
  const double su2 = options_.gnss_step_sigma_u_m * options_.gnss_step_sigma_u_m;
  S.diagonal() += dt_s * Eigen::Vector3d(sh2, sh2, su2);  // random-walk receiver error: variance ∝ Δt
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(S);
  if (ldlt.info() != Eigen::Success) return std::nullopt;
  const double nis = delta.dot(ldlt.solve(delta));
  return std::isfinite(nis) ? std::optional<double>(nis) : std::nullopt;
}

FixDecision FixScreen::decide(std::optional<double> abs_nis, std::optional<double> step_nis, double silent_s) {
  FixDecision d;
  d.step_nis = step_nis;
  // The step test: a gate of its own (gnss_step_gate), or only the check of a
  // re-anchor (gnss_reanchor_step_gate) when that gate is off.
  const double step_thr = stepThreshold();
  const bool step_off = step_thr <= 0.0;
  const bool step_bad = step_nis && *step_nis > step_thr;
  const bool step_fail = options_.gnss_step_gate > 0.0 && step_bad;  // rejects a fix the absolute gate passed
  const bool consistent = step_off || (step_nis && !step_bad);
  d.motion_verified = !step_off && step_nis && !step_bad;
  last_step_failed_ = step_bad;
  const bool abs_fail = abs_nis && *abs_nis > options_.gnss_chi2_gate;
  // A long silence alone is no reason to restart: a fix the prediction's covariance
  // explains (a good IMU bridges a minute) is fused as any other. Only one it does not,
  // or one that cannot be tested (gate off), re-anchors after an outage.
  if (silent_s > options_.reanchor_outage_s && (abs_fail || !abs_nis)) {
    offset_run_ = 0;
    // After an outage the previous fix is too old for a step (unknown): the gate waits
    // for a verified step, the check alone does not hold the re-anchor back.
    const bool check_only = options_.gnss_step_gate <= 0.0;
    const bool outage_ok = consistent || (!step_nis && check_only);
    if (outage_ok || silent_s > 3.0 * options_.reanchor_outage_s) {
      d.action = FixAction::kReanchor;
      d.reason = "no accepted fix for " + std::to_string(silent_s) + " s";
    } else {
      d.action = FixAction::kReject;
      d.reason = "outage: waiting for a step-consistent fix to re-anchor at";
    }
    return d;
  }
  if (abs_fail) {
    if (!consistent) {
      offset_run_ = 0;
      d.action = FixAction::kReject;
      d.reason = "chi2 gate: NIS " + std::to_string(*abs_nis) +
                 (step_nis ? " (fix drifting: step NIS " + std::to_string(*step_nis) + ")"
                           : std::string(" (no recent fix: step unknown)"));
      return d;
    }
    if (offset_run_ >= options_.gnss_gate_max_consecutive) {
      // The fixes move with us but sit elsewhere: the prediction is what is wrong.
      d.action = FixAction::kReanchor;
      d.reason = std::to_string(offset_run_) + " consistent fixes in a row failed the gate";
      offset_run_ = 0;
      return d;
    }
    ++offset_run_;
    d.action = FixAction::kReject;
    d.reason = "chi2 gate: NIS " + std::to_string(*abs_nis);
    return d;
  }
  offset_run_ = 0;
  if (step_fail) {
    d.action = FixAction::kReject;
    d.reason = "step test: NIS " + std::to_string(*step_nis);
    return d;
  }
  d.action = FixAction::kAccept;
  return d;
}

double FixScreen::stepThreshold() const {
  return options_.gnss_step_gate > 0.0 ? options_.gnss_step_gate : options_.gnss_reanchor_step_gate;
}

void FixScreen::remember(TimeNs t_ns, const Eigen::Vector3d& z_w, const Eigen::Vector3d& p_ant_est_w) {
  if (!last_step_failed_) previous_ = Previous{t_ns, z_w, p_ant_est_w};
  last_step_failed_ = false;
}

void FixScreen::clear() {
  previous_.reset();
  offset_run_ = 0;
  last_step_failed_ = false;
}

}  // namespace rtfgo

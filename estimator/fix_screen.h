// FixScreen: decides what happens to each GNSS fix before it reaches the smoother.
//
// Two tests, both against the IMU prediction:
//  * absolute: the chi^2 gate of the fix against the predicted antenna position
//    (NIS = νᵀS⁻¹ν, S = H P_pred Hᵀ + Σ_fix), as before;
//  * step (time-differenced): the fix-to-fix displacement against the predicted
//    displacement of the antenna over the same interval,
//        δ = (z_k − z_{k−1}) − (p̂_ant(t_k) − p̂_ant(t_{k−1})),
//        S_δ = Δt² P_vv + Δt·diag(σ_h², σ_h², σ_u²),
//    σ_h, σ_u = how fast the receiver's own error changes (per √s). A receiver's
//    errors are strongly correlated in time (F9P: ~0.1 m/s epoch to epoch while the
//    absolute error is metres), so the step test catches a solution that *drifts*
//    away (the M8T's coasting internal filter: 3–10 m/s ramps for tens of seconds,
//    each step inside the absolute gate) long before the absolute gate does.
//
// Decision (fixes are "step-consistent" when the step test passes on a known step,
// or the step test is off). The step test runs as a gate (gnss_step_gate > 0) or, by
// default, only as the check of a re-anchor (gnss_reanchor_step_gate):
//   absolute pass, step pass or unknown     -> accept
//   absolute pass, step fail                -> gate: reject (drift or jump); check only:
//                                              accept. Either way a fix that failed the
//                                              step test is no reference for the next step
//   absolute fail, step-consistent          -> reject; after gnss_gate_max_consecutive such
//                                              fixes in a row the prediction is what is wrong:
//                                              re-anchor at the fix (the run needs known
//                                              steps: fixes at most kMaxStepInterval_s apart)
//   absolute fail, not step-consistent      -> reject (the receiver, not the IMU, moved)
//   silent for reanchor_outage_s, absolute
//   pass                                    -> as without the silence (the prediction explains it)
//   silent for reanchor_outage_s, absolute
//   fail or untested                        -> re-anchor at the first step-consistent fix; in
//                                              check-only mode an unknown step (the usual
//                                              case after an outage) counts as consistent;
//                                              at any fix after 3 x reanchor_outage_s
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>

#include "rtfgo/options.h"
#include "rtfgo/time.h"

namespace rtfgo {

enum class FixAction { kAccept, kReject, kReanchor };

struct FixDecision {
  FixAction action = FixAction::kAccept;
  std::string reason;                 // why a fix was rejected or re-anchored at
  std::optional<double> step_nis;     // step-test NIS (3 dof), when the previous fix is recent
  bool motion_verified = false;       // the step test ran and passed: the fix moves as we predict
};

class FixScreen {
 public:
  explicit FixScreen(const EstimatorOptions& options) : options_(options) {}

  // NIS of the step since the previous fix (nullopt: none within kMaxStepInterval_s or
  // the step test is off). p_ant_pred_w = predicted antenna position at t_ns;
  // P_v_w = covariance of the velocity the prediction was made with, (m/s)^2.
  std::optional<double> stepNis(TimeNs t_ns, const Eigen::Vector3d& z_w, const Eigen::Vector3d& p_ant_pred_w,
                                const Eigen::Matrix3d& P_v_w) const;

  // The policy above. abs_nis = nullopt while the absolute gate is not applied (off, or
  // warm-up after a start); silent_s = time since the last accepted fix.
  FixDecision decide(std::optional<double> abs_nis, std::optional<double> step_nis, double silent_s);

  // Records the fix just processed and the estimated antenna position at its epoch
  // after the update, as the reference of the next step, unless the last decide()
  // found this fix stepping away (a blunder or a drifting fix is no reference: the
  // good fix after it would fail against it).
  void remember(TimeNs t_ns, const Eigen::Vector3d& z_w, const Eigen::Vector3d& p_ant_est_w);
  // Forgets everything (session reset).
  void clear();

  static constexpr double kMaxStepInterval_s = 2.0;  // longer steps are not tested

 private:
  // χ²(3) threshold of the step test: gnss_step_gate when that gate is on, else
  // gnss_reanchor_step_gate (the step then only decides whether a run of absolute-gate
  // failures may re-anchor); <= 0: no step test at all.
  double stepThreshold() const;
  struct Previous {
    TimeNs t_ns = 0;
    Eigen::Vector3d z_w = Eigen::Vector3d::Zero();
    Eigen::Vector3d p_ant_est_w = Eigen::Vector3d::Zero();
  };
  EstimatorOptions options_;
  std::optional<Previous> previous_;
  int offset_run_ = 0;  // step-consistent fixes in a row that failed the absolute gate
  bool last_step_failed_ = false;  // the fix of the last decide() failed the step test
};

}  // namespace rtfgo

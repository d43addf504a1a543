// FixScreen: the fix-to-fix step test and the accept / reject / re-anchor policy.
#include "estimator/fix_screen.h"

#include <gtest/gtest.h>

namespace rtfgo {
namespace {

EstimatorOptions screenOptions() {
  EstimatorOptions o;
  o.gnss_chi2_gate = 16.27;
  o.gnss_gate_max_consecutive = 2;
  o.gnss_step_gate = 16.27;
  o.gnss_step_sigma_h_m = 1.0;
  o.gnss_step_sigma_u_m = 2.0;
  o.reanchor_outage_s = 30.0;
  return o;
}

const Eigen::Matrix3d kPv = Eigen::Matrix3d::Identity() * 0.01;  // (0.1 m/s)^2

TEST(FixScreen, StepNisNeedsARecentPreviousFix) {
  FixScreen s(screenOptions());
  EXPECT_FALSE(s.stepNis(kNsPerS, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), kPv));
  s.remember(0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  EXPECT_TRUE(s.stepNis(kNsPerS, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), kPv));
  EXPECT_FALSE(s.stepNis(3 * kNsPerS, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), kPv));  // > 2 s
  EstimatorOptions off = screenOptions();
  off.gnss_step_gate = 0.0;
  off.gnss_reanchor_step_gate = 0.0;
  FixScreen t(off);
  t.remember(0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  EXPECT_FALSE(t.stepNis(kNsPerS, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), kPv));
}

TEST(FixScreen, StepNisMeasuresTheDisplacementMismatch) {
  FixScreen s(screenOptions());
  // Previous fix 3 m off our estimate: a constant offset is no step error.
  s.remember(0, Eigen::Vector3d(3, 0, 0), Eigen::Vector3d::Zero());
  const Eigen::Vector3d p_pred(10, 0, 0);  // we moved 10 m east in 1 s
  EXPECT_NEAR(*s.stepNis(kNsPerS, Eigen::Vector3d(13, 0, 0), p_pred, kPv), 0.0, 1e-12);
  // The fix moved 4 m more than we did: NIS = 4^2 / (σ_h^2 + Δt^2 σ_v^2) = 16 / 1.01.
  EXPECT_NEAR(*s.stepNis(kNsPerS, Eigen::Vector3d(17, 0, 0), p_pred, kPv), 16.0 / 1.01, 1e-9);
  // Vertical steps are judged with σ_u = 2 m: the same 4 m is NIS 16 / 4.01.
  EXPECT_NEAR(*s.stepNis(kNsPerS, Eigen::Vector3d(13, 0, 4), p_pred, kPv), 16.0 / 4.01, 1e-9);
  // An uncertain velocity widens the test.
  EXPECT_LT(*s.stepNis(kNsPerS, Eigen::Vector3d(17, 0, 0), p_pred, Eigen::Matrix3d::Identity() * 4.0), 4.0);
}

TEST(FixScreen, ASteppingFixIsNoReferenceForTheNext) {
  FixScreen s(screenOptions());
  s.remember(0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  // A 40 m blunder at 1 s: rejected by the step test and not remembered ...
  const Eigen::Vector3d blunder(40, 0, 0);
  const std::optional<double> n1 = s.stepNis(kNsPerS, blunder, Eigen::Vector3d::Zero(), kPv);
  EXPECT_EQ(s.decide(1.0, n1, 1.0).action, FixAction::kReject);
  s.remember(kNsPerS, blunder, Eigen::Vector3d::Zero());
  // ... so the good fix at 2 s is judged against the fix at 0 s and passes.
  const std::optional<double> n2 = s.stepNis(2 * kNsPerS, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), kPv);
  ASSERT_TRUE(n2);
  EXPECT_NEAR(*n2, 0.0, 1e-12);
  EXPECT_EQ(s.decide(1.0, n2, 2.0).action, FixAction::kAccept);
}

TEST(FixScreen, AcceptsConsistentFixesAndRejectsASteppingOne) {
  FixScreen s(screenOptions());
  EXPECT_EQ(s.decide(1.0, 1.0, 1.0).action, FixAction::kAccept);
  EXPECT_EQ(s.decide(1.0, std::nullopt, 1.0).action, FixAction::kAccept);  // no recent step
  EXPECT_EQ(s.decide(std::nullopt, 2.0, 1.0).action, FixAction::kAccept);   // gate warm-up
  const FixDecision d = s.decide(1.0, 40.0, 1.0);  // inside the absolute gate, but it jumped
  EXPECT_EQ(d.action, FixAction::kReject);
  EXPECT_NE(d.reason.find("step"), std::string::npos);
}

TEST(FixScreen, ConsistentOffsetFixesReanchorDriftingOnesNever) {
  FixScreen s(screenOptions());
  // Fixes that move like us but sit far away: our prediction is wrong -> re-anchor
  // at the third (gnss_gate_max_consecutive = 2 rejections first).
  EXPECT_EQ(s.decide(100.0, 1.0, 1.0).action, FixAction::kReject);
  EXPECT_EQ(s.decide(100.0, 1.0, 2.0).action, FixAction::kReject);
  EXPECT_EQ(s.decide(100.0, 1.0, 3.0).action, FixAction::kReanchor);
  // Fixes that fail the gate AND drift relative to our motion: the receiver is wrong.
  for (int k = 0; k < 20; ++k) EXPECT_EQ(s.decide(100.0, 50.0, 1.0 + k).action, FixAction::kReject) << k;
  // A drifting fix breaks a run of offset fixes.
  EXPECT_EQ(s.decide(100.0, 1.0, 22.0).action, FixAction::kReject);
  EXPECT_EQ(s.decide(100.0, 50.0, 23.0).action, FixAction::kReject);
  EXPECT_EQ(s.decide(100.0, 1.0, 24.0).action, FixAction::kReject);
  EXPECT_EQ(s.decide(100.0, 1.0, 25.0).action, FixAction::kReject);
  EXPECT_EQ(s.decide(100.0, 1.0, 26.0).action, FixAction::kReanchor);
}

// After a long silence a fix the prediction does not explain (NIS 500) re-anchors
// once its step is consistent; one the prediction explains is screened as any other.
TEST(FixScreen, LongSilenceReanchorsAtAConsistentFix) {
  FixScreen s(screenOptions());
  EXPECT_EQ(s.decide(500.0, 50.0, 31.0).action, FixAction::kReject);        // still drifting
  EXPECT_EQ(s.decide(500.0, std::nullopt, 32.0).action, FixAction::kReject);  // step unknown
  EXPECT_EQ(s.decide(500.0, 1.0, 33.0).action, FixAction::kReanchor);       // consistent: trust it
  EXPECT_EQ(s.decide(500.0, 50.0, 91.0).action, FixAction::kReanchor);      // > 3 x 30 s: any fix
  EXPECT_EQ(s.decide(1.0, std::nullopt, 40.0).action, FixAction::kAccept);  // explained: fused
  EXPECT_EQ(s.decide(1.0, 50.0, 40.0).action, FixAction::kReject);          // ... but still stepped
  // The gate off (no NIS): the silence alone decides, as before.
  EXPECT_EQ(s.decide(std::nullopt, 1.0, 40.0).action, FixAction::kReanchor);
}

TEST(FixScreen, StepTestOffKeepsTheGateOnlyPolicy) {
  EstimatorOptions o = screenOptions();
  o.gnss_step_gate = 0.0;
  o.gnss_reanchor_step_gate = 0.0;
  FixScreen s(o);
  EXPECT_EQ(s.decide(100.0, std::nullopt, 1.0).action, FixAction::kReject);
  EXPECT_EQ(s.decide(100.0, std::nullopt, 2.0).action, FixAction::kReject);
  EXPECT_EQ(s.decide(100.0, std::nullopt, 3.0).action, FixAction::kReanchor);
  EXPECT_EQ(s.decide(100.0, std::nullopt, 31.0).action, FixAction::kReanchor);  // silent: next fix
  EXPECT_EQ(s.decide(1.0, std::nullopt, 31.0).action, FixAction::kAccept);      // ... unless explained
  EXPECT_EQ(s.decide(1.0, std::nullopt, 1.0).action, FixAction::kAccept);
}

// Step gate off, re-anchor check on (the default): the step test rejects nothing,
// but a run of absolute-gate failures re-anchors only if the fixes move like the IMU.
TEST(FixScreen, ReanchorCheckAloneNeedsStepConsistentFixes) {
  EstimatorOptions o = screenOptions();
  o.gnss_step_gate = 0.0;
  o.gnss_reanchor_step_gate = 16.27;
  FixScreen s(o);
  // A fix inside the absolute gate is accepted whatever its step.
  EXPECT_EQ(s.decide(1.0, 500.0, 1.0).action, FixAction::kAccept);
  // Drifting away (step NIS 500): rejected, never re-anchored at.
  for (int k = 0; k < 5; ++k) EXPECT_EQ(s.decide(100.0, 500.0, 1.0 + k).action, FixAction::kReject) << k;
  // Offset but moving with us (step NIS 1): the third re-anchors.
  EXPECT_EQ(s.decide(100.0, 1.0, 1.0).action, FixAction::kReject);
  EXPECT_EQ(s.decide(100.0, 1.0, 2.0).action, FixAction::kReject);
  EXPECT_EQ(s.decide(100.0, 1.0, 3.0).action, FixAction::kReanchor);
  // No step known (previous fix too old): no re-anchor on the offset run.
  for (int k = 0; k < 4; ++k) EXPECT_EQ(s.decide(100.0, std::nullopt, 1.0 + k).action, FixAction::kReject) << k;
  // The step test runs with the re-anchor threshold.
  s.remember(0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  EXPECT_TRUE(s.stepNis(kNsPerS, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), kPv));
  // After an outage (no step known) the first unexplained fix re-anchors; a known
  // drifting step does not; an explained fix is accepted whatever its step.
  EXPECT_EQ(s.decide(100.0, std::nullopt, 31.0).action, FixAction::kReanchor);
  EXPECT_EQ(s.decide(100.0, 500.0, 31.0).action, FixAction::kReject);
  EXPECT_EQ(s.decide(100.0, 500.0, 91.0).action, FixAction::kReanchor);
  EXPECT_EQ(s.decide(1.0, 500.0, 31.0).action, FixAction::kAccept);
}

}  // namespace
}  // namespace rtfgo

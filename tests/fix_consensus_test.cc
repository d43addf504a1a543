// FixConsensus (estimator/fix_consensus.h) on hand-made offset sequences: a state
// that drifted away from fixes agreeing with each other is re-anchored; fixes that
// agree with the state, too few or too short a run, and fixes drifting away together
// faster than the state's velocity allows are not.
#include <gtest/gtest.h>

#include <random>

#include "estimator/fix_consensus.h"

namespace rtfgo {
namespace {

constexpr TimeNs kT0 = 1'400'000'000LL * kNsPerS;

ConsensusOptions options() { return ConsensusOptions{30.0, 4, 4.0}; }

// Fixes at 1 Hz for n s whose offset from the state is offset + rate (t − t_last) + noise
// (sigma 3 m horizontal, 6 m up, reported as such); `outliers` epochs get +150 m east.
FixConsensus feed(int n, const Eigen::Vector3d& offset, const Eigen::Vector3d& rate, std::vector<int> outliers = {}) {
  FixConsensus c(options());
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  const Eigen::Matrix3d cov = Eigen::Vector3d(9.0, 9.0, 36.0).asDiagonal();
  for (int k = 0; k < n; ++k) {
    Eigen::Vector3d o = offset + rate * (k - (n - 1)) + Eigen::Vector3d(3.0 * g(rng), 3.0 * g(rng), 6.0 * g(rng));
    for (int b : outliers) {
      if (b == k) o.x() += 150.0;
    }
    c.add(kT0 + k * kNsPerS, o, cov);
  }
  return c;
}

TimeNs kLast(int n) { return kT0 + (n - 1) * kNsPerS; }
const Eigen::Matrix3d kTightP = Eigen::Matrix3d::Identity() * 4.0;       // state sure to 2 m
const Eigen::Matrix3d kTightV = Eigen::Matrix3d::Identity() * 0.01;      // ... and to 0.1 m/s

TEST(FixConsensus, FixesAgreeingWithEachOtherMoveADriftedState) {
  const Eigen::Vector3d offset(80.0, -40.0, 10.0);
  const FixConsensus c = feed(10, offset, Eigen::Vector3d::Zero(), {2, 6});
  const std::optional<Consensus> r = c.find(kLast(10), kTightP, kTightV);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->inliers, 8);  // the two 150 m outliers are left out
  EXPECT_EQ(r->agree_with_state, 0);
  EXPECT_LT((r->dp_w - offset).norm(), 6.0) << r->dp_w.transpose();
  EXPECT_LT(r->dv_w.norm(), 1.5);
  EXPECT_TRUE(r->newest_is_inlier);
  EXPECT_GE(r->span_s, 9.0);
  EXPECT_LT(r->receiver_scale, 3.0);  // the receiver's sigmas are honest here
}

TEST(FixConsensus, FixesAgreeingWithTheStateLeaveIt) {
  const FixConsensus c = feed(10, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), {3});
  EXPECT_FALSE(c.find(kLast(10), kTightP, kTightV).has_value());
}

TEST(FixConsensus, TooFewOrTooShortARunIsNoConsensus) {
  const Eigen::Vector3d offset(80.0, 0.0, 0.0);
  EXPECT_FALSE(feed(3, offset, Eigen::Vector3d::Zero()).find(kLast(3), kTightP, kTightV).has_value());  // 3 < 4
  FixConsensus fast(options());
  const Eigen::Matrix3d cov = Eigen::Matrix3d::Identity();
  for (int k = 0; k < 8; ++k) fast.add(kT0 + k * (kNsPerS / 4), offset, cov);  // 8 fixes over 1.75 s
  EXPECT_FALSE(fast.find(kT0 + 7 * (kNsPerS / 4), kTightP, kTightV).has_value());
}

TEST(FixConsensus, FixesDriftingAwayTogetherNeedAVelocityTheStateRulesOut) {
  // A coasting receiver filter: its fixes ramp away at 6 m/s, smoothly.
  const Eigen::Vector3d rate(6.0, 0.0, 0.0);
  const FixConsensus c = feed(12, Eigen::Vector3d(90.0, 0.0, 0.0), rate);
  EXPECT_FALSE(c.find(kLast(12), kTightP, kTightV).has_value());
  // After a long outage the state's velocity is unknown: the same fixes now win, and
  // bring the velocity with them.
  const std::optional<Consensus> r = c.find(kLast(12), kTightP, Eigen::Matrix3d::Identity() * 100.0);
  ASSERT_TRUE(r.has_value());
  EXPECT_NEAR(r->dv_w.x(), 6.0, 1.0);
}

TEST(FixConsensus, CorrectionsReexpressTheOffsetsAgainstTheMovedState) {
  const Eigen::Vector3d offset(80.0, -40.0, 10.0);
  FixConsensus c = feed(10, offset, Eigen::Vector3d::Zero());
  ASSERT_TRUE(c.find(kLast(10), kTightP, kTightV).has_value());
  c.correct(kLast(10), offset, Eigen::Vector3d::Zero());  // the state moved onto the fixes
  EXPECT_FALSE(c.find(kLast(10), kTightP, kTightV).has_value());
  c.clear();
  EXPECT_EQ(c.size(), 0u);
}

TEST(FixConsensus, OffKeepsNothing) {
  FixConsensus c(ConsensusOptions{0.0, 4, 4.0});
  EXPECT_FALSE(c.enabled());
  c.add(kT0, Eigen::Vector3d(100.0, 0.0, 0.0), Eigen::Matrix3d::Identity());
  EXPECT_EQ(c.size(), 0u);
}

}  // namespace
}  // namespace rtfgo

// GNSS position and velocity factors: values, whitening, analytic vs numeric
// tangent Jacobians (central differences through PoseManifold::Plus), create().
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "estimator/factors/gnss_position_factor.h"
#include "estimator/factors/gnss_velocity_factor.h"
#include "estimator/factors/pose_manifold.h"
#include "tests/support/numeric_jacobian.h"

namespace rtfgo {
namespace {

using test::evalResidual;
using test::randomVec;

std::vector<double> randomPose(std::mt19937& rng) { return test::randomPoseBlock(rng, 50.0, 1.8); }

std::vector<double> randomSpeedBias(std::mt19937& rng) { return test::randomSpeedBiasBlock(rng, 15.0, 0.2, 0.01); }

Eigen::Matrix3d randomSpd(std::mt19937& rng, double scale) {
  Eigen::Matrix3d A;
  A << randomVec(rng, 1.0), randomVec(rng, 1.0), randomVec(rng, 1.0);
  return scale * (A * A.transpose() + 0.2 * Eigen::Matrix3d::Identity());
}

// Analytic vs numeric tangent Jacobians of every block (test::expectJacobiansMatch),
// and the residual with Jacobians equals the one without.
void expectJacobiansMatch(const ceres::CostFunction& cost, const std::vector<std::vector<double>>& x,
                          const std::vector<bool>& is_pose, double tol) {
  test::expectJacobiansMatch(cost, x, is_pose, tol, /*check_residual=*/true);
}

TEST(WhiteningFromCovariance, WhitensAndRejectsBadInput) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::Matrix3d cov = randomSpd(rng, 2.0);
    Eigen::Matrix3d W;
    ASSERT_TRUE(whiteningFromCovariance(cov, &W));
    EXPECT_LT((W * cov * W.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-10);
    EXPECT_LT((W.transpose() * W - cov.inverse()).norm(), 1e-9 * cov.inverse().norm());
  }
  Eigen::Matrix3d W = Eigen::Matrix3d::Constant(7.0);
  Eigen::Matrix3d bad = Eigen::Matrix3d::Identity();
  bad(1, 1) = -1.0;  // indefinite
  EXPECT_FALSE(whiteningFromCovariance(bad, &W));
  bad = Eigen::Matrix3d::Identity();
  bad(0, 1) = 0.5;  // asymmetric
  EXPECT_FALSE(whiteningFromCovariance(bad, &W));
  bad = Eigen::Matrix3d::Identity();
  bad(2, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(whiteningFromCovariance(bad, &W));
  EXPECT_FALSE(whiteningFromCovariance(Eigen::Matrix3d::Zero(), &W));
  EXPECT_EQ(W, Eigen::Matrix3d::Constant(7.0));  // untouched on failure
}

TEST(GnssPositionFactor, ResidualByHand) {
  // Yaw 90°: body x points north, so a 1 m forward lever arm puts the antenna at (0, 1, 0) ENU.
  const Eigen::Quaterniond q(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  const std::vector<double> pose = {10.0, 20.0, 5.0, q.x(), q.y(), q.z(), q.w()};
  const Eigen::Vector3d z(11.0, 20.0, 5.0);  // fix 1 m east of the IMU
  const Eigen::Matrix3d cov = Eigen::Vector3d(4.0, 1.0, 0.25).asDiagonal();
  GnssPositionFactor f(z, cov, Eigen::Vector3d(1.0, 0.0, 0.0));
  // e = (10, 21, 5) − (11, 20, 5) = (−1, 1, 0); r = e / σ = (−0.5, 1, 0).
  const Eigen::VectorXd r = evalResidual(f, {pose});
  EXPECT_NEAR(r[0], -0.5, 1e-12);
  EXPECT_NEAR(r[1], 1.0, 1e-12);
  EXPECT_NEAR(r[2], 0.0, 1e-12);
  EXPECT_LT((f.whitenedResidual(pose.data()) - r).norm(), 1e-15);
  // |r|² is the Mahalanobis distance eᵀΣ⁻¹e.
  const Eigen::Vector3d e(-1.0, 1.0, 0.0);
  EXPECT_NEAR(r.squaredNorm(), e.dot(cov.inverse() * e), 1e-12);
}

TEST(GnssPositionFactor, JacobiansMatchNumeric) {
  std::mt19937 rng(12);
  for (int trial = 0; trial < 10; ++trial) {
    const std::vector<double> pose = randomPose(rng);
    GnssPositionFactor f(randomVec(rng, 50.0), randomSpd(rng, 0.5), randomVec(rng, 2.0));
    expectJacobiansMatch(f, {pose}, {true}, 1e-7);
  }
}

TEST(GnssPositionLeverFactor, JacobiansMatchNumericAndEqualsFixedLeverFactor) {
  std::mt19937 rng(13);
  for (int trial = 0; trial < 10; ++trial) {
    const std::vector<double> pose = randomPose(rng);
    const Eigen::Vector3d z = randomVec(rng, 50.0), l = randomVec(rng, 2.0);
    const Eigen::Matrix3d cov = randomSpd(rng, 0.5);
    GnssPositionLeverFactor f(z, cov);
    expectJacobiansMatch(f, {pose, {l.x(), l.y(), l.z()}}, {true, false}, 1e-7);
    // With the lever block at l it is the fixed-lever factor.
    const GnssPositionFactor g(z, cov, l);
    EXPECT_LT((evalResidual(f, {pose, {l.x(), l.y(), l.z()}}) - evalResidual(g, {pose})).norm(), 1e-12);
  }
}

TEST(GnssPositionTimeOffsetFactor, JacobiansMatchNumericInEveryBlockLayout) {
  std::mt19937 rng(14);
  for (int trial = 0; trial < 10; ++trial) {
    const std::vector<double> pose = randomPose(rng), sb = randomSpeedBias(rng);
    const Eigen::Vector3d z = randomVec(rng, 50.0), l = randomVec(rng, 2.0), w = randomVec(rng, 0.5);
    const Eigen::Matrix3d cov = randomSpd(rng, 0.5);
    const double t_d = 0.2 * randomVec(rng, 1.0).x();
    const std::vector<double> td_block = {t_d}, l_block = {l.x(), l.y(), l.z()};
    // Fixed t_d and lever arm: [pose, speed_bias].
    expectJacobiansMatch(GnssPositionTimeOffsetFactor(z, cov, w, false, t_d, false, l), {pose, sb}, {true, false}, 1e-7);
    // Estimated t_d: [pose, speed_bias, t_d].
    expectJacobiansMatch(GnssPositionTimeOffsetFactor(z, cov, w, true, 0.0, false, l), {pose, sb, td_block},
                         {true, false, false}, 1e-7);
    // Estimated t_d and lever arm: [pose, speed_bias, t_d, l].
    expectJacobiansMatch(GnssPositionTimeOffsetFactor(z, cov, w, true, 0.0, true, Eigen::Vector3d::Zero()),
                         {pose, sb, td_block, l_block}, {true, false, false, false}, 1e-7);
    // Fixed t_d, estimated lever arm: [pose, speed_bias, l].
    expectJacobiansMatch(GnssPositionTimeOffsetFactor(z, cov, w, false, t_d, true, Eigen::Vector3d::Zero()),
                         {pose, sb, l_block}, {true, false, false}, 1e-7);
  }
}

TEST(GnssPositionTimeOffsetFactor, ResidualByHandAndZeroOffsetEqualsPositionFactor) {
  // Identity attitude, v = 10 m/s east, yaw rate 1 rad/s, lever arm 1 m forward (x):
  // v_ant = v + ω × l = (10, 1, 0); with t_d = 0.1 s the fix sees the antenna at
  // p + l + t_d v_ant = (1, 0, 0) + (1, 0.1, 0).
  const std::vector<double> pose = {0, 0, 0, 0, 0, 0, 1};
  std::vector<double> sb(9, 0.0);
  sb[0] = 10.0;
  const Eigen::Vector3d l(1.0, 0.0, 0.0), w(0.0, 0.0, 1.0);
  const Eigen::Matrix3d cov = 0.25 * Eigen::Matrix3d::Identity();  // σ = 0.5 m
  const GnssPositionTimeOffsetFactor f(Eigen::Vector3d(2.0, 0.1, 0.0), cov, w, false, 0.1, false, l);
  EXPECT_LT(evalResidual(f, {pose, sb}).norm(), 1e-12);
  const GnssPositionTimeOffsetFactor g(Eigen::Vector3d(1.0, 0.0, 0.0), cov, w, true, 0.0, false, l);
  const Eigen::VectorXd r = evalResidual(g, {pose, sb, {0.1}});  // e = (1, 0.1, 0) → r = e / 0.5
  EXPECT_NEAR(r[0], 2.0, 1e-12);
  EXPECT_NEAR(r[1], 0.2, 1e-12);
  EXPECT_NEAR(r[2], 0.0, 1e-12);
  // t_d = 0: the plain position factor, whatever the velocity.
  std::mt19937 rng(15);
  for (int trial = 0; trial < 5; ++trial) {
    const std::vector<double> p = randomPose(rng), b = randomSpeedBias(rng);
    const Eigen::Vector3d z = randomVec(rng, 50.0), la = randomVec(rng, 2.0);
    const Eigen::Matrix3d c = randomSpd(rng, 0.5);
    const GnssPositionTimeOffsetFactor h(z, c, randomVec(rng, 0.5), false, 0.0, false, la);
    EXPECT_LT((evalResidual(h, {p, b}) - evalResidual(GnssPositionFactor(z, c, la), {p})).norm(), 1e-12);
  }
}

TEST(GnssPositionFactor, CreateRejectsBadData) {
  const Eigen::Vector3d z(1, 2, 3), l(0.1, 0, 0);
  EXPECT_TRUE(GnssPositionFactor::create(z, Eigen::Matrix3d::Identity(), l).ok());
  const Eigen::Vector3d nan_z(std::nan(""), 0, 0);
  auto r1 = GnssPositionFactor::create(nan_z, Eigen::Matrix3d::Identity(), l);
  ASSERT_FALSE(r1.ok());
  EXPECT_EQ(r1.status().code(), StatusCode::kInvalidArgument);
  auto r2 = GnssPositionFactor::create(z, -Eigen::Matrix3d::Identity(), l);
  ASSERT_FALSE(r2.ok());
  EXPECT_EQ(r2.status().code(), StatusCode::kInvalidArgument);
  auto r3 = GnssPositionFactor::create(z, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Constant(INFINITY));
  EXPECT_FALSE(r3.ok());
}

TEST(GnssVelocityFactor, ResidualByHand) {
  // Identity attitude, yaw rate 1 rad/s, lever arm 1 m forward: antenna moves +1 m/s along y.
  const std::vector<double> pose = {0, 0, 0, 0, 0, 0, 1};
  std::vector<double> sb(9, 0.0);
  sb[0] = 2.0;
  const Eigen::Matrix3d cov = 0.04 * Eigen::Matrix3d::Identity();
  GnssVelocityFactor f(Eigen::Vector3d(2.0, 0.0, 0.0), cov, Eigen::Vector3d(1.0, 0.0, 0.0),
                       Eigen::Vector3d(0.0, 0.0, 1.0));
  const Eigen::VectorXd r = evalResidual(f, {pose, sb});
  EXPECT_NEAR(r[0], 0.0, 1e-12);
  EXPECT_NEAR(r[1], 1.0 / 0.2, 1e-12);
  EXPECT_NEAR(r[2], 0.0, 1e-12);
  // Without rotation rate the lever arm plays no role.
  GnssVelocityFactor f0(Eigen::Vector3d(2.0, 0.0, 0.0), cov, Eigen::Vector3d(1.0, 0.0, 0.0),
                        Eigen::Vector3d::Zero());
  EXPECT_LT(evalResidual(f0, {pose, sb}).norm(), 1e-12);
}

TEST(GnssVelocityFactor, JacobiansMatchNumeric) {
  std::mt19937 rng(13);
  for (int trial = 0; trial < 10; ++trial) {
    const std::vector<double> pose = randomPose(rng), sb = randomSpeedBias(rng);
    GnssVelocityFactor f(randomVec(rng, 15.0), randomSpd(rng, 0.05), randomVec(rng, 2.0),
                         randomVec(rng, 1.0));
    expectJacobiansMatch(f, {pose, sb}, {true, false}, 1e-7);
  }
}

TEST(GnssVelocityFactor, CreateRejectsBadData) {
  const Eigen::Vector3d z(1, 2, 3), l(0.1, 0, 0), w(0, 0, 0.1);
  EXPECT_TRUE(GnssVelocityFactor::create(z, Eigen::Matrix3d::Identity(), l, w).ok());
  EXPECT_FALSE(GnssVelocityFactor::create(z, Eigen::Matrix3d::Zero(), l, w).ok());
  EXPECT_FALSE(
      GnssVelocityFactor::create(z, Eigen::Matrix3d::Identity(), l, Eigen::Vector3d::Constant(NAN)).ok());
}

}  // namespace
}  // namespace rtfgo

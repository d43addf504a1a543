// ZUPT and NHC factors: values by hand and analytic vs numeric tangent Jacobians.
#include "estimator/factors/motion_factors.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <vector>

#include "estimator/factors/pose_manifold.h"
#include "tests/support/numeric_jacobian.h"

namespace rtfgo {
namespace {

using test::evalResidual;
using test::expectJacobiansMatch;  // analytic vs numeric tangent Jacobians through posePlus
using test::randomVec;

Eigen::Quaterniond randomRotation(std::mt19937& rng) {
  const Eigen::Vector3d aa = randomVec(rng, 1.8);
  return Eigen::Quaterniond(Eigen::AngleAxisd(aa.norm(), aa.normalized()));
}

std::vector<double> poseBlock(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  return {p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w()};
}

std::vector<double> speedBiasBlock(const Eigen::Vector3d& v, const Eigen::Vector3d& ba,
                                   const Eigen::Vector3d& bg) {
  return {v.x(), v.y(), v.z(), ba.x(), ba.y(), ba.z(), bg.x(), bg.y(), bg.z()};
}

TEST(ZeroVelocityFactor, ResidualAndJacobian) {
  ZeroVelocityFactor f(0.02);
  const std::vector<double> sb = speedBiasBlock({0.01, -0.04, 0.1}, {0.1, 0.2, 0.3}, {0.01, 0.02, 0.03});
  const Eigen::VectorXd r = evalResidual(f, {sb});
  EXPECT_NEAR(r[0], 0.5, 1e-12);
  EXPECT_NEAR(r[1], -2.0, 1e-12);
  EXPECT_NEAR(r[2], 5.0, 1e-12);
  expectJacobiansMatch(f, {sb}, {false}, 1e-8);
}

// FLU-mounted IMU on an FRD vehicle frame: R_v_b = diag(1, −1, −1).
TEST(NonHolonomicFactor, ForwardMotionIsFreeSideSlipIsNot) {
  const Eigen::Matrix3d R_v_b = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  NonHolonomicFactor f(R_v_b, 0.1);
  // Heading north (yaw +90° about up): forward = +y in ENU.
  const Eigen::Quaterniond q(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  const std::vector<double> pose = poseBlock({1, 2, 3}, q);
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  EXPECT_LT(evalResidual(f, {pose, speedBiasBlock({0.0, 10.0, 0.0}, zero, zero)}).norm(), 1e-12);
  // Moving east while heading north = sliding to the right: v_v.y = +1 m/s → r = (10, 0).
  const Eigen::VectorXd r = evalResidual(f, {pose, speedBiasBlock({1.0, 10.0, 0.0}, zero, zero)});
  EXPECT_NEAR(r[0], 10.0, 1e-12);
  EXPECT_NEAR(r[1], 0.0, 1e-12);
  // Climbing (ENU up) = negative down velocity in FRD: v_v.z = −0.5 → r_z = −5.
  const Eigen::VectorXd r2 = evalResidual(f, {pose, speedBiasBlock({0.0, 10.0, 0.5}, zero, zero)});
  EXPECT_NEAR(r2[0], 0.0, 1e-12);
  EXPECT_NEAR(r2[1], -5.0, 1e-12);
}

// In a left turn a point ahead of the rear axle slides left (ω × l): with the
// non-holonomic point 0.5 m behind the IMU, the IMU's leftward slip is expected.
TEST(NonHolonomicFactor, TurnSlipAheadOfTheRearAxleIsFree) {
  const Eigen::Matrix3d R_v_b = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();  // FLU IMU
  const Eigen::Vector3d w_b(0.0, 0.0, 0.3);          // turning left, rad/s
  const Eigen::Vector3d l_b(-0.5, 0.0, 0.0);         // rear axle 0.5 m behind the IMU
  NonHolonomicFactor at_axle(R_v_b, 0.1, w_b.cross(l_b));
  NonHolonomicFactor at_imu(R_v_b, 0.1);
  const std::vector<double> pose = poseBlock({0, 0, 0}, Eigen::Quaterniond::Identity());  // heading east
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  // IMU velocity: 10 m/s forward plus 0.3 * 0.5 = 0.15 m/s to the left (+y in FLU).
  const std::vector<double> sb = speedBiasBlock({10.0, 0.15, 0.0}, zero, zero);
  EXPECT_LT(evalResidual(at_axle, {pose, sb}).norm(), 1e-12);
  EXPECT_NEAR(evalResidual(at_imu, {pose, sb})[0], -1.5, 1e-12);  // FRD y = −0.15 m/s, /σ
}

TEST(NonHolonomicFactor, JacobiansMatchNumeric) {
  std::mt19937 rng(21);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::Matrix3d R_v_b = randomRotation(rng).toRotationMatrix();
    NonHolonomicFactor f(R_v_b, 0.2, randomVec(rng, 0.5));  // with a lever-arm term ω × l
    const std::vector<double> pose = poseBlock(randomVec(rng, 100.0), randomRotation(rng));
    const std::vector<double> sb =
        speedBiasBlock(randomVec(rng, 20.0), randomVec(rng, 0.2), randomVec(rng, 0.01));
    expectJacobiansMatch(f, {pose, sb}, {true, false}, 1e-7);
  }
}

}  // namespace
}  // namespace rtfgo

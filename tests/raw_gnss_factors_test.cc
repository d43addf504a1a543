// Tightly coupled GNSS factors (pseudorange_factor.h, range_rate_factor.h): the
// clock elimination equals an explicit clock least squares, analytic vs numeric
// tangent Jacobians, rows per constellation, create() on bad data.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "estimator/factors/pseudorange_factor.h"
#include "estimator/factors/range_rate_factor.h"
#include "tests/support/numeric_jacobian.h"

namespace rtfgo {
namespace {

using test::evalResidual;
using test::randomVec;

// Satellites at a few km (numeric differences of ranges of 2e7 m lose 9 digits; the
// Jacobians' form does not depend on the distance), in several clock groups.
std::vector<PseudorangeRow> randomRows(std::mt19937& rng, const std::vector<int>& groups) {
  std::vector<PseudorangeRow> rows;
  std::uniform_real_distribution<double> sigma(0.5, 8.0);
  for (int g : groups) {
    PseudorangeRow r;
    r.p_w_sat_m = randomVec(rng, 3000.0) + Eigen::Vector3d(0, 0, 5000.0);
    r.sigma_m = sigma(rng);
    r.clock_group = g;
    r.y_m = r.p_w_sat_m.norm() + 100.0 * g + randomVec(rng, 20.0).x();
    rows.push_back(r);
  }
  return rows;
}

TEST(PseudorangeFactor, EqualsExplicitClockLeastSquares) {
  std::mt19937 rng(3);
  const Eigen::Vector3d l_b(0.3, -0.2, 0.9);
  for (int trial = 0; trial < 20; ++trial) {
    const std::vector<int> groups = {0, 0, 0, 2, 2, 2, 2, 5};  // group 5: one satellite, no row
    const std::vector<PseudorangeRow> rows = randomRows(rng, groups);
    PseudorangeFactor f(rows, l_b);
    ASSERT_EQ(f.num_residuals(), 8 - 3);
    const std::vector<double> pose = test::randomPoseBlock(rng, 50.0, 1.5);
    const Eigen::VectorXd r = evalResidual(f, {pose});
    // Explicit: e − A c minimised over c by dense least squares.
    const Eigen::Map<const Eigen::Vector3d> p(pose.data());
    const Eigen::Map<const Eigen::Quaterniond> q(pose.data() + 3);
    const Eigen::Vector3d p_ant = p + q * l_b;
    Eigen::VectorXd e(8);
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(8, 3);
    for (int i = 0; i < 8; ++i) {
      e(i) = (rows[i].y_m - (rows[i].p_w_sat_m - p_ant).norm()) / rows[i].sigma_m;
      A(i, groups[i] == 0 ? 0 : groups[i] == 2 ? 1 : 2) = 1.0 / rows[i].sigma_m;
    }
    const Eigen::VectorXd c = A.colPivHouseholderQr().solve(e);
    const Eigen::VectorXd resid = e - A * c;
    EXPECT_NEAR(r.squaredNorm(), resid.squaredNorm(), 1e-9 * (1.0 + resid.squaredNorm()));
    EXPECT_LT((f.satelliteResiduals(pose.data()) - resid).norm(), 1e-9);
    EXPECT_NEAR(resid(7), 0.0, 1e-12);  // the lone satellite is absorbed by its clock
  }
}

TEST(PseudorangeFactor, JacobiansMatchNumeric) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    PseudorangeFactor f(randomRows(rng, {0, 0, 0, 1, 1, 0, 1}), randomVec(rng, 1.0));
    test::expectJacobiansMatch(f, {test::randomPoseBlock(rng, 50.0, 1.8)}, {true}, 1e-6, true);
  }
}

TEST(PseudorangeFactor, TwoSatellitesOfOneSystemGiveOneRow) {
  std::mt19937 rng(9);
  EXPECT_EQ(PseudorangeFactor::residualCount(randomRows(rng, {0, 0})), 1);
  EXPECT_EQ(PseudorangeFactor::residualCount(randomRows(rng, {0, 1, 2})), 0);
  EXPECT_EQ(PseudorangeFactor::residualCount(randomRows(rng, {0, 0, 0})), 2);
}

TEST(PseudorangeFactor, CreateRefusesBadRows) {
  std::mt19937 rng(1);
  std::vector<PseudorangeRow> rows = randomRows(rng, {0, 0, 0});
  EXPECT_TRUE(PseudorangeFactor::create(rows, Eigen::Vector3d::Zero()).ok());
  EXPECT_FALSE(PseudorangeFactor::create(randomRows(rng, {0, 1}), Eigen::Vector3d::Zero()).ok());
  EXPECT_FALSE(PseudorangeFactor::create({}, Eigen::Vector3d::Zero()).ok());
  auto bad = rows;
  bad[1].sigma_m = 0.0;
  EXPECT_FALSE(PseudorangeFactor::create(bad, Eigen::Vector3d::Zero()).ok());
  bad = rows;
  bad[0].y_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(PseudorangeFactor::create(bad, Eigen::Vector3d::Zero()).ok());
  bad = rows;
  bad[2].clock_group = -1;
  EXPECT_FALSE(PseudorangeFactor::create(bad, Eigen::Vector3d::Zero()).ok());
  EXPECT_FALSE(PseudorangeFactor::create(rows, Eigen::Vector3d(0, std::nan(""), 0)).ok());
}

std::vector<RangeRateRow> randomRateRows(std::mt19937& rng, int n) {
  std::vector<RangeRateRow> rows;
  for (int i = 0; i < n; ++i) {
    RangeRateRow r;
    r.p_w_sat_m = randomVec(rng, 3000.0) + Eigen::Vector3d(0, 0, 5000.0);
    r.v_w_sat_mps = randomVec(rng, 3000.0);  // makes the line-of-sight term visible at this range
    r.y_mps = randomVec(rng, 500.0).x();
    r.sigma_mps = 0.05 + 0.1 * (i % 3);
    rows.push_back(r);
  }
  return rows;
}

TEST(RangeRateFactor, JacobiansMatchNumeric) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    RangeRateFactor f(randomRateRows(rng, 6), randomVec(rng, 1.0), randomVec(rng, 0.5));
    ASSERT_EQ(f.num_residuals(), 5);
    test::expectJacobiansMatch(f, {test::randomPoseBlock(rng, 50.0, 1.8), test::randomSpeedBiasBlock(rng, 15.0, 0.2, 0.01)},
                               {true, false}, 1e-5, true);  // residuals ~1e4: central differences keep ~6 digits
  }
}

TEST(RangeRateFactor, ZeroAtTheTruthWhateverTheDrift) {
  std::mt19937 rng(2);
  const Eigen::Vector3d l_b(0.1, 0.4, 0.8), w_b(0.05, -0.02, 0.3);
  const std::vector<double> pose = test::randomPoseBlock(rng, 50.0, 1.0);
  const std::vector<double> sb = test::randomSpeedBiasBlock(rng, 15.0, 0.2, 0.01);
  const Eigen::Map<const Eigen::Vector3d> p(pose.data()), v(sb.data());
  const Eigen::Map<const Eigen::Quaterniond> q(pose.data() + 3);
  const Eigen::Vector3d p_ant = p + q * l_b, v_ant = v + q * w_b.cross(l_b);
  std::vector<RangeRateRow> rows = randomRateRows(rng, 5);
  const double drift_mps = 123.4;
  for (RangeRateRow& r : rows) {
    const Eigen::Vector3d u = (r.p_w_sat_m - p_ant).normalized();
    r.y_mps = u.dot(r.v_w_sat_mps - v_ant) + drift_mps;
  }
  RangeRateFactor f(rows, l_b, w_b);
  EXPECT_LT(evalResidual(f, {pose, sb}).norm(), 1e-9);
  rows[2].y_mps += 1.0;  // one satellite off by 1 m/s shows
  RangeRateFactor g(rows, l_b, w_b);
  EXPECT_GT(evalResidual(g, {pose, sb}).norm(), 1.0);
}

TEST(RangeRateFactor, CreateRefusesBadRows) {
  std::mt19937 rng(4);
  EXPECT_TRUE(RangeRateFactor::create(randomRateRows(rng, 2), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()).ok());
  EXPECT_FALSE(RangeRateFactor::create(randomRateRows(rng, 1), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()).ok());
  auto rows = randomRateRows(rng, 3);
  rows[0].v_w_sat_mps.x() = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(RangeRateFactor::create(rows, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()).ok());
}

}  // namespace
}  // namespace rtfgo

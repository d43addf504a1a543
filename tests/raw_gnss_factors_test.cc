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
#include "estimator/satellite_noise_scale.h"
#include "estimator/satellite_screen.h"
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
    test::expectJacobiansMatch(
        f, {test::randomPoseBlock(rng, 50.0, 1.8), test::randomSpeedBiasBlock(rng, 15.0, 0.2, 0.01)}, {true, false},
        1e-5, true);  // residuals ~1e4: central differences keep ~6 digits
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

TEST(PseudorangeFactor, WeightedClocksEqualWeightedLeastSquaresAndJacobiansHold) {
  std::mt19937 rng(21);
  const Eigen::Vector3d l_b(0.3, -0.2, 0.9);
  for (int trial = 0; trial < 10; ++trial) {
    const std::vector<int> groups = {0, 0, 0, 1, 1, 1};
    const std::vector<PseudorangeRow> rows = randomRows(rng, groups);
    PseudorangeFactor f(rows, l_b);
    Eigen::VectorXd w(6);
    w << 1.0, 0.2, 0.7, 1.0, 0.05, 0.9;
    f.setSatelliteWeights(w);
    EXPECT_EQ(f.num_residuals(), 4);
    const std::vector<double> pose = test::randomPoseBlock(rng, 50.0, 1.5);
    const Eigen::Map<const Eigen::Vector3d> p(pose.data());
    const Eigen::Map<const Eigen::Quaterniond> q(pose.data() + 3);
    Eigen::VectorXd e(6);
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(6, 2);
    for (int i = 0; i < 6; ++i) {
      e(i) = w(i) * (rows[i].y_m - (rows[i].p_w_sat_m - (p + q * l_b)).norm()) / rows[i].sigma_m;
      A(i, groups[i]) = w(i) / rows[i].sigma_m;
    }
    const Eigen::VectorXd resid = e - A * A.colPivHouseholderQr().solve(e);
    EXPECT_NEAR(evalResidual(f, {pose}).squaredNorm(), resid.squaredNorm(), 1e-9 * (1.0 + resid.squaredNorm()));
    test::expectJacobiansMatch(f, {pose}, {true}, 1e-6, true);
  }
}

// One satellite 30 σ off while the prediction is 20 m off in a direction every
// satellite shares: the w-test with the full innovation covariance finds the faulty one.
TEST(SatelliteScreen, FindsTheFaultySatelliteUnderALargeCommonPredictionError) {
  std::mt19937 rng(8);
  const int n = 8;
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, 15);
  Eigen::VectorXd e(n), w = Eigen::VectorXd::Ones(n);
  const Eigen::Vector3d dp(12.0, -9.0, 13.0);  // the prediction's position error, m
  std::normal_distribution<double> g(0.0, 1.0);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d u = (randomVec(rng, 1.0) + Eigen::Vector3d(0, 0, 1.2)).normalized();
    H.block<1, 3>(i, 0) = u.transpose();
    e(i) = u.dot(dp) + g(rng) + 5.0;  // + a common clock
  }
  e(5) += 30.0;
  Eigen::MatrixXd P = Eigen::MatrixXd::Identity(15, 15) * 1e-4;
  P.topLeftCorner<3, 3>() = Eigen::Matrix3d::Identity() * 400.0;  // honest: 20 m
  const SatelliteScreenResult r = screenSatellites(e, H, std::vector<int>(n, 0), w, P, 4.0);
  EXPECT_FALSE(r.keep[5]);
  EXPECT_EQ(r.excluded, 1);
  for (int i = 0; i < n; ++i) {
    if (i != 5) {
      EXPECT_TRUE(r.keep[i]) << i;
    }
  }
  EXPECT_LT(r.max_normalized, 4.0);
  // A NaN innovation fails, never passes.
  Eigen::VectorXd bad = e;
  bad(2) = std::numeric_limits<double>::quiet_NaN();
  const SatelliteScreenResult rb = screenSatellites(bad, H, std::vector<int>(n, 0), w, P, 4.0);
  for (bool k : rb.keep) EXPECT_FALSE(k);
}

// Innovations of satellites whose noise is 2σ (variance 4) with a sure prediction:
// the variance component goes to 4 (and the scale reports at least that).
TEST(SatelliteNoiseScale, LearnsTheVarianceBeyondTheConfiguredSigma) {
  EstimatorOptions o;
  o.gnss_noise_scale_correlation = false;
  SatelliteNoiseScale scale(o);
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0.0, 2.0);
  const int n = 10;
  std::vector<gnss::SatelliteId> ids;
  ids.reserve(n);
  for (int i = 0; i < n; ++i) ids.push_back({gnss::System::kGps, i + 1});
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, 15);
  for (int i = 0; i < n; ++i) H.block<1, 3>(i, 0) = randomVec(rng, 1.0).normalized().transpose();
  const Eigen::MatrixXd P = Eigen::MatrixXd::Identity(15, 15) * 1e-6;
  for (int k = 0; k < 600; ++k) {
    Eigen::VectorXd e(n);
    for (int i = 0; i < n; ++i) e(i) = g(rng) + 7.0;  // + a clock
    scale.update(1'000'000'000LL * (k + 1), ids, e, H, Eigen::VectorXd::Ones(n), std::vector<int>(n, 0), P);
  }
  EXPECT_NEAR(scale.lambda(), 4.0, 0.8);
  EXPECT_NEAR(scale.scale(), scale.lambda(), 1e-9);
}

}  // namespace
}  // namespace rtfgo

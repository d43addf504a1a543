// The smoother's priors from a covariance (issue 15, finding 12): a covariance
// without a Cholesky factor (not positive definite, or not finite) is refused,
// not turned into a prior of NaNs that poisons every later solve.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <optional>

#include "estimator/smoother.h"

namespace rtfgo {
namespace {

TEST(SmootherPrior, InitialCovarianceWithoutCholeskyFactorIsRefused) {
  const EstimatorOptions options;
  const EarthModel earth = EarthModel::flat(Eigen::Vector3d(0.0, 0.0, -9.80665));
  NavState x0;
  x0.t_ns = secondsToNs(1.0);
  Matrix15d nan = Matrix15d::Identity();
  nan(4, 4) = std::numeric_limits<double>::quiet_NaN();
  Matrix15d indefinite = Matrix15d::Identity();
  indefinite(0, 1) = indefinite(1, 0) = 2.0;
  for (const Matrix15d& P0 : {Matrix15d(-Matrix15d::Identity()), Matrix15d(Matrix15d::Zero()), nan, indefinite}) {
    FixedLagSmoother s(options, earth);
    (void)s.initialize(x0, P0, true, std::nullopt);
    EXPECT_FALSE(s.initialized()) << P0.diagonal().transpose();
  }
  FixedLagSmoother ok(options, earth);
  (void)ok.initialize(x0, Matrix15d::Identity() * 1e-4, true, std::nullopt);
  ASSERT_TRUE(ok.initialized());
  EXPECT_TRUE(ok.newest().p_w_b.allFinite());
  EXPECT_TRUE(ok.newestCovariance().allFinite());
}

}  // namespace
}  // namespace rtfgo

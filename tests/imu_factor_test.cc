// ImuFactor: analytic vs numeric Jacobians (through PoseManifold::Plus),
// zero residual at consistent states, whitening, guards and a Ceres solve.
#include "estimator/factors/imu_factor.h"

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <memory>
#include <random>

#include "estimator/factors/bias_factor.h"
#include "estimator/factors/pose_manifold.h"
#include "estimator/math/so3.h"
#include "estimator/state_layout.h"
#include "tests/support/numeric_jacobian.h"

namespace rtfgo {
namespace {

const Eigen::Vector3d kG(0.0, 0.0, -9.81);
using Vec9 = Eigen::Matrix<double, 9, 1>;
using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

using test::randomVec;

// 1 s of random, non-trivial IMU data at 200 Hz around gravity.
std::shared_ptr<Preintegration> randomPreintegration(std::mt19937& rng) {
  auto pre = std::make_shared<Preintegration>(randomVec(rng, 0.1), randomVec(rng, 0.01), ImuNoise{});
  const Eigen::Vector3d f0 = Eigen::Vector3d(0, 0, 9.81) + randomVec(rng, 2.0);
  const Eigen::Vector3d w0 = randomVec(rng, 0.5);
  for (int k = 0; k < 200; ++k) {
    const double t = 0.005 * k;
    pre->integrate(0.005, f0 + randomVec(rng, 0.5) + Eigen::Vector3d(std::sin(3 * t), 0, 0),
                   w0 + randomVec(rng, 0.05));
  }
  return pre;
}

NavState randomState(std::mt19937& rng) {
  NavState s;
  const Eigen::Vector3d aa = randomVec(rng, 1.5);
  s.q_w_b = Eigen::Quaterniond(Eigen::AngleAxisd(aa.norm(), aa.normalized()));
  s.p_w_b = randomVec(rng, 50.0);
  s.v_w = randomVec(rng, 10.0);
  s.b_a = randomVec(rng, 0.2);
  s.b_g = randomVec(rng, 0.02);
  return s;
}

struct Blocks {
  std::array<double, kPoseSize> pose_i, pose_j;
  std::array<double, kSpeedBiasSize> sb_i, sb_j;
  Blocks(const NavState& i, const NavState& j) {
    i.toBlocks(pose_i.data(), sb_i.data());
    j.toBlocks(pose_j.data(), sb_j.data());
  }
  double* block(int k) {
    switch (k) {
      case 0: return pose_i.data();
      case 1: return sb_i.data();
      case 2: return pose_j.data();
      default: return sb_j.data();
    }
  }
};

Vec9 evaluate(const ImuFactor& f, Blocks b) {
  const double* params[4] = {b.block(0), b.block(1), b.block(2), b.block(3)};
  Vec9 r;
  EXPECT_TRUE(f.Evaluate(params, r.data(), nullptr));
  return r;
}

// Numeric tangent Jacobian of the whitened residual w.r.t. block k (central
// differences through PoseManifold::Plus for poses, plain + otherwise).
RowMajor numericJacobian(const ImuFactor& f, Blocks b, int k) {
  const bool pose = (k == 0 || k == 2);
  const int n = pose ? kPoseTangentSize : kSpeedBiasSize;
  const double h = 1e-6;
  RowMajor J(9, n);
  for (int c = 0; c < n; ++c) {
    Vec9 r[2];
    for (int s = 0; s < 2; ++s) {
      Blocks bp = b;
      double delta[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
      delta[c] = (s == 0 ? h : -h);
      if (pose) {
        posePlus(b.block(k), delta, bp.block(k));
      } else {
        bp.block(k)[c] += delta[c];
      }
      r[s] = evaluate(f, bp);
    }
    J.col(c) = (r[0] - r[1]) / (2 * h);
  }
  return J;
}

void expectJacobiansMatch(const ImuFactor& f, Blocks b) {
  const double* params[4] = {b.block(0), b.block(1), b.block(2), b.block(3)};
  Vec9 r;
  std::array<RowMajor, 4> J = {RowMajor(9, 7), RowMajor(9, 9), RowMajor(9, 7), RowMajor(9, 9)};
  double* jac[4] = {J[0].data(), J[1].data(), J[2].data(), J[3].data()};
  ASSERT_TRUE(f.Evaluate(params, r.data(), jac));
  EXPECT_LT((r - evaluate(f, b)).norm(), 1e-12 * (1.0 + r.norm()));
  for (int k = 0; k < 4; ++k) {
    const RowMajor Jn = numericJacobian(f, b, k);
    const RowMajor Ja = (k == 0 || k == 2) ? RowMajor(J[k].leftCols(6)) : J[k];
    const double scale = std::max(1.0, Ja.cwiseAbs().maxCoeff());
    EXPECT_LT((Ja - Jn).cwiseAbs().maxCoeff(), 1e-6 * scale)
        << "block " << k << "\nanalytic\n" << Ja << "\nnumeric\n" << Jn;
    if (k == 0 || k == 2) {
      EXPECT_EQ(J[k].col(6).cwiseAbs().maxCoeff(), 0.0);
    }
  }
  // b_j does not enter; v_j does.
  EXPECT_EQ(J[3].rightCols(6).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_GT(J[3].leftCols(3).cwiseAbs().maxCoeff(), 1.0);
}

TEST(ImuFactor, AnalyticJacobiansMatchNumericAtRandomStates) {
  for (unsigned seed : {1u, 2u, 3u, 4u, 5u}) {
    SCOPED_TRACE(seed);
    std::mt19937 rng(seed);
    const auto pre = randomPreintegration(rng);
    const ImuFactor f(pre, kG);
    ASSERT_TRUE(f.valid());
    NavState i = randomState(rng);
    i.b_a = pre->b_a_lin() + randomVec(rng, 0.05);  // δb != 0: correction terms active
    i.b_g = pre->b_g_lin() + randomVec(rng, 0.01);
    // j: the prediction moved well away (large rotation residual, Jr⁻¹ non-trivial).
    NavState j = pre->predict(i, kG);
    j.p_w_b += randomVec(rng, 2.0);
    j.v_w += randomVec(rng, 1.0);
    const Eigen::Vector3d dth = randomVec(rng, 0.4);
    j.q_w_b = j.q_w_b * so3::expQ(dth);
    j.b_a = randomVec(rng, 0.2);
    j.b_g = randomVec(rng, 0.02);
    Blocks b(i, j);
    EXPECT_GT(f.unwhitenedResidual(i, j).segment<3>(3).norm(), 0.1);
    expectJacobiansMatch(f, b);
  }
}

TEST(ImuFactor, ResidualIsZeroAtThePrediction) {
  for (unsigned seed : {11u, 12u, 13u}) {
    std::mt19937 rng(seed);
    const auto pre = randomPreintegration(rng);
    const ImuFactor f(pre, kG);
    NavState i = randomState(rng);
    const NavState j = pre->predict(i, kG);
    const Vec9 e = evaluate(f, Blocks(i, j));
    EXPECT_LT(e.norm(), 1e-6) << e.transpose();
    // ... and grows as expected when j is moved: r_Δp = R_iᵀ δp_j.
    NavState j2 = j;
    const Eigen::Vector3d dp(0.1, -0.05, 0.2);
    j2.p_w_b += dp;
    const Vec9 r2 = f.unwhitenedResidual(i, j2);
    EXPECT_LT((r2.head<3>() - i.q_w_b.conjugate() * dp).norm(), 1e-9);
    EXPECT_LT(r2.tail<6>().norm(), 1e-9);
  }
}

// The Earth-fixed world frame (earth_model.h): the Coriolis terms are linear in v_i
// and v_j. The Earth rate is exaggerated 1000x so that the columns it adds are well
// above the finite-difference noise.
const Eigen::Vector3d kEarthRateLarge = 1000.0 * Eigen::Vector3d(0.0, 6.74e-5, 2.76e-5);

TEST(ImuFactor, CoriolisJacobiansMatchNumericAtRandomStates) {
  for (unsigned seed : {31u, 32u, 33u}) {
    SCOPED_TRACE(seed);
    std::mt19937 rng(seed);
    const auto pre = randomPreintegration(rng);
    const ImuFactor f(pre, kG, kEarthRateLarge);
    ASSERT_TRUE(f.valid());
    NavState i = randomState(rng);
    i.b_a = pre->b_a_lin() + randomVec(rng, 0.05);
    i.b_g = pre->b_g_lin() + randomVec(rng, 0.01);
    NavState j = pre->predict(i, kG, kEarthRateLarge);
    j.p_w_b += randomVec(rng, 2.0);
    j.v_w += randomVec(rng, 1.0);
    j.q_w_b = j.q_w_b * so3::expQ(randomVec(rng, 0.4));
    expectJacobiansMatch(f, Blocks(i, j));
    // The Coriolis terms are really there: the factor without them disagrees.
    const ImuFactor plain(pre, kG);
    EXPECT_GT((f.unwhitenedResidual(i, j) - plain.unwhitenedResidual(i, j)).norm(), 0.1);
  }
}

TEST(ImuFactor, CoriolisResidualIsZeroAtThePrediction) {
  for (unsigned seed : {41u, 42u}) {
    std::mt19937 rng(seed);
    const auto pre = randomPreintegration(rng);
    const ImuFactor f(pre, kG, kEarthRateLarge);
    const NavState i = randomState(rng);
    const NavState j = pre->predict(i, kG, kEarthRateLarge);
    EXPECT_LT(f.unwhitenedResidual(i, j).norm(), 1e-9);
    // Against the prediction of a world that does not turn, the velocity residual is
    // the Coriolis change T w × (v_i + v_j) in the body frame of i.
    const NavState j0 = pre->predict(i, kG);
    const double T = pre->dt_s();
    const Eigen::Vector3d dv_coriolis_w = j.v_w - j0.v_w;
    EXPECT_LT((dv_coriolis_w + T * kEarthRateLarge.cross(i.v_w + j.v_w)).norm(), 1e-9);
  }
}

TEST(ImuFactor, WhiteningMatchesTheCovariance) {
  std::mt19937 rng(21);
  const auto pre = randomPreintegration(rng);
  const ImuFactor f(pre, kG);
  const Eigen::Matrix<double, 9, 9> W = f.sqrtInformation();
  const Eigen::Matrix<double, 9, 9> P = pre->covariance();
  // W Σ Wᵀ = I (up to the 1e-9 relative floor) and e = W r.
  EXPECT_LT((W * P * W.transpose() - Eigen::Matrix<double, 9, 9>::Identity()).norm(), 1e-6);
  const NavState i = randomState(rng);
  NavState j = randomState(rng);
  Blocks b(i, j);
  EXPECT_LT((evaluate(f, b) - W * f.unwhitenedResidual(i, j)).norm(), 1e-9 * evaluate(f, b).norm());
}

// Truth states of an analytic trajectory: constant yaw rate, constant body
// acceleration circle-like motion, sampled ideally at 200 Hz.
TEST(ImuFactor, ResidualIsSmallForTruthStates) {
  auto R_at = [](double t) {
    return Eigen::Matrix3d(Eigen::AngleAxisd(0.3 * t, Eigen::Vector3d::UnitZ()) *
                           Eigen::AngleAxisd(0.1 * std::sin(t), Eigen::Vector3d::UnitX()));
  };
  auto w_at = [](double t) {  // body rate of Rz(0.3t) Rx(0.1 sin t)
    const double r = 0.1 * std::sin(t), r_d = 0.1 * std::cos(t);
    return Eigen::Vector3d(r_d, 0.3 * std::sin(r), 0.3 * std::cos(r));
  };
  auto p_at = [](double t) { return Eigen::Vector3d(10 * std::sin(0.2 * t), 4 * t, std::sin(t)); };
  auto v_at = [](double t) { return Eigen::Vector3d(2 * std::cos(0.2 * t), 4, std::cos(t)); };
  auto a_at = [](double t) { return Eigen::Vector3d(-0.4 * std::sin(0.2 * t), 0, -std::sin(t)); };
  auto f_at = [&](double t) -> Eigen::Vector3d { return R_at(t).transpose() * (a_at(t) - kG); };
  const double t0 = 2.0, dt = 0.005;
  auto pre = std::make_shared<Preintegration>(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), ImuNoise{});
  for (int k = 0; k < 200; ++k) {
    const double ta = t0 + k * dt, tb = ta + dt;
    pre->integrate(dt, 0.5 * (f_at(ta) + f_at(tb)), 0.5 * (w_at(ta) + w_at(tb)));
  }
  const ImuFactor f(pre, kG);
  NavState i, j;
  i.q_w_b = Eigen::Quaterniond(R_at(t0));
  i.p_w_b = p_at(t0);
  i.v_w = v_at(t0);
  j.q_w_b = Eigen::Quaterniond(R_at(t0 + 1.0));
  j.p_w_b = p_at(t0 + 1.0);
  j.v_w = v_at(t0 + 1.0);
  const Vec9 r = f.unwhitenedResidual(i, j);
  EXPECT_LT(r.head<3>().norm(), 1e-3);        // m (first-order Euler term)
  EXPECT_LT(r.segment<3>(3).norm(), 1e-6);    // rad
  EXPECT_LT(r.tail<3>().norm(), 2e-3);        // m/s
  EXPECT_LT(evaluate(f, Blocks(i, j)).norm(), 1.0);  // well inside 1 sigma
  // A wrong gravity sign is caught by the factor (the test can fail).
  const ImuFactor wrong(pre, -kG);
  EXPECT_GT(wrong.unwhitenedResidual(i, j).tail<3>().norm(), 10.0);
}

TEST(ImuFactor, GuardsAgainstBadInput) {
  std::mt19937 rng(31);
  const auto pre = randomPreintegration(rng);
  const ImuFactor f(pre, kG);
  Blocks b(randomState(rng), randomState(rng));
  b.sb_i[0] = std::numeric_limits<double>::quiet_NaN();
  const double* params[4] = {b.block(0), b.block(1), b.block(2), b.block(3)};
  Vec9 r;
  EXPECT_FALSE(f.Evaluate(params, r.data(), nullptr));
  // An empty preintegration has no usable covariance.
  const ImuFactor empty(std::make_shared<Preintegration>(Eigen::Vector3d::Zero(),
                                                         Eigen::Vector3d::Zero(), ImuNoise{}),
                        kG);
  EXPECT_FALSE(empty.valid());
  EXPECT_FALSE(empty.Evaluate(params, r.data(), nullptr));
  const ImuFactor null_pre(nullptr, kG);
  EXPECT_FALSE(null_pre.valid());
}

TEST(ImuFactor, CeresRecoversThePredictedState) {
  // Node i fixed; node j started far off. IMU + bias random-walk factors
  // alone determine j (15 residuals, 15 unknowns): the solution is predict(i).
  std::mt19937 rng(41);
  const auto pre = randomPreintegration(rng);
  NavState i = randomState(rng);
  i.b_a = pre->b_a_lin() + randomVec(rng, 0.03);
  i.b_g = pre->b_g_lin() + randomVec(rng, 0.005);
  const NavState expect = pre->predict(i, kG);
  NavState j0 = expect;
  j0.p_w_b += Eigen::Vector3d(3, -2, 1);
  j0.v_w += Eigen::Vector3d(-1, 0.5, 0.3);
  j0.q_w_b = j0.q_w_b * so3::expQ(Eigen::Vector3d(0.3, -0.2, 0.25));
  j0.b_a += Eigen::Vector3d(0.05, 0.05, -0.05);
  j0.b_g += Eigen::Vector3d(0.01, -0.01, 0.0);
  Blocks b(i, j0);

  ceres::Problem::Options popts;
  popts.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(popts);
  PoseManifold manifold;
  problem.AddResidualBlock(new ImuFactor(pre, kG), nullptr, b.block(0), b.block(1), b.block(2),
                           b.block(3));
  problem.AddResidualBlock(new BiasRandomWalkFactor(pre->dt_s(), ImuNoise{}), nullptr, b.block(1),
                           b.block(3));
  problem.SetManifold(b.block(0), &manifold);
  problem.SetManifold(b.block(2), &manifold);
  problem.SetParameterBlockConstant(b.block(0));
  problem.SetParameterBlockConstant(b.block(1));
  ceres::Solver::Options opts;
  opts.max_num_iterations = 50;
  opts.function_tolerance = 1e-14;
  opts.gradient_tolerance = 1e-16;
  opts.parameter_tolerance = 1e-14;
  ceres::Solver::Summary summary;
  ceres::Solve(opts, &problem, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.FullReport();
  EXPECT_LT(summary.final_cost, 1e-12);
  NavState j;
  j.fromBlocks(b.block(2), b.block(3));
  EXPECT_LT((j.p_w_b - expect.p_w_b).norm(), 1e-6);
  EXPECT_LT((j.v_w - expect.v_w).norm(), 1e-6);
  EXPECT_LT(so3::log(expect.q_w_b.toRotationMatrix().transpose() * j.q_w_b.toRotationMatrix()).norm(),
            1e-8);
  EXPECT_LT((j.b_a - i.b_a).norm(), 1e-9);
  EXPECT_LT((j.b_g - i.b_g).norm(), 1e-9);
}

}  // namespace
}  // namespace rtfgo

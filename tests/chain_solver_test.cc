// The built-in chain solver (estimator/chain_solver.h) against ceres::Solve:
// the same window problems give the same solution, on hand-built chains and
// through the whole estimator on the simulator; non-chain graphs are refused.
#include <gtest/gtest.h>

#include <ceres/ceres.h>

#include <cmath>
#include <random>

#include "estimator/chain_solver.h"
#include "estimator/factors/gnss_position_factor.h"
#include "estimator/factors/pose_manifold.h"
#include "rtfgo/estimator.h"
#include "sim/simulator.h"

namespace rtfgo {
namespace {

// Nodes tied by a linear prior on node 0, relative "odometry" priors between
// neighbours (LinearPriorFactor on two nodes) and GNSS fixes on every pose
// (one of them an outlier under a Huber loss): a small nonlinear chain.
struct Chain {
  std::vector<std::vector<double>> pose, sb;
  std::vector<std::unique_ptr<ceres::CostFunction>> costs;
  std::vector<std::unique_ptr<ceres::LossFunction>> losses;
  std::vector<ChainFactor> factors;
};

Chain makeChain(int n, std::mt19937& rng) {
  std::normal_distribution<double> N(0.0, 1.0);
  Chain c;
  for (int i = 0; i < n; ++i) {
    const Eigen::Quaterniond q(Eigen::AngleAxisd(0.3 * i + 0.1 * N(rng), Eigen::Vector3d::UnitZ()));
    c.pose.push_back({2.0 * i + 0.3 * N(rng), 0.3 * N(rng), 0.1 * N(rng), q.x(), q.y(), q.z(), q.w()});
    c.sb.push_back(std::vector<double>(9, 0.0));
    for (double& v : c.sb.back()) v = 0.1 * N(rng);
  }
  auto add = [&](ceres::CostFunction* cost, ceres::LossFunction* loss, std::vector<ChainBlock> blocks) {
    c.costs.emplace_back(cost);
    c.losses.emplace_back(loss);
    c.factors.push_back(ChainFactor{cost, loss, std::move(blocks)});
  };
  // Prior on node 0 (pose + speed-bias, 15 rows).
  Eigen::VectorXd x0p = Eigen::Map<Eigen::VectorXd>(c.pose[0].data(), 7);
  Eigen::VectorXd x0s = Eigen::VectorXd::Zero(9);
  add(new LinearPriorFactor({BlockKind::kPose, BlockKind::kSpeedBias}, {x0p, x0s},
                            Eigen::MatrixXd::Identity(15, 15) * 2.0, Eigen::VectorXd::Zero(15)),
      nullptr, {{0, BlockKind::kPose}, {0, BlockKind::kSpeedBias}});
  for (int i = 0; i + 1 < n; ++i) {
    // A relative prior (x_{i+1} − x_i) with a small random dense coupling of the
    // two neighbours' 30 tangent dims (deterministic: seeded by the trial rng).
    Eigen::MatrixXd J(15, 30);
    for (int r = 0; r < 15; ++r) {
      for (int k = 0; k < 30; ++k) J(r, k) = 0.1 * N(rng);
    }
    J.leftCols(15) -= 3.0 * Eigen::MatrixXd::Identity(15, 15);
    J.rightCols(15) += 3.0 * Eigen::MatrixXd::Identity(15, 15);
    Eigen::VectorXd r0(15);
    for (int r = 0; r < 15; ++r) r0[r] = 0.3 * N(rng);
    Eigen::VectorXd pi = Eigen::Map<Eigen::VectorXd>(c.pose[i].data(), 7);
    Eigen::VectorXd pj = Eigen::Map<Eigen::VectorXd>(c.pose[i + 1].data(), 7);
    add(new LinearPriorFactor({BlockKind::kPose, BlockKind::kSpeedBias, BlockKind::kPose, BlockKind::kSpeedBias},
                              {pi, Eigen::VectorXd::Zero(9), pj, Eigen::VectorXd::Zero(9)}, J, r0),
        nullptr, {{i, BlockKind::kPose}, {i, BlockKind::kSpeedBias}, {i + 1, BlockKind::kPose}, {i + 1, BlockKind::kSpeedBias}});
  }
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d z(2.0 * i, 0.0, 0.0);
    if (i == n / 2) z += Eigen::Vector3d(15.0, -10.0, 5.0);  // outlier
    add(new GnssPositionFactor(z, Eigen::Matrix3d::Identity() * 0.25, Eigen::Vector3d(0.5, 0.2, 0.1)),
        new ceres::HuberLoss(1.0), {{i, BlockKind::kPose}});
  }
  return c;
}

double maxDiff(const Chain& a, const Chain& b) {
  double d = 0.0;
  for (std::size_t i = 0; i < a.pose.size(); ++i) {
    for (int k = 0; k < 7; ++k) d = std::max(d, std::abs(a.pose[i][k] - b.pose[i][k]));
    for (int k = 0; k < 9; ++k) d = std::max(d, std::abs(a.sb[i][k] - b.sb[i][k]));
  }
  return d;
}

TEST(ChainSolver, MatchesCeresOnRandomChains) {
  for (int trial = 0; trial < 5; ++trial) {
    std::mt19937 rng(100 + trial);
    Chain mine = makeChain(8, rng);
    std::mt19937 rng2(100 + trial);
    Chain ref = makeChain(8, rng2);

    std::vector<double*> poses, sbs;
    for (std::size_t i = 0; i < mine.pose.size(); ++i) {
      poses.push_back(mine.pose[i].data());
      sbs.push_back(mine.sb[i].data());
    }
    ChainSolverOptions co;
    co.max_iterations = 50;
    co.function_tolerance = 1e-12;
    co.parameter_tolerance = 1e-12;
    co.max_time_s = 10.0;  // converged, as Ceres below, however slow the build (the 50 ms cap is for real time)
    const ChainSolverSummary s = solveChain(poses, sbs, mine.factors, co);
    ASSERT_TRUE(s.usable) << s.termination;
    EXPECT_LT(s.final_cost, s.initial_cost);

    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem p(po);
    for (std::size_t i = 0; i < ref.pose.size(); ++i) {
      p.AddParameterBlock(ref.pose[i].data(), 7, new PoseManifold());
      p.AddParameterBlock(ref.sb[i].data(), 9);
    }
    for (const ChainFactor& f : ref.factors) {
      std::vector<double*> ptrs;
      for (const ChainBlock& b : f.blocks) {
        ptrs.push_back(b.kind == BlockKind::kPose ? ref.pose[b.node].data() : ref.sb[b.node].data());
      }
      p.AddResidualBlock(const_cast<ceres::CostFunction*>(f.cost), const_cast<ceres::LossFunction*>(f.loss), ptrs);
    }
    ceres::Solver::Options o;
    o.max_num_iterations = 100;
    o.function_tolerance = 1e-14;
    o.parameter_tolerance = 1e-14;
    o.gradient_tolerance = 1e-14;
    ceres::Solver::Summary cs;
    ceres::Solve(o, &p, &cs);
    ASSERT_TRUE(cs.IsSolutionUsable());
    EXPECT_NEAR(s.final_cost, cs.final_cost, 1e-6 * (1.0 + cs.final_cost)) << s.termination << " " << s.iterations << " vs " << cs.BriefReport();
    EXPECT_LT(maxDiff(mine, ref), 1e-5) << "trial " << trial;
  }
}

TEST(ChainSolver, RefusesFactorsThatBreakTheChain) {
  std::mt19937 rng(7);
  Chain c = makeChain(4, rng);
  std::vector<double*> poses, sbs;
  for (std::size_t i = 0; i < c.pose.size(); ++i) {
    poses.push_back(c.pose[i].data());
    sbs.push_back(c.sb[i].data());
  }
  const std::vector<std::vector<double>> before = c.pose;
  // A factor tying node 0 to node 2 (not neighbours).
  ChainFactor bad = c.factors[1];
  bad.blocks[2].node = 2;
  bad.blocks[3].node = 2;
  c.factors.push_back(bad);
  const ChainSolverSummary s = solveChain(poses, sbs, c.factors, ChainSolverOptions{});
  EXPECT_FALSE(s.usable);
  EXPECT_EQ(s.termination, "NOT_A_CHAIN");
  EXPECT_EQ(c.pose, before) << "blocks untouched";
}

TEST(ChainSolver, EstimatorGivesTheSameTrajectoryAsWithCeres) {
  sim::SimOptions so;
  so.motion = sim::Motion::kUrbanDrive;
  so.duration_s = 60.0;
  so.seed = 5;
  so.imu_noise.accel_bias_prior_mps2 = 0.1;
  so.outages_s = {{30.0, 38.0}};
  const sim::SimData d = sim::simulate(so);
  auto run = [&](bool chain) {
    EstimatorOptions o;
    o.imu = so.imu_noise;
    o.R_v_b = d.R_v_b;
    o.l_b_ant_m = so.l_b_ant;
    o.gnss_cov_scale = 1.0;
    o.chain_solver = chain;
    o.max_solve_time_s = 10.0;  // no wall-time cut: compare converged solutions
    o.solver_function_tolerance = 1e-10;
    auto est = Estimator::create(o);
    EXPECT_TRUE(est.ok());
    std::size_t g = 0;
    for (const ImuSample& s : d.imu) {
      EXPECT_TRUE(est.value()->addImu(s).ok());
      for (; g < d.gnss.size() && d.gnss[g].t_ns <= s.t_ns; ++g) EXPECT_TRUE(est.value()->addGnss(d.gnss[g]).ok());
    }
    est.value()->finish();
    return est.value()->finalStates();
  };
  const std::vector<Estimate> a = run(true), b = run(false);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GT(a.size(), 50u);
  double max_dp = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].t_ns, b[i].t_ns);
    max_dp = std::max(max_dp, (a[i].p_w_b - b[i].p_w_b).norm());
  }
  EXPECT_LT(max_dp, 1e-3) << "chain vs Ceres final states differ by " << max_dp << " m";
}

// One ChainSolver reused across windows of different sizes (as the smoother
// does) gives bit-identical results to a fresh one-shot solve: the work space
// keeps no state between solves.
TEST(ChainSolver, ReusedSolverMatchesOneShotSolves) {
  ChainSolver reused;
  for (int trial = 0; trial < 4; ++trial) {
    const int n = trial % 2 == 0 ? 9 : 4;  // grow, shrink, grow, shrink
    std::mt19937 rng(300 + trial), rng2(300 + trial);
    Chain a = makeChain(n, rng), b = makeChain(n, rng2);
    auto blocks = [](Chain& c, std::vector<double*>* poses, std::vector<double*>* sbs) {
      for (std::size_t i = 0; i < c.pose.size(); ++i) {
        poses->push_back(c.pose[i].data());
        sbs->push_back(c.sb[i].data());
      }
    };
    std::vector<double*> pa, sa, pb, sb;
    blocks(a, &pa, &sa);
    blocks(b, &pb, &sb);
    ChainSolverOptions co;
    co.max_iterations = 50;
    co.max_time_s = 10.0;  // no wall-time cut: both runs do the same iterations
    const ChainSolverSummary ra = reused.solve(pa, sa, a.factors, co);
    const ChainSolverSummary rb = solveChain(pb, sb, b.factors, co);
    ASSERT_TRUE(ra.usable && rb.usable);
    EXPECT_EQ(ra.iterations, rb.iterations) << "trial " << trial;
    EXPECT_EQ(ra.final_cost, rb.final_cost) << "trial " << trial;
    EXPECT_EQ(maxDiff(a, b), 0.0) << "trial " << trial;
    EXPECT_LT(ra.final_cost, ra.initial_cost);
  }
}

}  // namespace
}  // namespace rtfgo

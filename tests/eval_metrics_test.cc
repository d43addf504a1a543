// rtfgo::eval on hand-made tracks with known answers: constant offsets,
// interpolation, the 1.5 s gap rule, availability and A(theta) over ALL
// truth epochs, the 1 Hz truth grid, segment windows, the sample snap rule,
// percentiles and the Markdown table.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "estimator/geodesy.h"
#include "eval/metrics.h"
#include "eval/table.h"
#include "eval/trajectory.h"

namespace rtfgo::eval {
namespace {

constexpr TimeNs kT0 = 1436038458LL * kNsPerS;  // a whole GPS second (drive-0708 start)
constexpr TimeNs kMs = 1'000'000;

const LocalFrame& frame() {
  static const LocalFrame f(40.0966268, -105.1474483, 1601.474);
  return f;
}

TruthPoint truthAt(TimeNs t_ns, const Eigen::Vector3d& p_enu) {
  TruthPoint p;
  p.t_ns = t_ns;
  frame().toLlh(p_enu, &p.lat_deg, &p.lon_deg, &p.h_m);
  return p;
}

EstimatePoint estAt(TimeNs t_ns, const Eigen::Vector3d& p_enu) {
  EstimatePoint p;
  p.t_ns = t_ns;
  frame().toLlh(p_enu, &p.lat_deg, &p.lon_deg, &p.h_m);
  return p;
}

// Truth moving east at 10 m/s from the frame origin, one row every step_ns.
Eigen::Vector3d track(TimeNs t_ns) { return Eigen::Vector3d(10.0 * nsToSeconds(t_ns - kT0), 0.0, 0.0); }

std::vector<TruthPoint> truthTrack(int n, TimeNs step_ns, TimeNs first_ns = kT0) {
  std::vector<TruthPoint> out;
  for (int i = 0; i < n; ++i) out.push_back(truthAt(first_ns + i * step_ns, track(first_ns + i * step_ns)));
  return out;
}

MetricsOptions allEpochs() {
  MetricsOptions o;
  o.truth_1hz = false;
  return o;
}

TEST(EvalMetrics, ConstantOffsetGivesRmseEqualToOffset) {
  const std::vector<TruthPoint> truth = truthTrack(20, kNsPerS);
  std::vector<EstimatePoint> est;
  for (const TruthPoint& t : truth) est.push_back(estAt(t.t_ns, track(t.t_ns) + Eigen::Vector3d(3.0, 4.0, 12.0)));
  const SegmentMetrics m = evaluate(truth, est, {}, allEpochs()).at(0);
  EXPECT_EQ(m.segment, "whole");
  EXPECT_EQ(m.truth_epochs, 20);
  EXPECT_EQ(m.solved_epochs, 20);
  EXPECT_DOUBLE_EQ(m.availability_pct, 100.0);
  EXPECT_NEAR(m.rmse_3d_m, 13.0, 1e-6);
  EXPECT_NEAR(m.rmse_h_m, 5.0, 1e-6);
  EXPECT_NEAR(m.rmse_v_m, 12.0, 1e-6);
  EXPECT_NEAR(m.median_3d_m, 13.0, 1e-6);
  EXPECT_NEAR(m.p95_3d_m, 13.0, 1e-6);
  EXPECT_NEAR(m.max_3d_m, 13.0, 1e-6);
  ASSERT_EQ(m.availability_at_pct.size(), 8u);
  const std::vector<double> expected{0, 0, 0, 0, 100, 100, 100, 100};  // 13 m: above 10, below 15
  for (std::size_t k = 0; k < expected.size(); ++k) EXPECT_DOUBLE_EQ(m.availability_at_pct[k], expected[k]) << k;

  const std::vector<EpochError> e = epochErrors(truth, est, allEpochs());
  ASSERT_EQ(e.size(), 20u);
  EXPECT_TRUE(e[7].solved);
  EXPECT_NEAR(e[7].err_enu_m.x(), 3.0, 1e-6);
  EXPECT_NEAR(e[7].err_enu_m.y(), 4.0, 1e-6);
  EXPECT_NEAR(e[7].err_enu_m.z(), 12.0, 1e-6);
}

// Integrity figures: 20 epochs with a 13 m error (3, 4, 12); the first 10 claim sd
// (1, 1, 1) m (NEES 169: misleading, and 13 m under a 1.73 m 3D sd: hazardous), the
// next 5 claim (3, 4, 12) m (NEES 3, honest), the last 5 state no sigma.
TEST(EvalMetrics, MisleadingAndHazardousRatesFollowTheClaimedSigma) {
  const std::vector<TruthPoint> truth = truthTrack(20, kNsPerS);
  std::vector<EstimatePoint> est;
  for (std::size_t k = 0; k < truth.size(); ++k) {
    EstimatePoint e = estAt(truth[k].t_ns, track(truth[k].t_ns) + Eigen::Vector3d(3.0, 4.0, 12.0));
    if (k < 10) e.sd_enu_m = Eigen::Vector3d(1.0, 1.0, 1.0);
    else if (k < 15) e.sd_enu_m = Eigen::Vector3d(3.0, 4.0, 12.0);
    est.push_back(e);
  }
  const SegmentMetrics m = evaluate(truth, est, {}, allEpochs()).at(0);
  EXPECT_EQ(m.integrity_epochs, 15);
  EXPECT_NEAR(m.misleading_pct, 100.0 * 10 / 15, 1e-9);
  EXPECT_NEAR(m.hazardous_pct, 100.0 * 10 / 15, 1e-9);
  EXPECT_NEAR(m.median_error_to_sd, 13.0 / std::sqrt(3.0), 1e-6);  // 10 of 15 at 7.5, 5 at 1
  const std::string table = formatIntegrityTable({m});
  EXPECT_NE(table.find("| whole | 15 | 66.7 | 66.7 | 7.51 |"), std::string::npos) << table;

  // A consistent sigma (the error itself per axis, NEES 3) is neither misleading nor hazardous.
  for (EstimatePoint& e : est) e.sd_enu_m = Eigen::Vector3d(3.0, 4.0, 12.0);
  const SegmentMetrics ok = evaluate(truth, est, {}, allEpochs()).at(0);
  EXPECT_EQ(ok.integrity_epochs, 20);
  EXPECT_DOUBLE_EQ(ok.misleading_pct, 0.0);
  EXPECT_DOUBLE_EQ(ok.hazardous_pct, 0.0);
  // No sigma anywhere: no integrity figures and no table.
  for (EstimatePoint& e : est) e.sd_enu_m = Eigen::Vector3d::Constant(NAN);
  const SegmentMetrics none = evaluate(truth, est, {}, allEpochs()).at(0);
  EXPECT_EQ(none.integrity_epochs, 0);
  EXPECT_TRUE(std::isnan(none.misleading_pct));
  EXPECT_EQ(formatIntegrityTable({none}), "");
}

TEST(EvalMetrics, InterpolatesLinearlyInEnuBetweenSamples) {
  // 1 Hz estimate on the truth line, 4 Hz truth: interpolation is exact.
  const std::vector<TruthPoint> truth = truthTrack(37, 250 * kMs);
  std::vector<EstimatePoint> est;
  for (int i = 0; i <= 9; ++i) est.push_back(estAt(kT0 + i * kNsPerS, track(kT0 + i * kNsPerS)));
  const std::vector<EpochError> e = epochErrors(truth, est, allEpochs());
  ASSERT_EQ(e.size(), 37u);
  for (const EpochError& x : e) {
    ASSERT_TRUE(x.solved);
    EXPECT_LT(x.err_enu_m.norm(), 1e-6);
  }
  // A step estimate: (0,0,0) at t0, (4,0,-2) at t0 + 1 s; truth at rest.
  const std::vector<TruthPoint> rest{truthAt(kT0 + 250 * kMs, Eigen::Vector3d::Zero())};
  const std::vector<EstimatePoint> step{estAt(kT0, Eigen::Vector3d::Zero()), estAt(kT0 + kNsPerS, Eigen::Vector3d(4, 0, -2))};
  const std::vector<EpochError> s = epochErrors(rest, step, allEpochs());
  ASSERT_TRUE(s.at(0).solved);
  EXPECT_NEAR(s[0].err_enu_m.x(), 1.0, 1e-6);
  EXPECT_NEAR(s[0].err_enu_m.z(), -0.5, 1e-6);
}

TEST(EvalMetrics, GapsLongerThanMaxGapHaveNoSolution) {
  const std::vector<TruthPoint> truth = truthTrack(13, 500 * kMs);  // t0 .. t0 + 6 s
  // Samples at 0, 1, 2, then 4 (2 s gap), 5.5 (exactly 1.5 s), then 7.000000001 (1.5 s + 1 ns).
  std::vector<EstimatePoint> est;
  for (const TimeNs t : {kT0, kT0 + kNsPerS, kT0 + 2 * kNsPerS, kT0 + 4 * kNsPerS, kT0 + 5500 * kMs}) {
    est.push_back(estAt(t, track(t)));
  }
  const std::vector<EpochError> e = epochErrors(truth, est, allEpochs());
  ASSERT_EQ(e.size(), 13u);
  const std::vector<bool> solved{true, true, true, true, true,    // 0 .. 2 s
                                 false, false, false,             // 2.5, 3, 3.5 s: inside the 2 s gap
                                 true, true, true, true,          // 4 (on a sample), 4.5, 5, 5.5 s: 1.5 s gap is allowed
                                 false};                          // 6 s: after the last sample, no extrapolation
  for (std::size_t i = 0; i < solved.size(); ++i) EXPECT_EQ(e[i].solved, solved[i]) << "epoch " << i;
  for (const EpochError& x : e) {
    if (!x.solved) {
      EXPECT_EQ(x.err_enu_m, Eigen::Vector3d::Zero());
    }
  }

  const std::vector<TruthPoint> mid{truthAt(kT0 + 750 * kMs, track(kT0 + 750 * kMs))};
  const std::vector<EstimatePoint> just_too_far{estAt(kT0, track(kT0)),
                                                estAt(kT0 + 1500 * kMs + 1, track(kT0 + 1500 * kMs + 1))};
  EXPECT_FALSE(epochErrors(mid, just_too_far, allEpochs()).at(0).solved);
  MetricsOptions wide = allEpochs();
  wide.max_gap_s = 2.0;
  EXPECT_TRUE(epochErrors(mid, just_too_far, wide).at(0).solved);
}

TEST(EvalMetrics, AvailabilityAndThresholdsCountAllTruthEpochs) {
  // 10 truth epochs at rest, 4 of them with a solution: 3D errors 0.5, 1.5, 4, 12 m.
  std::vector<TruthPoint> truth;
  for (int i = 0; i < 10; ++i) truth.push_back(truthAt(kT0 + i * 10 * kNsPerS, Eigen::Vector3d::Zero()));
  const std::vector<double> err{0.5, 1.5, 4.0, 12.0};
  std::vector<EstimatePoint> est;
  for (int i = 0; i < 4; ++i) est.push_back(estAt(truth[2 * i].t_ns, Eigen::Vector3d(0, 0, err[i])));
  const SegmentMetrics m = evaluate(truth, est, {{"all", {}}}, allEpochs()).at(0);
  EXPECT_EQ(m.segment, "all");
  EXPECT_EQ(m.truth_epochs, 10);
  EXPECT_EQ(m.solved_epochs, 4);
  EXPECT_DOUBLE_EQ(m.availability_pct, 40.0);
  const std::vector<double> expected{10, 20, 30, 30, 40, 40, 40, 40};
  for (std::size_t k = 0; k < expected.size(); ++k) EXPECT_NEAR(m.availability_at_pct[k], expected[k], 1e-9) << k;
  EXPECT_NEAR(m.rmse_3d_m, std::sqrt((0.25 + 2.25 + 16.0 + 144.0) / 4.0), 1e-6);
  EXPECT_NEAR(m.rmse_v_m, m.rmse_3d_m, 1e-6);
  EXPECT_NEAR(m.rmse_h_m, 0.0, 1e-6);
  EXPECT_NEAR(m.median_3d_m, 2.75, 1e-6);        // (1.5 + 4) / 2
  EXPECT_NEAR(m.p95_3d_m, 4.0 + 0.85 * 8.0, 1e-6);  // position 0.95 * 3 = 2.85
  EXPECT_NEAR(m.max_3d_m, 12.0, 1e-6);

  // No solution at all: statistics are NaN, percentages 0.
  const SegmentMetrics none = evaluate(truth, {}, {}, allEpochs()).at(0);
  EXPECT_EQ(none.truth_epochs, 10);
  EXPECT_EQ(none.solved_epochs, 0);
  EXPECT_DOUBLE_EQ(none.availability_pct, 0.0);
  EXPECT_TRUE(std::isnan(none.rmse_3d_m));
  EXPECT_TRUE(std::isnan(none.p95_3d_m));
  EXPECT_DOUBLE_EQ(none.availability_at_pct.at(7), 0.0);
}

TEST(EvalMetrics, PercentileIsNumpyLinear) {
  EXPECT_DOUBLE_EQ(percentileLinear({4, 1, 3, 2}, 50.0), 2.5);
  EXPECT_NEAR(percentileLinear({4, 1, 3, 2}, 95.0), 3.85, 1e-12);
  EXPECT_DOUBLE_EQ(percentileLinear({7}, 95.0), 7.0);
  EXPECT_DOUBLE_EQ(percentileLinear({1, 2, 3}, 100.0), 3.0);
  EXPECT_DOUBLE_EQ(percentileLinear({1, 2, 3}, 0.0), 1.0);
  EXPECT_TRUE(std::isnan(percentileLinear({}, 50.0)));
}

TEST(EvalMetrics, OneHertzGridTakesTheRowNearestEachWholeSecond) {
  // Rows at .249/.499/.749/.999 like drive-0708, from t0 + 0.499 s to
  // t0 + 5.999 s, with t0 + 3.999 .. 4.749 s missing: second 4 (rows in
  // [3.5 s, 4.5 s)) then only has t0 + 3.749 s, second 0 only t0 + 0.499 s.
  std::vector<TruthPoint> truth;
  for (TimeNs t = kT0 + 499 * kMs; t <= kT0 + 6 * kNsPerS; t += 250 * kMs) {
    if (t > kT0 + 3749 * kMs && t < kT0 + 4999 * kMs) continue;
    truth.push_back(truthAt(t, track(t)));
  }
  std::vector<TimeNs> picked;
  for (const std::size_t i : selectTruth1Hz(truth)) picked.push_back(truth[i].t_ns - kT0);
  const std::vector<TimeNs> expected{499 * kMs, 999 * kMs, 1999 * kMs, 2999 * kMs, 3749 * kMs, 4999 * kMs, 5999 * kMs};
  EXPECT_EQ(picked, expected);

  // Ties keep the earlier row; t = k + 0.5 s belongs to k + 1.
  const std::vector<TruthPoint> tie{truthAt(kT0 - 250 * kMs, Eigen::Vector3d::Zero()),
                                    truthAt(kT0 + 250 * kMs, Eigen::Vector3d::Zero()),
                                    truthAt(kT0 + 500 * kMs, Eigen::Vector3d::Zero())};
  const std::vector<std::size_t> tie_idx = selectTruth1Hz(tie);
  EXPECT_EQ(tie_idx, (std::vector<std::size_t>{0, 2}));

  // Already 1 Hz: every row stays.
  EXPECT_EQ(selectTruth1Hz(truthTrack(30, kNsPerS)).size(), 30u);

  // epochErrors / evaluate use the grid by default (truth_1hz = true).
  std::vector<EstimatePoint> est;
  for (int i = 0; i <= 7; ++i) est.push_back(estAt(kT0 + i * kNsPerS - kMs, track(kT0 + i * kNsPerS - kMs)));
  EXPECT_EQ(epochErrors(truth, est, MetricsOptions{}).size(), expected.size());
  EXPECT_EQ(evaluate(truth, est, {}, MetricsOptions{}).at(0).truth_epochs, 7);
  EXPECT_EQ(evaluate(truth, est, {}, allEpochs()).at(0).truth_epochs, static_cast<int>(truth.size()));
}

TEST(EvalMetrics, WindowsAreInclusiveAndTheGridIsOfTheWholeTrack) {
  const std::vector<TruthPoint> truth = truthTrack(41, 250 * kMs);  // t0 .. t0 + 10 s at 4 Hz
  const std::vector<EstimatePoint> est{estAt(kT0 + 2 * kNsPerS, track(kT0 + 2 * kNsPerS)),
                                       estAt(kT0 + 3 * kNsPerS, track(kT0 + 3 * kNsPerS))};
  const SegmentSpec two{"two", {{kT0 + kNsPerS, kT0 + 2 * kNsPerS}, {kT0 + 5 * kNsPerS, kT0 + 6 * kNsPerS}}};
  // A window end 1 ns short of a truth stamp still holds it (float-second bounds), 10 us short does not.
  const SegmentSpec rounded{"rounded", {{kT0 + 2 * kNsPerS + 1, kT0 + 3 * kNsPerS - 1}}};
  const SegmentSpec narrow{"narrow", {{kT0 + 2 * kNsPerS + 10'000, kT0 + 3 * kNsPerS - 10'000}}};
  const SegmentSpec gap{"gap", {{kT0 + 2 * kNsPerS, kT0 + 3 * kNsPerS}}};
  const std::vector<SegmentMetrics> m = evaluate(truth, est, {two, rounded, narrow, gap}, allEpochs());
  ASSERT_EQ(m.size(), 4u);
  EXPECT_EQ(m[0].segment, "two");
  EXPECT_EQ(m[0].truth_epochs, 10);  // 5 + 5 rows, ends included
  EXPECT_EQ(m[0].solved_epochs, 1);  // only t0 + 2 s lies on/inside the estimate
  EXPECT_DOUBLE_EQ(m[0].availability_pct, 10.0);
  EXPECT_EQ(m[1].truth_epochs, 5);
  EXPECT_EQ(m[2].truth_epochs, 3);
  EXPECT_EQ(m[3].truth_epochs, 5);
  EXPECT_EQ(m[3].solved_epochs, 5);

  // 1 Hz: the grid is chosen on the whole track, then windows filter it. A
  // window [t0 + 1.1 s, t0 + 1.9 s] holds 4 Hz rows but no grid row.
  MetricsOptions hz;
  const SegmentSpec between{"between", {{kT0 + 1100 * kMs, kT0 + 1900 * kMs}}};
  EXPECT_EQ(evaluate(truth, est, {between}, hz).at(0).truth_epochs, 0);
  EXPECT_EQ(evaluate(truth, est, {between}, allEpochs()).at(0).truth_epochs, 3);
  EXPECT_EQ(evaluate(truth, est, {gap}, hz).at(0).truth_epochs, 2);
}

TEST(EvalMetrics, TruthWithinOneMillisecondOfASampleTakesIt) {
  // The first truth row 1 ms before the first sample (walk-0827: .749 truth,
  // .750 fixes) is scored against that sample, even with no neighbour.
  const TimeNs ts = kT0 + 750 * kMs;
  const std::vector<EstimatePoint> est{estAt(ts, Eigen::Vector3d(1, 2, 2))};
  const std::vector<TruthPoint> before{truthAt(ts - kMs, Eigen::Vector3d::Zero())};
  const std::vector<EpochError> e = epochErrors(before, est, allEpochs());
  ASSERT_TRUE(e.at(0).solved);
  EXPECT_NEAR(e[0].err_enu_m.norm(), 3.0, 1e-6);
  const std::vector<TruthPoint> far{truthAt(ts - 2 * kMs, Eigen::Vector3d::Zero())};
  EXPECT_FALSE(epochErrors(far, est, allEpochs()).at(0).solved);

  // The 1 ms test is made on float64 seconds: at 1.4e9 s, "...458.000" vs
  // "...458.001" differ by 0.99993 ms (snaps), "...458.001" vs "...458.002" by
  // 1.00017 ms (does not), as in the reference evaluator.
  MetricsOptions o;
  EXPECT_TRUE(snapsToSample(kT0, kT0 + kMs, o));
  EXPECT_FALSE(snapsToSample(kT0 + kMs, kT0 + 2 * kMs, o));
  EXPECT_TRUE(snapsToSample(kT0 + 2 * kMs, kT0 + 2 * kMs, o));
  o.snap_in_float_seconds = false;
  EXPECT_TRUE(snapsToSample(kT0 + kMs, kT0 + 2 * kMs, o));
  EXPECT_FALSE(snapsToSample(kT0 + kMs, kT0 + 2 * kMs + 1, o));
  o.snap_tol_s = 0.0;
  EXPECT_FALSE(snapsToSample(kT0, kT0 + 1, o));
  EXPECT_TRUE(snapsToSample(kT0 + 5, kT0 + 5, o));

  EXPECT_EQ(toFloatSeconds(1436038458749000000LL), 1436038458.749);
  EXPECT_EQ(toFloatSeconds(-1500000000LL), -1.5);
  EXPECT_EQ(toFloatSeconds(1), 1e-9);
}

TEST(EvalMetrics, UnsortedInputAndNonFiniteSamplesAreHandled) {
  const std::vector<TruthPoint> truth = truthTrack(5, kNsPerS);
  std::vector<EstimatePoint> est;
  for (int i = 4; i >= 0; --i) est.push_back(estAt(kT0 + i * kNsPerS, track(kT0 + i * kNsPerS) + Eigen::Vector3d(0, 1, 0)));
  EstimatePoint bad = est[2];  // t0 + 2 s
  bad.lat_deg = NAN;
  est[2] = bad;  // the sample at t0 + 2 s is unusable: that epoch interpolates 1 s .. 3 s
  std::vector<TruthPoint> shuffled{truth[3], truth[0], truth[4], truth[1], truth[2]};
  MetricsOptions o = allEpochs();
  o.max_gap_s = 2.0;  // bridges the 1 s .. 3 s gap left by the bad sample
  const std::vector<EpochError> e = epochErrors(shuffled, est, o);
  ASSERT_EQ(e.size(), 5u);
  for (std::size_t i = 0; i < e.size(); ++i) {
    EXPECT_EQ(e[i].t_ns, kT0 + static_cast<TimeNs>(i) * kNsPerS);
    ASSERT_TRUE(e[i].solved);
    EXPECT_NEAR(e[i].err_enu_m.y(), 1.0, 1e-6);
  }
  EXPECT_FALSE(epochErrors(shuffled, est, allEpochs()).at(2).solved);  // 2 s gap > 1.5 s
  EXPECT_TRUE(epochErrors({}, est, allEpochs()).empty());
}

TEST(EvalMetrics, ErrorsAreInTheFrameAtTheFirstTruthPoint) {
  // Truth 20 km east of the first truth point; an estimate 10 m north of it
  // in its own local ENU. In the frame at the first point that offset has an
  // up component of 10 m * sin(tilt) ~ 0 and east ~ 0: check against the
  // frame's own conversion.
  const Eigen::Vector3d far_east(20000.0, 0.0, 0.0);
  const std::vector<TruthPoint> truth{truthAt(kT0, Eigen::Vector3d::Zero()), truthAt(kT0 + kNsPerS, far_east)};
  const LocalFrame local(truth[1].lat_deg, truth[1].lon_deg, truth[1].h_m);
  EstimatePoint est;
  est.t_ns = kT0 + kNsPerS;
  local.toLlh(Eigen::Vector3d(0.0, 10.0, 0.0), &est.lat_deg, &est.lon_deg, &est.h_m);
  const std::vector<EpochError> e = epochErrors(truth, {est}, allEpochs());
  ASSERT_TRUE(e.at(1).solved);
  const Eigen::Vector3d expected =
      frame().toEnu(est.lat_deg, est.lon_deg, est.h_m) - frame().toEnu(truth[1].lat_deg, truth[1].lon_deg, truth[1].h_m);
  EXPECT_LT((e[1].err_enu_m - expected).norm(), 1e-9);
  EXPECT_NEAR(e[1].err_enu_m.norm(), 10.0, 1e-6);
  // The frames differ by the meridian convergence at 20 km (~0.12 deg): east != 0.
  EXPECT_GT(std::abs(e[1].err_enu_m.x()), 1e-3);
}

TEST(EvalMetrics, TableMatchesTheBaselinesLayout) {
  SegmentMetrics m;
  m.segment = "whole";
  m.truth_epochs = 549;
  m.solved_epochs = 234;
  m.availability_pct = 100.0 * 234 / 549;
  m.rmse_3d_m = 14.7449;
  m.rmse_h_m = 13.0;
  m.rmse_v_m = 6.951;
  m.median_3d_m = 5.94;
  m.p95_3d_m = 20.806;
  m.max_3d_m = 76.87;
  m.thresholds_m = {1, 2, 5, 10, 15, 20, 30, 50};
  m.availability_at_pct = {0.0, 0.5, 16.6, 37.7, 40.4, 40.4, 40.4, 41.2};
  EXPECT_EQ(formatMetricsCells(m),
            "549 | 42.6 | 14.74 | 13.00 | 6.95 | 5.94 | 20.81 | 76.87 | 0.0 / 0.5 / 16.6 / 37.7 / 40.4 / 40.4 / 40.4 / 41.2");
  SegmentMetrics none;
  none.segment = "coast";
  none.truth_epochs = 164;
  none.thresholds_m = {1, 2.5};
  none.availability_at_pct = {0.0, 0.0};
  EXPECT_EQ(formatMetricsCells(none), "164 | 0.0 | - | - | - | - | - | - | 0.0 / 0.0");
  EXPECT_EQ(formatMetricsHeaderCells(m.thresholds_m),
            "truth epochs | avail % | 3D RMSE m | H RMSE m | V RMSE m | median 3D m | p95 3D m | max 3D m | "
            "A(1/2/5/10/15/20/30/50 m) %");
  const std::string table = formatMetricsTable({m, none}, "GNSS-only");
  EXPECT_EQ(table.rfind("## GNSS-only\n\n| segment | truth epochs |", 0), 0u);
  EXPECT_NE(table.find("\n| whole | 549 | 42.6 | 14.74 |"), std::string::npos);
  EXPECT_NE(table.find("\n| coast | 164 | 0.0 | - |"), std::string::npos);
}

}  // namespace
}  // namespace rtfgo::eval

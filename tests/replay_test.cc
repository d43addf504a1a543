// rtfgo-replay's engine on the dataset the project ships (tests/data/drive-0708,
// real MEMS IMU, RTK fixes with the peer's 15 s simulated outages): accuracy
// bounds that fail if the estimator regresses, plus its error paths.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>

#include "tests/support/test_files.h"
#include "tools/replay/replay.h"

namespace rtfgo::replay {
namespace {

std::string shippedDataset() {
  return test::sourceDir() + "/tests/data/drive-0708";
}

const eval::SegmentMetrics* segment(const ReplayResult& r, const std::string& name) {
  for (const auto& m : r.metrics) {
    if (m.segment == name) return &m;
  }
  return nullptr;
}

ReplayConfig coastConfig() {
  ReplayConfig c;
  c.dataset_dir = shippedDataset();
  c.gnss_path = c.dataset_dir + "/gnss_coast.pos";
  c.max_propagation_s = 15.0;
  return c;
}

TEST(Replay, RealTimeBridgesTheOutages) {
  Result<ReplayResult> r = runReplay(coastConfig());
  ASSERT_TRUE(r.ok()) << r.status().toString();
  const auto* coast = segment(r.value(), "coast");
  const auto* whole = segment(r.value(), "whole");
  ASSERT_NE(coast, nullptr);
  ASSERT_NE(whole, nullptr);
  std::printf("real time: coast %.2f m (avail %.1f %%), whole %.2f m (avail %.1f %%)\n", coast->rmse_3d_m,
              coast->availability_pct, whole->rmse_3d_m, whole->availability_pct);
  // GNSS-only has no solution at all in the coast windows; peers (EKF, sliding
  // window) reach 3.1-3.2 m there. Bound with margin over today's ~1.9 m.
  EXPECT_GT(coast->availability_pct, 85.0);
  EXPECT_LT(coast->rmse_3d_m, 2.5);
  EXPECT_LT(whole->rmse_3d_m, 1.5);
  EXPECT_EQ(r.value().imu_samples, 54858u);
  EXPECT_EQ(r.value().gnss_fixes, 384u);
}

TEST(Replay, BatchSmoothsTheOutages) {
  ReplayConfig c = coastConfig();
  c.batch = true;
  Result<ReplayResult> r = runReplay(c);
  ASSERT_TRUE(r.ok()) << r.status().toString();
  const auto* coast = segment(r.value(), "coast");
  ASSERT_NE(coast, nullptr);
  std::printf("batch: coast %.2f m (avail %.1f %%)\n", coast->rmse_3d_m, coast->availability_pct);
  EXPECT_GT(coast->availability_pct, 85.0);
  EXPECT_LT(coast->rmse_3d_m, 0.6);
  // Batch outputs are node states (GNSS epochs and 1 s outage nodes), final ones.
  for (const Estimate& e : r.value().outputs) ASSERT_EQ(e.kind, EstimateKind::kFinal);
}

// --antenna-point puts the antenna at another of dataset.json's points (the shipped
// car's truth point is its antenna: the same lever arm either way; "imu": none).
TEST(Replay, AntennaPointOverridesTheLeverArm) {
  ReplayConfig c = coastConfig();
  c.antenna_point = "imu";
  c.lag_s = 1.0;
  Result<ReplayResult> imu = runReplay(c);
  ASSERT_TRUE(imu.ok()) << imu.status().toString();
  EXPECT_TRUE(imu.value().options.l_b_ant_m.isZero());
  c.antenna_point = "truth_point";
  Result<ReplayResult> truth = runReplay(c);
  ASSERT_TRUE(truth.ok()) << truth.status().toString();
  EXPECT_EQ(truth.value().options.l_b_ant_m, truth.value().options.l_b_out_m);
  EXPECT_FALSE(truth.value().options.l_b_ant_m.isZero());
}

TEST(Replay, ErrorsAreReportedNotThrown) {
  ReplayConfig c = coastConfig();
  c.dataset_dir = "/nonexistent/dataset";
  EXPECT_FALSE(runReplay(c).ok());
  c = coastConfig();
  c.gnss_path = "/nonexistent/gnss.pos";
  EXPECT_FALSE(runReplay(c).ok());
  c = coastConfig();
  c.noise_set = "no_such_noise_set";
  Result<ReplayResult> r = runReplay(c);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("no_such_noise_set"), std::string::npos);
  c = coastConfig();
  c.output_point = "nowhere";
  EXPECT_FALSE(runReplay(c).ok());
  c = coastConfig();
  c.antenna_point = "nowhere";
  r = runReplay(c);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("--antenna-point"), std::string::npos);
  // An empty GNSS file: a clear error, no crash.
  const std::string empty = ::testing::TempDir() + "/empty.pos";
  std::ofstream(empty).close();
  c = coastConfig();
  c.gnss_path = empty;
  EXPECT_FALSE(runReplay(c).ok());
}

}  // namespace
}  // namespace rtfgo::replay

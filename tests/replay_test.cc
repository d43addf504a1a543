// rtfgo-replay's engine on the dataset the project ships (tests/data/drive-0708,
// real MEMS IMU, RTK fixes with the peer's 15 s simulated outages): accuracy
// bounds that fail if the estimator regresses, plus its error paths.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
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

// --antenna-point puts the antenna at another of dataset.json's points. The shipped
// car's truth point is its antenna, so the run uses a copy whose truth point is moved.
TEST(Replay, AntennaPointOverridesTheLeverArm) {
  namespace fs = std::filesystem;
  const fs::path src = shippedDataset();
  const fs::path dir = fs::path(::testing::TempDir()) / "rtfgo_antenna_point";
  fs::create_directories(dir);
  for (const char* f : {"imu.csv", "truth.csv", "gnss_coast.pos"}) {
    fs::copy_file(src / f, dir / f, fs::copy_options::overwrite_existing);
  }
  nlohmann::json j = nlohmann::json::parse(std::ifstream(src / "dataset.json"));
  j["lever_arms_imu_frame_m"]["truth_point"] = {0.1, -0.2, 0.5};
  std::ofstream(dir / "dataset.json") << j.dump();
  ReplayConfig c = coastConfig();
  c.dataset_dir = dir.string();
  c.gnss_path = (dir / "gnss_coast.pos").string();
  c.lag_s = 1.0;
  const Eigen::Vector3d truth_point(0.1, -0.2, 0.5);
  Result<ReplayResult> listed = runReplay(c);
  ASSERT_TRUE(listed.ok()) << listed.status().toString();
  EXPECT_NEAR((listed.value().options.l_b_ant_m - Eigen::Vector3d(-0.0047, 0.0498, 0.0)).norm(), 0.0, 1e-12);
  c.antenna_point = "truth_point";
  Result<ReplayResult> truth = runReplay(c);
  ASSERT_TRUE(truth.ok()) << truth.status().toString();
  EXPECT_NEAR((truth.value().options.l_b_ant_m - truth_point).norm(), 0.0, 1e-12);
  EXPECT_NEAR((truth.value().options.l_b_out_m - truth_point).norm(), 0.0, 1e-12);
  c.antenna_point = "imu";
  Result<ReplayResult> imu = runReplay(c);
  ASSERT_TRUE(imu.ok()) << imu.status().toString();
  EXPECT_TRUE(imu.value().options.l_b_ant_m.isZero());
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

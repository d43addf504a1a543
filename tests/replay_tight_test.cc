// The tightly coupled path on real data (issue 17's targets, the default config):
// UrbanNav-HK-Medium-Urban-1's u-blox raw observations with the day's broadcast
// navigation (../shared/data; skipped without it), real time (τ = 0, 4 s cap):
//   M8T raw: each loop <= 25 m 3D RMSE with A(10) >= 40 % and >= 95 % availability;
//   F9P raw (GPS + BeiDou): each loop at or below the receiver's own NMEA solution
//   (7.33 / 4.93 m);
// and on both the covariance covers the error (NEES above χ²(3, 0.99) in <= 5 %).
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "tests/support/test_files.h"
#include "tools/replay/replay.h"

namespace rtfgo {
namespace {

struct LoopBar {
  const char* loop;
  double max_rmse_m;
  double min_a10_pct;
};

void checkTight(const std::string& receiver_obs, const std::vector<LoopBar>& bars, double min_availability_pct) {
  const std::string u = test::sharedDataDir() + "/urbannav-hk-mu1";
  if (!std::filesystem::exists(u + "/rinex/" + receiver_obs)) GTEST_SKIP() << "shared data not found at " << u;
  replay::ReplayConfig c;
  c.dataset_dir = u;
  c.config_path = test::sourceDir() + "/config/estimator.json";
  c.rinex_obs_path = u + "/rinex/" + receiver_obs;
  c.rinex_nav_paths = {u + "/rinex/hksc137c.21n", u + "/rinex/hksc137c.21f"};
  c.tau = 0;
  Result<replay::ReplayResult> r = replay::runReplay(c);
  ASSERT_TRUE(r.ok()) << r.status().toString();
  for (const LoopBar& bar : bars) {
    bool found = false;
    for (const eval::SegmentMetrics& m : r.value().metrics) {
      if (m.segment != bar.loop) continue;
      found = true;
      const double a10 = m.availability_at_pct[3];  // thresholds 1/2/5/10/...
      std::printf("%s %s: 3D RMSE %.2f m, A(10) %.1f %%, availability %.1f %%, misleading %.1f %%\n",
                  receiver_obs.c_str(), bar.loop, m.rmse_3d_m, a10, m.availability_pct, m.misleading_pct);
      ASSERT_EQ(m.thresholds_m[3], 10.0);
      EXPECT_LE(m.rmse_3d_m, bar.max_rmse_m) << bar.loop;
      EXPECT_GE(a10, bar.min_a10_pct) << bar.loop;
      EXPECT_GE(m.availability_pct, min_availability_pct) << bar.loop;
      EXPECT_LE(m.misleading_pct, 5.0) << bar.loop;
    }
    EXPECT_TRUE(found) << bar.loop;
  }
}

TEST(ReplayTight, UrbanNavM8tRawRealTime) {
  checkTight("UrbanNav-HK-Medium-Urban-1.ublox.m8t.GC.obs", {{"loop1", 25.0, 40.0}, {"loop2", 25.0, 40.0}}, 95.0);
}

// The F9P file ends 130 s before the truth (657 epochs): loop 2's availability is
// bounded by the data (67.6 %), so it is not held to 95 %.
TEST(ReplayTight, UrbanNavF9pRawRealTimeBeatsTheReceiver) {
  checkTight("UrbanNav-HK-Medium-Urban-1.ublox.f9p.obs", {{"loop1", 7.33, 0.0}, {"loop2", 4.93, 0.0}}, 60.0);
}

}  // namespace
}  // namespace rtfgo

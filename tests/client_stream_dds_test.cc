// rtfgo-stream over DDS (StreamConfig::url "dds://DOMAIN", rtfgo::Client's DDS
// transport) against an in-process server with its DDS adapter, inside a
// private network namespace (skipped when unshare(CLONE_NEWNET) is not
// permitted): the shipped coast dataset gives rtfgo-replay --tau 2's smoothed
// table and the real-time table within the tolerances of
// tests/client_stream_test.cc.
#include <gtest/gtest.h>
#include <net/if.h>
#include <sched.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>

#include "tests/support/test_files.h"
#include "tests/support/netns.h"
#include "server/dds_adapter.h"
#include "server/test_http_server.h"
#include "tools/replay/replay.h"
#include "tools/stream/stream.h"

namespace rtfgo {
namespace {

using test::sourceDir;

// A Service with HTTP (port 0) and DDS adapters on `domain`.
struct DdsServer : server::testing::LoopbackDdsServer {
  explicit DdsServer(int domain) : server::testing::LoopbackDdsServer(server::testing::ddsTestConfig(domain)) {}
};

TEST(ClientStreamDds, CoastDatasetOverDdsScoresLikeReplay) {
  REQUIRE_NETNS();
  const std::string dir = sourceDir() + "/tests/data/drive-0708";
  if (access((dir + "/imu.csv").c_str(), R_OK) != 0) GTEST_SKIP() << "no dataset at " << dir;
  // config/estimator.json without the wall-time cap on solves (deterministic under load).
  const std::string cfg = ::testing::TempDir() + "/client_stream_dds_estimator.json";
  {
    std::ifstream in(sourceDir() + "/config/estimator.json");
    nlohmann::json j = nlohmann::json::parse(in);
    j["max_solve_time_s"] = 10.0;
    std::ofstream(cfg) << j.dump(2);
  }
  const int domain = 40 + static_cast<int>(getpid() % 100);
  DdsServer server(domain);
  ASSERT_NE(server.dds, nullptr);

  stream::StreamConfig c;
  c.url = "dds://" + std::to_string(domain);
  c.dataset_dir = dir;
  c.gnss_path = dir + "/gnss_coast.pos";
  c.config_path = cfg;
  c.max_propagation_s = 15.0;
  c.vehicle_id = "drive-0708-dds";
  c.client.dds_reply_timeout_s = 2.0;
  Result<stream::StreamResult> r = stream::runStream(c);
  ASSERT_TRUE(r.ok()) << r.status().toString();
  EXPECT_EQ(r->imu_sent, 54858u);
  EXPECT_EQ(r->imu_accepted, r->imu_sent);
  EXPECT_EQ(r->gnss_accepted, r->gnss_sent);
  EXPECT_EQ(r->rejected, 0u);
  EXPECT_FALSE(server.http.svc.estimate(c.vehicle_id, std::nullopt).ok());  // deleted over DDS

  replay::ReplayConfig rc;
  rc.dataset_dir = dir;
  rc.gnss_path = c.gnss_path;
  rc.config_path = cfg;
  rc.max_propagation_s = 15.0;
  rc.tau = 2;
  Result<replay::ReplayResult> sm = replay::runReplay(rc);
  rc.tau = 0;
  Result<replay::ReplayResult> rt = replay::runReplay(rc);
  ASSERT_TRUE(sm.ok() && rt.ok());
  ASSERT_EQ(r->smoothed_metrics.size(), sm->metrics.size());
  ASSERT_EQ(r->realtime_metrics.size(), rt->metrics.size());
  for (std::size_t k = 0; k < sm->metrics.size(); ++k) {
    EXPECT_EQ(r->smoothed_metrics[k].solved_epochs, sm->metrics[k].solved_epochs) << sm->metrics[k].segment;
    // 1e-5 m as over HTTP (tests/client_stream_test.cc).
    EXPECT_NEAR(r->smoothed_metrics[k].rmse_3d_m, sm->metrics[k].rmse_3d_m, 1e-5) << sm->metrics[k].segment;
    EXPECT_NEAR(r->realtime_metrics[k].rmse_3d_m, rt->metrics[k].rmse_3d_m, 0.15) << rt->metrics[k].segment;
    EXPECT_NEAR(r->realtime_metrics[k].availability_pct, rt->metrics[k].availability_pct, 1.0) << rt->metrics[k].segment;
  }
}

}  // namespace
}  // namespace rtfgo

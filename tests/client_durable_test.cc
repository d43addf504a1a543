// Durability end to end with the real components: the rtfgo-server executable
// (started here on loopback with a temporary data dir, the real SQLite store),
// the rtfgo-stream engine and rtfgo::Client over HTTP, the bundled dataset
// tests/data/drive-0708. A client stopped mid-stream resumes its session; the
// server is SIGKILLed mid-stream and restarted on the same data dir within
// 3 s while the client retries; the smoothed and real-time trajectories equal
// an uninterrupted run's (<= 1e-6 m) and no acknowledged sample is lost.
// After a SIGTERM restart the deleted session's trajectory is still served.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "rtfgo/client.h"
#include "tests/support/server_process.h"
#include "tests/support/test_files.h"
#include "tools/stream/stream.h"

namespace rtfgo {
namespace {

using test::ServerProcess;
using test::sourceDir;

// The server of these tests: the SQLite store in data_dir ("none": no store).
std::vector<std::string> serverFlags(const std::string& data_dir) {
  return {"--data-dir", data_dir, "--log-level", "warn", "--workers", "2", "--http-threads", "8"};
}

std::string writeConfig(const std::string& dir) {
  const std::string path = dir + "/estimator.json";
  std::ifstream in(sourceDir() + "/config/estimator.json");
  nlohmann::json j = nlohmann::json::parse(in);
  j["max_solve_time_s"] = 10.0;  // no wall-time cap: the replay is deterministic
  std::ofstream(path) << j.dump(2);
  return path;
}

stream::StreamConfig streamConfig(const std::string& url, const std::string& tmp) {
  const std::string data = sourceDir() + "/tests/data/drive-0708";
  stream::StreamConfig c;
  c.url = url;
  c.dataset_dir = data;
  c.gnss_path = data + "/gnss_coast.pos";
  c.config_path = writeConfig(tmp);
  c.max_propagation_s = 15.0;
  c.vehicle_id = "durable";
  c.client.backoff_initial_s = 0.02;
  c.client.backoff_max_s = 0.2;  // reconnect soon after the restart
  c.client.retry_for_s = 30.0;
  return c;
}

double maxDistanceM(const std::vector<Estimate>& a, const std::vector<Estimate>& b) {
  double worst = 0.0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
    if (a[i].t_ns != b[i].t_ns) return 1e9;
    worst = std::max(worst, (a[i].p_w_b - b[i].p_w_b).norm());
  }
  return worst;
}

struct TempTree {
  std::string path;
  TempTree() {
    std::string tmpl = ::testing::TempDir() + "/rtfgo_durable_XXXXXX";
    path = mkdtemp(tmpl.data()) != nullptr ? tmpl : "";
  }
  ~TempTree() {
    std::error_code ec;
    if (!path.empty()) std::filesystem::remove_all(path, ec);
  }
};

TEST(ClientDurable, ResumeKillNineAndSigtermLoseNothing) {
  if (access((sourceDir() + "/tests/data/drive-0708/imu.csv").c_str(), R_OK) != 0) GTEST_SKIP() << "no dataset";
  if (access((test::binaryDir() + "/rtfgo-server").c_str(), X_OK) != 0) GTEST_SKIP() << "rtfgo-server not built";
  TempTree tmp;
  ASSERT_FALSE(tmp.path.empty());
  const auto t0 = std::chrono::steady_clock::now();

  // The uninterrupted run (memory only).
  Result<stream::StreamResult> ref = Status(StatusCode::kInternal, "not run");
  {
    ServerProcess plain(serverFlags("none"), 0);
    ASSERT_GT(plain.port(), 0);
    ref = stream::runStream(streamConfig(plain.url(), tmp.path));
    ASSERT_TRUE(ref.ok()) << ref.status().toString();
  }
  ASSERT_GT(ref->smoothed.size(), 100u);

  const std::string data_dir = tmp.path + "/data";
  auto server = std::make_unique<ServerProcess>(serverFlags(data_dir), 0);
  const int port = server->port();
  ASSERT_GT(port, 0);

  // 1. A client streams a third of the batches and stops (its own restart).
  stream::StreamConfig first = streamConfig(server->url(), tmp.path);
  first.stop_after_batches = ref->batches / 3;
  Result<stream::StreamResult> part = stream::runStream(first);
  ASSERT_TRUE(part.ok()) << part.status().toString();
  ASSERT_TRUE(part->stopped_early);

  // 2. A new client resumes it; halfway through what is left the server is
  // SIGKILLed (the client's requests in flight fail) and restarted on the
  // same port and data dir; the client rides it out by retrying.
  stream::StreamConfig second = streamConfig(server->url(), tmp.path);
  second.resume = true;
  second.delete_session = false;
  const std::size_t kill_at = ref->batches / 3;  // batches of the resumed stream
  std::atomic<bool> kill_now{false}, streamed{false};
  Result<stream::StreamResult> rest = Status(StatusCode::kInternal, "not run");
  std::thread streamer([&] {
    rest = stream::runStream(second, [&](const stream::StreamProgress& p) {
      if (p.batches == kill_at) kill_now = true;
    });
    streamed = true;
  });
  while (!kill_now && !streamed) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
    if (std::chrono::steady_clock::now() - t0 > std::chrono::seconds(50)) break;
  }
  const auto killed = std::chrono::steady_clock::now();
  const int kill_status = server->stop(SIGKILL);
  server = std::make_unique<ServerProcess>(serverFlags(data_dir), port);
  const double restart_s = std::chrono::duration<double>(server->launched() - killed).count();
  streamer.join();
  EXPECT_TRUE(WIFSIGNALED(kill_status) && WTERMSIG(kill_status) == SIGKILL);
  ASSERT_EQ(server->port(), port);
  EXPECT_LT(restart_s, 3.0);
  RecordProperty("restart_launch_s", std::to_string(restart_s));
  RecordProperty("restart_serving_s", std::to_string(server->startupS()));  // replay of the stored batches included
  ASSERT_TRUE(rest.ok()) << rest.status().toString();
  EXPECT_EQ(rest->resumed_after_seq, part->batches);
  EXPECT_GT(rest->retries, 0u) << "the restart was not noticed by the client";

  // Nothing acknowledged lost, nothing applied twice: the same samples in,
  // the same trajectories out.
  EXPECT_EQ(part->imu_accepted + rest->imu_accepted, ref->imu_accepted);
  EXPECT_EQ(part->gnss_accepted + rest->gnss_accepted, ref->gnss_accepted);
  EXPECT_EQ(part->batches + rest->batches, ref->batches);
  ASSERT_EQ(rest->smoothed.size(), ref->smoothed.size());
  EXPECT_LE(maxDistanceM(rest->smoothed, ref->smoothed), 1e-6);
  ASSERT_EQ(rest->realtime.size(), ref->realtime.size());
  EXPECT_LE(maxDistanceM(rest->realtime, ref->realtime), 1e-6);

  // 3. The session deleted, the server stopped by SIGTERM and started again:
  // the finished session's trajectory is still served.
  ClientOptions co;
  co.retry_for_s = 10.0;
  {
    Client c(server->url(), co);
    ASSERT_TRUE(c.deleteSession("durable").ok());
  }
  const int term_status = server->stop(SIGTERM);
  EXPECT_TRUE(WIFEXITED(term_status) && WEXITSTATUS(term_status) == 0);
  server = std::make_unique<ServerProcess>(serverFlags(data_dir), 0);
  ASSERT_GT(server->port(), 0);
  Client c(server->url(), co);
  Result<std::vector<Estimate>> sm = c.trajectory("durable", TrajectoryKind::kSmoothed);
  ASSERT_TRUE(sm.ok()) << sm.status().toString();
  ASSERT_EQ(sm->size(), ref->smoothed.size());
  EXPECT_LE(maxDistanceM(sm.value(), ref->smoothed), 1e-6);
  EXPECT_EQ(c.resumeSession("durable").status().code(), StatusCode::kNotFound);  // deleted: no session to resume
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 60.0);
}

}  // namespace
}  // namespace rtfgo

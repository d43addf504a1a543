// Durability end to end on the PostgreSQL store: the rtfgo-server executable
// with `--store postgresql:///...` on a private cluster started by the test
// (tests/support/pg_cluster.h, Unix socket only), the rtfgo-stream engine and
// rtfgo::Client over HTTP on loopback, the bundled dataset tests/data/drive-0708.
//  * KillNine...: the server is SIGKILLed mid-stream and restarted on the same
//    database while the client retries: the session resumes with the same last
//    seq, every sample is accepted once, the trajectories equal an
//    uninterrupted run's (<= 1e-6 m).
//  * DatabaseRestart...: PostgreSQL is stopped (fast shutdown) at batch 60 of
//    400 under a running server and started again 1.5 s later: session
//    creation and ingest answer 503 with Retry-After while it is down, the
//    same server process serves again once it is back (no restart, no
//    operator), every sample sent is accepted, and the database holds every
//    acknowledged batch exactly once (seqs 1..400).
// Missing PostgreSQL binaries skip these tests.
// Eigen before httplib: <resolv.h> (through httplib) defines _res, a name
// Eigen's headers use.
#include <Eigen/Core>
// clang-format off
#include <httplib.h>
// clang-format on

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "rtfgo/client.h"
#include "tests/support/pg_cluster.h"
#include "tests/support/server_process.h"
#include "tests/support/test_files.h"
#include "tools/stream/stream.h"

namespace rtfgo {
namespace {

using test::ServerProcess;
using test::sourceDir;

std::string writeConfig(const std::string& dir) {
  std::string path = dir + "/estimator.json";
  std::ifstream in(sourceDir() + "/config/estimator.json");
  nlohmann::json j = nlohmann::json::parse(in);
  j["max_solve_time_s"] = 10.0;  // no wall-time cap: the replay is deterministic
  std::ofstream(path) << j.dump(2);
  return path;
}

stream::StreamConfig streamConfig(const std::string& url, const std::string& tmp, const std::string& vehicle) {
  const std::string data = sourceDir() + "/tests/data/drive-0708";
  stream::StreamConfig c;
  c.url = url;
  c.dataset_dir = data;
  c.gnss_path = data + "/gnss_coast.pos";
  c.config_path = writeConfig(tmp);
  c.max_propagation_s = 15.0;
  c.vehicle_id = vehicle;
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

std::vector<std::string> flags(const std::string& store) {
  std::vector<std::string> f = {"--log-level", "warn", "--workers", "2", "--http-threads", "8", "--data-dir", "none"};
  if (!store.empty()) f.insert(f.end(), {"--store", store});
  return f;
}

double secondsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

struct TempDir {
  std::string path;
  TempDir() {
    std::string tmpl = ::testing::TempDir() + "/rtfgo_durable_pg_XXXXXX";
    path = mkdtemp(tmpl.data()) != nullptr ? tmpl : "";
  }
  ~TempDir() {
    if (!path.empty()) (void)std::system(("rm -rf '" + path + "'").c_str());
  }
};

bool haveDataset() { return access((sourceDir() + "/tests/data/drive-0708/imu.csv").c_str(), R_OK) == 0; }

TEST(ClientDurablePostgres, KillNineAndRestartOnTheSameDatabaseLosesNothing) {
  if (!haveDataset()) GTEST_SKIP() << "no dataset tests/data/drive-0708";
  ASSERT_EQ(access((test::binaryDir() + "/rtfgo-server").c_str(), X_OK), 0) << "rtfgo-server not built";
  test::PgCluster pg;
  RTFGO_REQUIRE_PG(pg);
  ASSERT_TRUE(pg.createDatabase("durable"));
  const std::string store = pg.uri("durable");
  const auto t0 = std::chrono::steady_clock::now();
  TempDir tmp;
  ASSERT_FALSE(tmp.path.empty());
  const std::string log = tmp.path + "/server.log";

  // The uninterrupted run (memory only).
  Result<stream::StreamResult> ref = Status(StatusCode::kInternal, "not run");
  {
    ServerProcess plain(flags(""), 0, log);
    ASSERT_GT(plain.port(), 0);
    ref = stream::runStream(streamConfig(plain.url(), tmp.path, "durable-pg"));
    ASSERT_TRUE(ref.ok()) << ref.status().toString();
  }
  ASSERT_GT(ref->smoothed.size(), 100u);
  RecordProperty("reference_run_s", std::to_string(secondsSince(t0)));

  auto server = std::make_unique<ServerProcess>(flags(store), 0, log);
  const int port = server->port();
  ASSERT_GT(port, 0) << "rtfgo-server --store " << store << " did not start";

  // A client streams a third of the batches and stops.
  stream::StreamConfig first = streamConfig(server->url(), tmp.path, "durable-pg");
  first.stop_after_batches = ref->batches / 3;
  Result<stream::StreamResult> part = stream::runStream(first);
  ASSERT_TRUE(part.ok()) << part.status().toString();
  ASSERT_TRUE(part->stopped_early);

  // A new client resumes it; midway the server is SIGKILLed and restarted on
  // the same port and database; the client rides it out by retrying.
  stream::StreamConfig second = streamConfig(server->url(), tmp.path, "durable-pg");
  second.resume = true;
  second.delete_session = false;
  const std::size_t kill_at = ref->batches / 3;
  std::atomic<bool> kill_now{false}, streamed{false};
  Result<stream::StreamResult> rest = Status(StatusCode::kInternal, "not run");
  std::thread streamer([&] {
    rest = stream::runStream(second, [&](const stream::StreamProgress& p) {
      if (p.batches == kill_at) kill_now = true;
    });
    streamed = true;
  });
  while (!kill_now && !streamed && secondsSince(t0) < 60.0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  EXPECT_TRUE(kill_now) << "the stream ended before the kill point";
  const int kill_status = server->stop(SIGKILL);
  server = std::make_unique<ServerProcess>(flags(store), port, log);
  streamer.join();
  EXPECT_TRUE(WIFSIGNALED(kill_status) && WTERMSIG(kill_status) == SIGKILL);
  ASSERT_EQ(server->port(), port);
  RecordProperty("restart_serving_s", std::to_string(server->startupS()));
  ASSERT_TRUE(rest.ok()) << rest.status().toString();
  EXPECT_EQ(rest->resumed_after_seq, part->batches);
  EXPECT_GT(rest->retries, 0u) << "the restart was not noticed by the client";

  // Every sample accepted once, the same trajectories as without the kill.
  EXPECT_EQ(part->imu_accepted + rest->imu_accepted, ref->imu_accepted);
  EXPECT_EQ(part->gnss_accepted + rest->gnss_accepted, ref->gnss_accepted);
  EXPECT_EQ(part->batches + rest->batches, ref->batches);
  ASSERT_EQ(rest->smoothed.size(), ref->smoothed.size());
  EXPECT_LE(maxDistanceM(rest->smoothed, ref->smoothed), 1e-6);
  ASSERT_EQ(rest->realtime.size(), ref->realtime.size());
  EXPECT_LE(maxDistanceM(rest->realtime, ref->realtime), 1e-6);
  // The database holds each batch once.
  EXPECT_EQ(pg.psql("SELECT count(*) || ',' || count(DISTINCT seq) || ',' || max(seq) FROM batches", "durable"),
            std::to_string(ref->batches) + "," + std::to_string(ref->batches) + "," + std::to_string(ref->batches));

  // Once more with the stream finished: kill -9, restart, the same last seq.
  ClientOptions co;
  co.retry_for_s = 10.0;
  server->stop(SIGKILL);
  server = std::make_unique<ServerProcess>(flags(store), 0, log);
  ASSERT_GT(server->port(), 0);
  Client c(server->url(), co);
  Result<std::uint64_t> again = c.resumeSession("durable-pg");
  ASSERT_TRUE(again.ok()) << again.status().toString();
  EXPECT_EQ(again.value(), ref->batches);
  server.reset();
  RecordProperty("total_s", std::to_string(secondsSince(t0)));
  EXPECT_LT(secondsSince(t0), 120.0);
}

TEST(ClientDurablePostgres, DatabaseRestartMidStreamGives503ThenResumesByItself) {
  if (!haveDataset()) GTEST_SKIP() << "no dataset tests/data/drive-0708";
  ASSERT_EQ(access((test::binaryDir() + "/rtfgo-server").c_str(), X_OK), 0) << "rtfgo-server not built";
  test::PgCluster pg;
  RTFGO_REQUIRE_PG(pg);
  ASSERT_TRUE(pg.createDatabase("restart"));
  const auto t0 = std::chrono::steady_clock::now();
  TempDir tmp;
  ASSERT_FALSE(tmp.path.empty());
  ServerProcess server(flags(pg.uri("restart")), 0, tmp.path + "/server.log");
  ASSERT_GT(server.port(), 0) << "rtfgo-server did not start";

  // The database is stopped (fast shutdown: its connections are closed) from
  // the stream's progress callback, so the next batch finds it down.
  constexpr std::size_t kStopAt = 60;
  std::atomic<bool> down{false}, streamed{false};
  stream::StreamConfig config = streamConfig(server.url(), tmp.path, "pg-restart");
  config.stop_after_batches = 400;  // the outage and well after it; the rest adds time, not coverage
  Result<stream::StreamResult> result = Status(StatusCode::kInternal, "not run");
  std::thread streamer([&] {
    result = stream::runStream(config, [&](const stream::StreamProgress& p) {
      if (p.batches == kStopAt) {
        pg.stop(SIGINT);
        down = true;
      }
    });
    streamed = true;
  });
  while (!down && !streamed && secondsSince(t0) < 60.0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  ASSERT_TRUE(down) << "the stream ended before batch " << kStopAt;

  // While it is down: a new session is refused with 503 + Retry-After, and so
  // is every ingest (the streamer's retries; nothing acknowledged meanwhile).
  httplib::Client http("127.0.0.1", server.port());
  http.set_read_timeout(10, 0);
  const auto down_at = std::chrono::steady_clock::now();
  int refused = 0;
  while (secondsSince(down_at) < 1.5) {
    httplib::Result r = http.Post("/v1/sessions", R"({"vehicle_id": "probe"})", "application/json");
    ASSERT_TRUE(r) << "no answer from the server with the database down";
    EXPECT_EQ(r->status, 503) << r->body;
    EXPECT_EQ(r->get_header_value("Retry-After"), "1");
    EXPECT_NE(r->body.find("session store"), std::string::npos) << r->body;
    ++refused;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_FALSE(streamed) << "the stream finished with the database down";
  ASSERT_TRUE(pg.start()) << pg.error();
  const auto up_at = std::chrono::steady_clock::now();

  // Back: the same server process (never restarted) takes the stream to its end.
  streamer.join();
  ASSERT_TRUE(result.ok()) << result.status().toString();
  EXPECT_TRUE(server.running());
  RecordProperty("refused_while_down", std::to_string(refused));
  RecordProperty("resumed_after_up_s", std::to_string(secondsSince(up_at)));
  EXPECT_GT(result->retries, 0u) << "the client saw no outage";
  EXPECT_EQ(result->duplicates, 0u);
  EXPECT_EQ(result->batches, config.stop_after_batches);
  EXPECT_EQ(result->imu_accepted, result->imu_sent);
  httplib::Result created = http.Post("/v1/sessions", R"({"vehicle_id": "probe"})", "application/json");
  ASSERT_TRUE(created);
  EXPECT_EQ(created->status, 201) << created->body;

  // Every acknowledged batch is in the database, each once: seqs 1..N.
  EXPECT_EQ(pg.psql("SELECT count(*) || ',' || count(DISTINCT b.seq) || ',' || min(b.seq) || ',' || max(b.seq) "
                    "FROM batches b JOIN sessions s ON s.key = b.session_key WHERE s.vehicle_id = 'pg-restart'",
                    "restart"),
            "" + std::to_string(result->batches) + "," + std::to_string(result->batches) + ",1," +
                std::to_string(result->batches));
  RecordProperty("total_s", std::to_string(secondsSince(t0)));
  EXPECT_LT(secondsSince(t0), 60.0);
}

}  // namespace
}  // namespace rtfgo

// A sharded cluster, every component real and on loopback: a private
// PostgreSQL (tests/support/pg_cluster.h), three rtfgo-server processes on it
// (one owner id each) and nginx in front with the shipped
// deploy/nginx/rtfgo.conf (tests/support/nginx_front.h). Simulated vehicles
// (the load tester's workload, RTFGO_CLUSTER_VEHICLES, default 60) stream
// through nginx in real time; one shard is killed with SIGKILL mid-stream.
// Checked: every vehicle continues (its session claimed from the database by
// the shard nginx moves it to), every batch is acknowledged, and the
// database holds each vehicle's batches 1..k once each, k the batches its
// client saw acknowledged (or one more). The killed shard is then restarted
// under its owner id and gets vehicles back (handed over by the shards that
// held them). The takeover time (kill -> a killed shard's vehicle's first
// acknowledgement elsewhere) is reported, not asserted tightly. Bounded: the
// stream lasts RTFGO_CLUSTER_SECONDS (default 16 s) and the clients give up
// 40 s after it. Missing PostgreSQL or nginx binaries skip it.
#include <Eigen/Core>
// clang-format off
#include <httplib.h>
// clang-format on

#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <mutex>
#include <queue>
#include <string>
#include <thread>
#include <vector>

#include "server/json_codec.h"
#include "server/service_types.h"
#include "tests/support/nginx_front.h"
#include "tests/support/pg_cluster.h"
#include "tests/support/server_process.h"
#include "tests/support/test_files.h"
#include "tools/load/drivers.h"
#include "tools/load/workload.h"

namespace rtfgo {
namespace {

using Clock = std::chrono::steady_clock;

int envInt(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v != nullptr && std::atoi(v) > 0 ? std::atoi(v) : fallback;
}

double seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

// Per vehicle, as the clients saw it.
struct VehicleRun {
  std::size_t next = 0;  // next batch to send (0-based); batches go in order
  std::vector<bool> acked;
  Clock::time_point first_ack_after_kill{};
  double longest_gap_s = 0.0;  // between consecutive acknowledgements
  Clock::time_point last_ack{};
  std::size_t retries = 0;
};

TEST(Cluster, AShardKilledMidStreamLosesNothingAndItsVehiclesContinueElsewhere) {
  ASSERT_EQ(access((test::binaryDir() + "/rtfgo-server").c_str(), X_OK), 0) << "rtfgo-server not built";
  test::PgCluster pg;
  RTFGO_REQUIRE_PG(pg);
  ASSERT_TRUE(pg.createDatabase("cluster"));
  const int vehicles = envInt("RTFGO_CLUSTER_VEHICLES", 60);
  const int stream_s = envInt("RTFGO_CLUSTER_SECONDS", 16);
  const double kill_at_s = stream_s / 3.0;
  const int shards = 3;

  std::string tmpl = ::testing::TempDir() + "/rtfgo_cluster_XXXXXX";
  ASSERT_NE(mkdtemp(tmpl.data()), nullptr);
  const std::string log = tmpl + "/servers.log";
  std::vector<std::unique_ptr<test::ServerProcess>> shard;
  std::vector<int> ports;
  auto shard_flags = [&](int i) {
    return std::vector<std::string>{"--log-level",     "warn",
                                    "--workers",       "2",
                                    "--data-dir",      "none",
                                    "--store",         pg.uri("cluster"),
                                    "--store-owner",   "s" + std::to_string(i),
                                    "--store-lease-s", "2"};
  };
  for (int i = 0; i < shards; ++i) {
    shard.push_back(std::make_unique<test::ServerProcess>(shard_flags(i), 0, log));
    ASSERT_GT(shard.back()->port(), 0) << "shard " << i << " did not start";
    ports.push_back(shard.back()->port());
  }
  test::NginxFront nginx(test::sourceDir() + "/deploy/nginx/rtfgo.conf", ports);
  if (nginx.missing()) GTEST_SKIP() << nginx.error();
  ASSERT_TRUE(nginx.ok()) << nginx.error();

  load::LoadConfig lc;
  lc.sessions = vehicles;
  lc.duration_s = stream_s;
  lc.vehicle_prefix = "cl";
  Result<load::Workload> made = load::makeWorkload(lc);
  ASSERT_TRUE(made.ok()) << made.status().toString();
  const load::Workload& w = made.value();
  const std::size_t batches = w.batches_per_vehicle;
  ASSERT_TRUE(load::createSessionsHttp(lc, w, "127.0.0.1", nginx.port()).ok());
  // Spread: consistent hashing put vehicles on every shard.
  const std::string owners = pg.psql(
      "SELECT string_agg(owner || '=' || n, ',' ORDER BY owner) FROM "
      "(SELECT owner, count(*) AS n FROM sessions GROUP BY owner) o",
      "cluster");
  std::printf("sessions per shard at start: %s\n", owners.c_str());
  const std::string on_s1 = pg.psql("SELECT count(*) FROM sessions WHERE owner = 's1'", "cluster");
  ASSERT_GT(std::atoi(on_s1.c_str()), 0) << owners;
  std::vector<bool> was_on_killed(static_cast<std::size_t>(vehicles), false);
  {
    const std::string ids = pg.psql("SELECT string_agg(vehicle_id, ',') FROM sessions WHERE owner = 's1'", "cluster");
    for (int v = 0; v < vehicles; ++v) {
      const std::string id = w.vehicles[static_cast<std::size_t>(v)].id;
      was_on_killed[static_cast<std::size_t>(v)] = ("," + ids + ",").find("," + id + ",") != std::string::npos;
    }
  }

  // Clients: each thread sends its vehicles' batches at their scheduled
  // times through nginx, one vehicle's in order; a batch not acknowledged
  // (no answer, 503 while its session changes shard) is sent again 100 ms
  // later, unchanged (the same seq).
  std::vector<VehicleRun> runs(static_cast<std::size_t>(vehicles));
  for (VehicleRun& r : runs) r.acked.assign(batches, false);
  std::atomic<bool> killed{false};
  Clock::time_point kill_time{};
  std::mutex mu;  // guards runs' timing fields read after the run; each run is one thread's
  const Clock::time_point start = Clock::now();
  const Clock::time_point give_up = start + std::chrono::seconds(stream_s + 40);
  const int threads = std::min(vehicles, std::max(12, vehicles / 10));
  auto client = [&](int t) {
    httplib::Client http("127.0.0.1", nginx.port());
    http.set_keep_alive(true);
    http.set_tcp_nodelay(true);  // else each request waits out a delayed ACK (header and body are two writes)
    http.set_read_timeout(10, 0);
    struct Due {
      Clock::time_point at;
      int v;
      bool operator>(const Due& o) const { return at > o.at; }
    };
    std::priority_queue<Due, std::vector<Due>, std::greater<Due>> due;
    for (int v = t; v < vehicles; v += threads) {
      due.push({start + std::chrono::nanoseconds(w.dueNs(static_cast<std::size_t>(v), 0)), v});
    }
    server::IngestBatch b;
    while (!due.empty() && Clock::now() < give_up) {
      const Due d = due.top();
      due.pop();
      std::this_thread::sleep_until(d.at);
      VehicleRun& run = runs[static_cast<std::size_t>(d.v)];
      w.batch(static_cast<std::size_t>(d.v), run.next, &b.imu, &b.gnss);
      b.seq = run.next + 1;
      const std::string body = server::json_codec::batchJson(b, server::json_codec::BatchShape::kMixed);
      httplib::Result res = http.Post("/v1/sessions/" + w.vehicles[static_cast<std::size_t>(d.v)].id + "/measurements",
                                      body, "application/json");
      const Clock::time_point now = Clock::now();
      if (!res || res->status != 200) {
        ++run.retries;
        due.push({now + std::chrono::milliseconds(100), d.v});
        continue;
      }
      std::lock_guard<std::mutex> lock(mu);
      run.acked[run.next] = true;
      if (run.last_ack != Clock::time_point{})
        run.longest_gap_s = std::max(run.longest_gap_s, seconds(run.last_ack, now));
      run.last_ack = now;
      if (killed && run.first_ack_after_kill == Clock::time_point{}) run.first_ack_after_kill = now;
      if (++run.next < batches) {
        const Clock::time_point next =
            start + std::chrono::nanoseconds(w.dueNs(static_cast<std::size_t>(d.v), run.next));
        due.push({std::max(next, now), d.v});
      }
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(threads));
  for (int t = 0; t < threads; ++t) pool.emplace_back(client, t);
  std::this_thread::sleep_until(start + std::chrono::milliseconds(static_cast<int>(kill_at_s * 1000)));
  {
    std::lock_guard<std::mutex> lock(mu);
    kill_time = Clock::now();
    killed = true;
  }
  shard[1]->stop(SIGKILL);
  // Restarted (as by systemd) on its port under its owner id 3 s later,
  // once the others have taken its vehicles over: nginx sends them back when
  // its fail_timeout (5 s) has passed, and the shards holding them hand
  // them over.
  std::this_thread::sleep_until(start + std::chrono::milliseconds(static_cast<int>(kill_at_s * 1000) + 3000));
  shard[1] = std::make_unique<test::ServerProcess>(shard_flags(1), ports[1], log);
  EXPECT_GT(shard[1]->port(), 0) << "shard s1 did not restart on its port";
  for (std::thread& t : pool) t.join();
  const double wall_s = seconds(start, Clock::now());

  // Every batch of every vehicle acknowledged; the killed shard's vehicles
  // continued on the others.
  std::size_t acked = 0, retries = 0;
  std::vector<double> takeover_s;
  double worst_gap_s = 0.0;
  for (int v = 0; v < vehicles; ++v) {
    const VehicleRun& r = runs[static_cast<std::size_t>(v)];
    acked += static_cast<std::size_t>(std::count(r.acked.begin(), r.acked.end(), true));
    retries += r.retries;
    worst_gap_s = std::max(worst_gap_s, r.longest_gap_s);
    if (was_on_killed[static_cast<std::size_t>(v)] && r.first_ack_after_kill != Clock::time_point{}) {
      takeover_s.push_back(seconds(kill_time, r.first_ack_after_kill));
    }
  }
  EXPECT_EQ(acked, batches * static_cast<std::size_t>(vehicles));
  std::sort(takeover_s.begin(), takeover_s.end());
  ASSERT_EQ(takeover_s.size(), static_cast<std::size_t>(std::atoi(on_s1.c_str())));
  const double median_s = takeover_s[takeover_s.size() / 2], max_s = takeover_s.back();
  std::printf(
      "cluster: %d vehicles x %zu batches through nginx, 3 shards, shard s1 (%s vehicles) killed at %.1f s; "
      "wall %.1f s; acked %zu; retries %zu; takeover (kill -> first ack elsewhere) median %.2f s, max %.2f s; "
      "longest gap between acks of any vehicle %.2f s\n",
      vehicles, batches, on_s1.c_str(), kill_at_s, wall_s, acked, retries, median_s, max_s, worst_gap_s);
  RecordProperty("takeover_max_s", std::to_string(max_s));
  RecordProperty("takeover_median_s", std::to_string(median_s));
  EXPECT_LT(max_s, 30.0) << "takeover far beyond the 2 s lease";
  // Back on the restarted s1: vehicles handed over to it by the others.
  const std::string back_on_s1 = pg.psql("SELECT count(*) FROM sessions WHERE owner = 's1'", "cluster");
  std::printf("after s1's restart: %s sessions owned by s1 again (of %s before the kill)\n", back_on_s1.c_str(),
              on_s1.c_str());
  EXPECT_GT(std::atoi(back_on_s1.c_str()), 0) << "no vehicle came back to the restarted shard";

  // The database: one session per vehicle, holding its batches 1..N once each.
  EXPECT_EQ(pg.psql("SELECT count(*) FROM sessions", "cluster"), std::to_string(vehicles));
  EXPECT_EQ(pg.psql("SELECT count(*) FROM (SELECT session_key, seq FROM batches GROUP BY session_key, seq "
                    "HAVING count(*) > 1) d",
                    "cluster"),
            "0")
      << "a batch stored twice";
  EXPECT_EQ(
      pg.psql("SELECT count(*) FROM (SELECT s.key FROM sessions s LEFT JOIN batches b ON b.session_key = s.key "
              "GROUP BY s.key HAVING count(b.seq) <> " +
                  std::to_string(batches) + " OR min(b.seq) <> 1 OR max(b.seq) <> " + std::to_string(batches) + ") bad",
              "cluster"),
      "0")
      << "a vehicle whose stored seqs are not exactly 1.." << batches;
  // Per vehicle, against what its client saw: batches go in order, so the
  // database holds 1..k without a hole, k the batches acknowledged (or one
  // more: stored, its acknowledgement lost with the killed shard) - nothing
  // acknowledged is missing, nothing is stored twice.
  {
    const std::string rows = pg.psql(
        "SELECT string_agg(s.vehicle_id || ':' || n || ':' || lo || ':' || hi, ',') FROM sessions s JOIN "
        "(SELECT session_key, count(*) AS n, min(seq) AS lo, max(seq) AS hi FROM batches GROUP BY session_key) b "
        "ON b.session_key = s.key",
        "cluster");
    std::map<std::string, std::size_t> acked_of;
    for (int v = 0; v < vehicles; ++v) {
      const VehicleRun& r = runs[static_cast<std::size_t>(v)];
      acked_of[w.vehicles[static_cast<std::size_t>(v)].id] =
          static_cast<std::size_t>(std::count(r.acked.begin(), r.acked.end(), true));
    }
    std::size_t checked = 0;
    std::size_t pos = 0;
    while (pos < rows.size()) {
      std::size_t end = rows.find(',', pos);
      if (end == std::string::npos) end = rows.size();
      const std::string row = rows.substr(pos, end - pos);
      pos = end + 1;
      char id[64] = {0};
      unsigned long long n = 0, lo = 0, hi = 0;
      ASSERT_EQ(std::sscanf(row.c_str(), "%63[^:]:%llu:%llu:%llu", id, &n, &lo, &hi), 4) << row;
      ASSERT_EQ(acked_of.count(id), 1u) << row;
      const std::size_t acked_here = acked_of[id];
      EXPECT_EQ(lo, 1u) << row;
      EXPECT_EQ(n, hi) << row << ": a hole or a batch stored twice";
      EXPECT_TRUE(hi == acked_here || hi == acked_here + 1) << row << ": acknowledged " << acked_here;
      ++checked;
    }
    EXPECT_EQ(checked, static_cast<std::size_t>(vehicles));
  }
  // And the shard now serving each vehicle says so (through nginx).
  httplib::Client http("127.0.0.1", nginx.port());
  for (int v = 0; v < vehicles; v += std::max(1, vehicles / 10)) {
    // 503 while a handover to the restarted shard is under way: retried.
    httplib::Result r = http.Get("/v1/sessions/" + w.vehicles[static_cast<std::size_t>(v)].id);
    for (int i = 0; i < 50 && r && r->status == 503; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      r = http.Get("/v1/sessions/" + w.vehicles[static_cast<std::size_t>(v)].id);
    }
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 200) << r->body;
    EXPECT_NE(r->body.find("\"last_seq\":" + std::to_string(batches)), std::string::npos) << r->body;
  }
  (void)std::system(("rm -rf '" + tmpl + "'").c_str());
}

}  // namespace
}  // namespace rtfgo

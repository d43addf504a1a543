// Session ownership across servers that share one PostgreSQL database
// (server/postgres_store.h, Ownership), with the real rtfgo-server executable:
// a private cluster started by the test (Unix socket only), HTTP on loopback.
// - Two servers own one session each; a server asked for the other's session
//   answers 503 naming its owner. The owner paused (SIGSTOP) past its lease,
//   the other claims the session from the database and continues it; when the
//   paused one runs again its writes to that session are refused and none
//   reaches the database. Asked for it again, it has the live owner hand it
//   over and continues it (a vehicle routed back to a shard).
// - A server whose lease was taken over by a new process under its owner id
//   reports not ready (/readyz 503 with the reason) and refuses writes.
// Missing PostgreSQL binaries skip these tests.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

// clang-format off
#include <httplib.h>
// clang-format on

#include <chrono>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include "tests/support/pg_cluster.h"
#include "tests/support/server_process.h"

namespace rtfgo {
namespace {

using test::ServerProcess;

std::vector<std::string> flags(const std::string& store, const std::string& owner) {
  return {"--log-level", "warn", "--workers",     "1",   "--data-dir",      "none",
          "--store",     store,  "--store-owner", owner, "--store-lease-s", "1"};
}

httplib::Result create(int port, const std::string& vehicle) {
  httplib::Client http("127.0.0.1", port);
  http.set_read_timeout(10, 0);
  return http.Post("/v1/sessions", R"({"vehicle_id": ")" + vehicle + R"("})", "application/json");
}

// One IMU sample at 1e18 ns + 10 ms * seq: a batch that is stored and applied.
httplib::Result imu(int port, const std::string& vehicle, int seq) {
  httplib::Client http("127.0.0.1", port);
  http.set_read_timeout(10, 0);
  const std::string t = std::to_string(1000000000000000000LL + 10000000LL * seq);
  return http.Post("/v1/sessions/" + vehicle + "/imu",
                   R"({"seq": )" + std::to_string(seq) + R"(, "samples": [{"t_ns": )" + t +
                       R"(, "f_b": [0, 0, 9.81], "w_b": [0, 0, 0]}]})",
                   "application/json");
}

std::string tempDir() {
  std::string tmpl = ::testing::TempDir() + "/rtfgo_lease_XXXXXX";
  return mkdtemp(tmpl.data()) != nullptr ? tmpl : std::string();
}

TEST(PostgresLease, ServersShareTheDatabaseAndAPausedOwnersSessionIsClaimedAndFenced) {
  ASSERT_EQ(access((test::binaryDir() + "/rtfgo-server").c_str(), X_OK), 0) << "rtfgo-server not built";
  test::PgCluster pg;
  RTFGO_REQUIRE_PG(pg);
  ASSERT_TRUE(pg.createDatabase("lease"));
  const std::string store = pg.uri("lease");
  const std::string dir = tempDir();
  ASSERT_FALSE(dir.empty());
  const std::string log = dir + "/server.log";
  const auto t0 = std::chrono::steady_clock::now();

  ServerProcess a(flags(store, "a"), 0, log);
  ServerProcess b(flags(store, "b"), 0, log);
  ASSERT_GT(a.port(), 0) << "server a did not start";
  ASSERT_GT(b.port(), 0) << "server b did not start beside a";
  httplib::Result r = create(a.port(), "v1");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 201) << r->body;
  r = create(b.port(), "v2");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 201) << r->body;
  for (int seq = 1; seq <= 3; ++seq) {
    r = imu(a.port(), "v1", seq);
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 200) << r->body;
  }

  // Each owns its session: the other answers 503 naming the owner, and a
  // create of the other's vehicle is refused too (no second open session).
  r = imu(b.port(), "v1", 4);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 503) << r->body;
  EXPECT_EQ(r->get_header_value("Retry-After"), "1");
  EXPECT_NE(r->body.find("owned by server 'a'"), std::string::npos) << r->body;
  r = create(a.port(), "v2");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 503) << r->body;
  EXPECT_EQ(pg.psql("SELECT string_agg(vehicle_id || ':' || owner, ',' ORDER BY key) FROM sessions", "lease"),
            "v1:a,v2:b");

  // a paused (as by a long GC pause, a VM freeze, a partition): once its
  // lease has expired, b claims v1 from the database and continues it.
  ASSERT_EQ(::kill(a.pid(), SIGSTOP), 0);
  const auto paused = std::chrono::steady_clock::now();
  bool claimed = false;
  while (!claimed && std::chrono::steady_clock::now() - paused < std::chrono::seconds(15)) {
    r = imu(b.port(), "v1", 4);
    claimed = r && r->status == 200;
    if (!claimed) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_TRUE(claimed) << (r ? r->body : std::string("no answer"));
  const double takeover_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - paused).count();
  RecordProperty("takeover_s", std::to_string(takeover_s));
  std::printf("takeover of a paused owner's session: %.2f s (lease 1 s)\n", takeover_s);
  httplib::Client hb("127.0.0.1", b.port());
  httplib::Result v1 = hb.Get("/v1/sessions/v1");
  ASSERT_TRUE(v1);
  EXPECT_EQ(v1->status, 200) << v1->body;
  EXPECT_NE(v1->body.find("\"last_seq\":4"), std::string::npos) << v1->body;  // a's 3 batches replayed, then b's

  // a runs again and still holds v1 in memory: its write is refused by the
  // owner row, and none reaches the database.
  ASSERT_EQ(::kill(a.pid(), SIGCONT), 0);
  r = imu(a.port(), "v1", 5);
  ASSERT_TRUE(r) << "no answer from a";
  EXPECT_EQ(r->status, 503) << r->body;
  EXPECT_EQ(r->get_header_value("Retry-After"), "1");
  EXPECT_NE(r->body.find("owned by another server"), std::string::npos) << r->body;
  // a dropped it: asked again, it names b as the owner and asks b for it
  // (v1 is routed to a now, as to a shard back after a crash); b hands it
  // over within about a second and a's retry claims it, with b's batch.
  r = imu(a.port(), "v1", 5);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 503) << r->body;
  EXPECT_NE(r->body.find("owned by server 'b'"), std::string::npos) << r->body;
  const auto asked = std::chrono::steady_clock::now();
  bool back = false;
  while (!back && std::chrono::steady_clock::now() - asked < std::chrono::seconds(10)) {
    r = imu(a.port(), "v1", 5);
    back = r && r->status == 200;
    if (!back) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_TRUE(back) << (r ? r->body : std::string("no answer"));
  std::printf("handover of a live owner's session on request: %.2f s\n",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - asked).count());
  EXPECT_EQ(pg.psql("SELECT string_agg(seq::text, ',' ORDER BY id) FROM batches b JOIN sessions s "
                    "ON s.key = b.session_key WHERE s.vehicle_id = 'v1'",
                    "lease"),
            "1,2,3,4,5");
  EXPECT_EQ(pg.psql("SELECT owner FROM sessions WHERE vehicle_id = 'v1'", "lease"), "a");
  // b, asked for v2 (still its own), is unaffected.
  r = imu(b.port(), "v2", 1);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200) << r->body;
  (void)std::system(("rm -rf '" + dir + "'").c_str());
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 40.0);
}

TEST(PostgresLease, AServerWhoseLeaseIsTakenOverReportsNotReadyAndRefusesWrites) {
  ASSERT_EQ(access((test::binaryDir() + "/rtfgo-server").c_str(), X_OK), 0) << "rtfgo-server not built";
  test::PgCluster pg;
  RTFGO_REQUIRE_PG(pg);
  ASSERT_TRUE(pg.createDatabase("ready"));
  const std::string store = pg.uri("ready");
  const std::string dir = tempDir();
  ASSERT_FALSE(dir.empty());
  const std::string log = dir + "/server.log";

  ServerProcess old_a(flags(store, "a"), 0, log);
  ASSERT_GT(old_a.port(), 0);
  httplib::Client h("127.0.0.1", old_a.port());
  httplib::Result ready = h.Get("/readyz");
  ASSERT_TRUE(ready);
  EXPECT_EQ(ready->status, 200) << ready->body;
  httplib::Result r = create(old_a.port(), "v1");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 201) << r->body;

  // Paused, and a new process under the same owner id (a restart by a
  // supervisor that took the old one for dead) takes the lease over at once.
  ASSERT_EQ(::kill(old_a.pid(), SIGSTOP), 0);
  ServerProcess new_a(flags(store, "a"), 0, log);
  ASSERT_GT(new_a.port(), 0);
  ASSERT_EQ(::kill(old_a.pid(), SIGCONT), 0);

  // The old one learns it at its next renewal (a third of the 1 s lease) and
  // from then on is not ready, with the reason, and writes nothing.
  bool lost = false;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!lost && std::chrono::steady_clock::now() < until) {
    ready = h.Get("/readyz");
    lost = ready && ready->status == 503 && ready->body.find("lease lost") != std::string::npos;
    if (!lost) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_TRUE(lost) << (ready ? ready->body : std::string("no answer"));
  EXPECT_NE(ready->body.find("\"status\":\"not_ready\""), std::string::npos) << ready->body;
  EXPECT_EQ(ready->get_header_value("Retry-After"), "1");
  r = imu(old_a.port(), "v1", 1);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 503) << r->body;
  EXPECT_EQ(r->get_header_value("Retry-After"), "1");
  EXPECT_NE(r->body.find("lease lost"), std::string::npos) << r->body;
  r = create(old_a.port(), "v2");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 503) << r->body;

  // The new process is ready, claims v1 (its old token's owner is gone) and continues it.
  httplib::Client hn("127.0.0.1", new_a.port());
  ready = hn.Get("/readyz");
  ASSERT_TRUE(ready);
  EXPECT_EQ(ready->status, 200) << ready->body;
  r = imu(new_a.port(), "v1", 1);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200) << r->body;
  EXPECT_EQ(pg.psql("SELECT count(*) FROM batches", "ready"), "1");
  EXPECT_EQ(pg.psql("SELECT string_agg(vehicle_id, ',') FROM sessions", "ready"), "v1");
  (void)std::system(("rm -rf '" + dir + "'").c_str());
}

}  // namespace
}  // namespace rtfgo

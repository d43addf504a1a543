// Session ownership as a fenced lease in PostgreSQL (server/postgres_store.h,
// Ownership), with the real rtfgo-server executable: two servers on one
// database (a private cluster started by the test, Unix socket only, HTTP on
// loopback). While the first holds the lease the second cannot start; the
// first is paused (SIGSTOP) past its lease, the second takes over, and when
// the first runs again its writes are refused (503 with Retry-After) and none
// reaches the database. Missing PostgreSQL binaries skip this test.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

// clang-format off
#include <httplib.h>
// clang-format on

#include <chrono>
#include <cstdlib>
#include <string>
#include <vector>

#include "tests/support/pg_cluster.h"
#include "tests/support/server_process.h"

namespace rtfgo {
namespace {

using test::ServerProcess;

std::vector<std::string> flags(const std::string& store, const std::string& owner, const std::string& wait_s) {
  return {"--log-level",   "warn", "--workers",       "1", "--data-dir",           "none", "--store", store,
          "--store-owner", owner,  "--store-lease-s", "1", "--store-lease-wait-s", wait_s};
}

httplib::Result create(int port, const std::string& vehicle) {
  httplib::Client http("127.0.0.1", port);
  http.set_read_timeout(10, 0);
  return http.Post("/v1/sessions", R"({"vehicle_id": ")" + vehicle + R"("})", "application/json");
}

TEST(PostgresLease, APausedOwnerIsTakenOverAfterItsLeaseAndThenRefused) {
  ASSERT_EQ(access((test::binaryDir() + "/rtfgo-server").c_str(), X_OK), 0) << "rtfgo-server not built";
  test::PgCluster pg;
  RTFGO_REQUIRE_PG(pg);
  ASSERT_TRUE(pg.createDatabase("lease"));
  const std::string store = pg.uri("lease");
  std::string tmpl = ::testing::TempDir() + "/rtfgo_lease_XXXXXX";
  ASSERT_NE(mkdtemp(tmpl.data()), nullptr);
  const std::string log = tmpl + "/server.log";
  const auto t0 = std::chrono::steady_clock::now();

  ServerProcess a(flags(store, "a", "0"), 0, log);
  ASSERT_GT(a.port(), 0) << "server a did not start";
  httplib::Result r = create(a.port(), "v1");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 201) << r->body;

  // a renews its lease: b, another owner, is refused at start.
  {
    ServerProcess refused(flags(store, "b", "0"), 0, log);
    EXPECT_EQ(refused.port(), 0) << "b started while a held the lease";
    const int status = refused.stop(SIGKILL);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 1) << status;
  }

  // a paused (as by a long GC pause, a VM freeze, a partition): its lease
  // expires and b, waiting for it, takes over.
  ASSERT_EQ(::kill(a.pid(), SIGSTOP), 0);
  const auto paused = std::chrono::steady_clock::now();
  ServerProcess b(flags(store, "b", "10"), 0, log);
  ASSERT_GT(b.port(), 0) << "b did not take over";
  const double takeover_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - paused).count();
  RecordProperty("takeover_s", std::to_string(takeover_s));
  EXPECT_LT(takeover_s, 5.0);
  EXPECT_EQ(pg.psql("SELECT owner || ',' || token FROM leases", "lease"), "b,2");
  httplib::Client hb("127.0.0.1", b.port());
  httplib::Result v1 = hb.Get("/v1/sessions/v1");  // recovered from the database
  ASSERT_TRUE(v1);
  EXPECT_EQ(v1->status, 200) << v1->body;
  r = create(b.port(), "v2");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 201) << r->body;

  // a runs again and still believes it owns the sessions: its writes are
  // refused by the token, and none reaches the database.
  ASSERT_EQ(::kill(a.pid(), SIGCONT), 0);
  r = create(a.port(), "v3");
  ASSERT_TRUE(r) << "no answer from a";
  EXPECT_EQ(r->status, 503) << r->body;
  EXPECT_EQ(r->get_header_value("Retry-After"), "1");
  EXPECT_NE(r->body.find("lease lost"), std::string::npos) << r->body;
  r = create(b.port(), "v4");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 201) << r->body;
  EXPECT_EQ(pg.psql("SELECT string_agg(vehicle_id, ',' ORDER BY key) FROM sessions", "lease"), "v1,v2,v4");
  (void)std::system(("rm -rf '" + tmpl + "'").c_str());
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 30.0);
}

}  // namespace
}  // namespace rtfgo

// The PostgreSQL session store (server/postgres_store.h) against a real
// PostgreSQL server: a private cluster per test process, started by the test
// on a Unix socket in a temp dir (tests/support/pg_cluster.h), never a mock.
//  * the store contract, run on both backends (SQLite too, so the two agree):
//    create / append / end / erase / load / prune, group commit;
//  * migrations: re-open idempotent, a newer schema refused by name;
//  * ownership: servers share the database, each session owned by one; a
//    session is claimed by another server once its owner's lease is gone
//    (taken over under the same owner id, or released), the superseded
//    store's writes refused by the fencing tokens;
//  * the database stopped mid-run (fast shutdown and crash): appends fail
//    with a Status, the service answers 503 with Retry-After, and after the
//    restart the same store object writes again with nothing acknowledged lost.
// Missing PostgreSQL binaries skip these tests (CI installs them).
#include <Eigen/Core>
// clang-format off
#include <httplib.h>
// clang-format on

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <limits>
#include <memory>
#include <set>
#include <string>
#include <thread>

#include "rtfgo/io/config_json.h"
#include "server/http_server.h"
#include "server/postgres_store.h"
#include "server/service.h"
#include "server/sqlite_store.h"
#include "server/test_support.h"
#include "tests/support/pg_cluster.h"

namespace rtfgo::server {
namespace {

// One cluster per test process (ctest runs every test in its own process).
test::PgCluster& cluster() {
  static test::PgCluster c;
  return c;
}

// A fresh database named after the running test.
std::string freshDatabase() {
  const ::testing::TestInfo* t = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = std::string("t_") + t->test_suite_name() + "_" + t->name();
  for (char& c : name) c = std::isalnum(static_cast<unsigned char>(c)) ? static_cast<char>(std::tolower(c)) : '_';
  name = name.substr(0, 60);
  EXPECT_TRUE(cluster().createDatabase(name)) << "CREATE DATABASE " << name;
  return name;
}

PostgresStoreOptions pgOptions(const std::string& db) {
  PostgresStoreOptions o;
  o.conninfo = cluster().conninfo(db);
  o.pool_size = 3;
  o.connect_timeout_s = 5.0;
  return o;
}

#define REQUIRE_CLUSTER() RTFGO_REQUIRE_PG(cluster())

// --- the store contract, both backends ---

class StoreContract : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    if (GetParam() == "postgres") {
      REQUIRE_CLUSTER();
      db_ = freshDatabase();
    } else {
      std::string tmpl = ::testing::TempDir() + "/rtfgo_contract_XXXXXX";
      ASSERT_NE(mkdtemp(tmpl.data()), nullptr);
      dir_ = tmpl;
    }
  }
  void TearDown() override {
    if (!dir_.empty()) (void)std::system(("rm -rf '" + dir_ + "'").c_str());
  }
  // A new store object on the same database / data dir (a restart).
  std::unique_ptr<SessionStore> open() {
    if (GetParam() == "postgres") {
      Result<std::unique_ptr<PostgresStore>> s = PostgresStore::open(pgOptions(db_));
      EXPECT_TRUE(s.ok()) << s.status().toString();
      return s.ok() ? std::move(s.value()) : nullptr;
    }
    // kFull: each commit waits for its fsync, long enough for concurrent
    // appends to queue behind it (without one a commit is so short that
    // group commit rarely shows).
    Result<std::unique_ptr<SqliteStore>> s = SqliteStore::open(dir_, {SqliteStoreOptions::Sync::kFull, 2.0});
    EXPECT_TRUE(s.ok()) << s.status().toString();
    return s.ok() ? std::move(s.value()) : nullptr;
  }
  std::string db_, dir_;
};

TEST_P(StoreContract, AppendLoadEndPruneErase) {
  {
    std::unique_ptr<SessionStore> st = open();
    ASSERT_TRUE(st);
    Result<std::int64_t> a = st->createSession("car-a", R"({"x":1})", 100);
    Result<std::int64_t> b = st->createSession("car-b", R"({"x":2})", 200);
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_GT(a.value(), 0);
    const std::uint64_t big = std::numeric_limits<std::uint64_t>::max();
    ASSERT_TRUE(st->appendBatch(a.value(), {1, 11, "one"}).ok());
    ASSERT_TRUE(st->appendBatch(b.value(), {1, 12, std::string("b\0b", 3)}).ok());
    ASSERT_TRUE(st->appendBatch(a.value(), {big, -13, "max"}).ok());
    ASSERT_TRUE(st->appendBatch(a.value(), {2, 14, "two"}).ok());  // arrival order, not seq order
    ASSERT_TRUE(st->markEnded(a.value(), 1000).ok());
    // The same vehicle again once its session ended (a shared store refuses a
    // second open one: tests of PostgresStore ownership below).
    Result<std::int64_t> c = st->createSession("car-a", R"({"x":3})", 300);
    ASSERT_TRUE(c.ok()) << c.status().toString();
    EXPECT_NE(a.value(), c.value());
    ASSERT_TRUE(st->appendBatch(c.value(), {1, 15, std::string(100000, '\xff')}).ok());
    ASSERT_TRUE(st->markEnded(b.value(), 5000).ok());
    EXPECT_EQ(st->counters().batches_written, 5u);
    EXPECT_EQ(st->counters().bytes_written, 3u + 3u + 3u + 3u + 100000u);
  }
  std::unique_ptr<SessionStore> st = open();  // reopened: everything is there
  ASSERT_TRUE(st);
  Result<std::vector<StoredSession>> all = st->loadAll();
  ASSERT_TRUE(all.ok()) << all.status().toString();
  ASSERT_EQ(all->size(), 3u);
  const StoredSession& a = all.value()[0];
  EXPECT_EQ(a.vehicle_id, "car-a");
  EXPECT_EQ(a.spec_json, R"({"x":1})");
  EXPECT_EQ(a.created_utc_ns, 100);
  ASSERT_TRUE(a.ended_utc_ns.has_value());
  EXPECT_EQ(*a.ended_utc_ns, 1000);
  // loadAll gives an ended session without its batches; loadSession has them.
  EXPECT_TRUE(a.batches.empty());
  EXPECT_TRUE(all.value()[1].batches.empty());
  Result<StoredSession> a_full = st->loadSession(a.key);
  ASSERT_TRUE(a_full.ok()) << a_full.status().toString();
  EXPECT_EQ(a_full->vehicle_id, "car-a");
  EXPECT_EQ(a_full->spec_json, R"({"x":1})");
  EXPECT_EQ(a_full->created_utc_ns, 100);
  ASSERT_TRUE(a_full->ended_utc_ns.has_value());
  EXPECT_EQ(*a_full->ended_utc_ns, 1000);
  ASSERT_EQ(a_full->batches.size(), 3u);
  EXPECT_EQ(a_full->batches[0].payload, "one");
  EXPECT_EQ(a_full->batches[0].receive_utc_ns, 11);
  EXPECT_EQ(a_full->batches[1].seq, std::numeric_limits<std::uint64_t>::max());
  EXPECT_EQ(a_full->batches[1].receive_utc_ns, -13);
  EXPECT_EQ(a_full->batches[2].seq, 2u);
  Result<StoredSession> b_full = st->loadSession(all.value()[1].key);
  ASSERT_TRUE(b_full.ok()) << b_full.status().toString();
  EXPECT_EQ(b_full->batches.at(0).payload, std::string("b\0b", 3));
  EXPECT_EQ(all.value()[2].batches.at(0).payload, std::string(100000, '\xff'));  // open: loaded with it
  EXPECT_FALSE(all.value()[2].ended_utc_ns.has_value());

  Result<std::size_t> pruned = st->pruneEndedBefore(2000);  // car-a (ended 1000) only
  ASSERT_TRUE(pruned.ok());
  EXPECT_EQ(pruned.value(), 1u);
  const std::int64_t a_key = a.key;
  // A shared store's reopened server (a new lease token) writes an open
  // session only once it has claimed it.
  if (st->shared()) {
    EXPECT_FALSE(st->eraseSession(all.value()[2].key).ok());
    ASSERT_TRUE(st->claimOpenSession("car-a").ok());
  }
  ASSERT_TRUE(st->eraseSession(all.value()[2].key).ok());
  all = st->loadAll();
  ASSERT_TRUE(all.ok());
  ASSERT_EQ(all->size(), 1u);
  EXPECT_EQ(all.value()[0].vehicle_id, "car-b");
  EXPECT_TRUE(all.value()[0].batches.empty());  // ended
  EXPECT_EQ(st->loadSession(all.value()[0].key).value().batches.size(), 1u);
  EXPECT_EQ(st->loadSession(a_key).status().code(), StatusCode::kNotFound);  // pruned
  EXPECT_EQ(st->pruneEndedBefore(0).value(), 0u);
}

TEST_P(StoreContract, ConcurrentAppendsAreAllStoredInFewerCommits) {
  std::unique_ptr<SessionStore> st = open();
  ASSERT_TRUE(st);
  constexpr int kThreads = 8, kPerThread = 50;
  std::vector<std::int64_t> keys;
  keys.reserve(kThreads);
  for (int t = 0; t < kThreads; ++t) keys.push_back(st->createSession("v" + std::to_string(t), "{}", t).value());
  const std::uint64_t commits_before = st->counters().commits;
  std::vector<std::thread> threads;
  threads.reserve(kThreads);
  std::atomic<int> failures{0};
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 1; i <= kPerThread; ++i) {
        if (!st->appendBatch(keys[static_cast<std::size_t>(t)], {static_cast<std::uint64_t>(i), i, "x"}).ok()) {
          ++failures;
        }
      }
    });
  }
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_EQ(st->counters().batches_written, static_cast<std::uint64_t>(kThreads * kPerThread));
  // Waiting writers share a transaction with the one committing.
  EXPECT_LT(st->counters().commits - commits_before, static_cast<std::uint64_t>(kThreads * kPerThread));
  Result<std::vector<StoredSession>> all = st->loadAll();
  ASSERT_TRUE(all.ok());
  ASSERT_EQ(all->size(), static_cast<std::size_t>(kThreads));
  for (const StoredSession& ss : all.value()) {
    ASSERT_EQ(ss.batches.size(), static_cast<std::size_t>(kPerThread));
    for (int i = 0; i < kPerThread; ++i) EXPECT_EQ(ss.batches[static_cast<std::size_t>(i)].seq, i + 1u);
  }
}

INSTANTIATE_TEST_SUITE_P(Backends, StoreContract, ::testing::Values("sqlite", "postgres"),
                         [](const ::testing::TestParamInfo<std::string>& p) { return p.param; });

// --- PostgreSQL specifics ---

TEST(PostgresStore, OptionsAndConninfoErrorsAreClear) {
  PostgresStoreOptions o;
  EXPECT_FALSE(o.validate().ok());  // no conninfo
  o.conninfo = "postgres://localhost/x";
  EXPECT_TRUE(o.validate().ok());
  o.pool_size = 0;
  EXPECT_FALSE(o.validate().ok());
  o.pool_size = 4;
  o.connect_timeout_s = 0.1;
  EXPECT_FALSE(o.validate().ok());
  EXPECT_TRUE(isPostgresUri("postgres://h/db"));
  EXPECT_TRUE(isPostgresUri("postgresql:///db?host=/tmp"));
  EXPECT_FALSE(isPostgresUri("rtfgo-data"));
  PostgresStoreOptions bad;
  bad.conninfo = "host=/nonexistent/dir port=1 dbname=nope user=nobody password=s3cret";
  bad.connect_timeout_s = 2.0;
  Result<std::unique_ptr<PostgresStore>> s = PostgresStore::open(bad);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("host=/nonexistent/dir"), std::string::npos) << s.status().message();
  EXPECT_NE(s.status().message().find("cannot connect"), std::string::npos) << s.status().message();
  EXPECT_EQ(s.status().message().find("s3cret"), std::string::npos) << "the password is not logged";
  bad.conninfo = "this is not = a conninfo '";
  EXPECT_EQ(PostgresStore::open(bad).status().code(), StatusCode::kInvalidArgument);
}

TEST(PostgresStore, MigrationsAreIdempotentAndANewerSchemaIsRefused) {
  REQUIRE_CLUSTER();
  const std::string db = freshDatabase();
  std::int64_t key = 0;
  {
    Result<std::unique_ptr<PostgresStore>> s = PostgresStore::open(pgOptions(db));
    ASSERT_TRUE(s.ok()) << s.status().toString();
    key = s.value()->createSession("v", "{}", 1).value();
    ASSERT_TRUE(s.value()->appendBatch(key, {1, 2, "p"}).ok());
  }
  // Re-opened twice, also by two stores at once: nothing applied again, nothing lost.
  Result<std::unique_ptr<PostgresStore>> again = PostgresStore::open(pgOptions(db));
  Result<std::unique_ptr<PostgresStore>> third = PostgresStore::open(pgOptions(db));
  ASSERT_TRUE(again.ok()) << again.status().toString();
  ASSERT_TRUE(third.ok()) << third.status().toString();
  std::string versions;
  for (int v = 1; v <= PostgresStore::schemaVersion(); ++v) versions += (v > 1 ? "," : "") + std::to_string(v);
  EXPECT_EQ(cluster().psql("SELECT string_agg(version::text, ',' ORDER BY version) FROM schema_version", db), versions);
  Result<std::vector<StoredSession>> all = third.value()->loadAll();
  ASSERT_TRUE(all.ok());
  ASSERT_EQ(all->size(), 1u);
  EXPECT_EQ(all.value()[0].batches.size(), 1u);

  // A database migrated by a newer server: refused, naming both versions.
  bool ok = false;
  cluster().psql("INSERT INTO schema_version(version) VALUES (999)", db, &ok);
  ASSERT_TRUE(ok);
  Result<std::unique_ptr<PostgresStore>> newer = PostgresStore::open(pgOptions(db));
  ASSERT_FALSE(newer.ok());
  EXPECT_EQ(newer.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(newer.status().message().find("schema version 999 is newer than this server's " +
                                          std::to_string(PostgresStore::schemaVersion())),
            std::string::npos)
      << newer.status().message();
}

// Ownership in one process (the paused-server case with two rtfgo-server
// processes: tests/server_postgres_lease_test.cc).
TEST(PostgresStore, SessionsAreOwnedPerServerAndAClaimFencesTheOldOwner) {
  REQUIRE_CLUSTER();
  const std::string db = freshDatabase();
  auto options = [&](const std::string& owner, double wait_s) {
    PostgresStoreOptions o = pgOptions(db);
    o.owner_id = owner;
    o.lease_ttl_s = 1.0;
    o.lease_wait_s = wait_s;
    return o;
  };
  Result<std::unique_ptr<PostgresStore>> a = PostgresStore::open(options("a", 0.0));
  ASSERT_TRUE(a.ok()) << a.status().toString();
  EXPECT_EQ(a.value()->leaseToken(), 1);
  EXPECT_EQ(a.value()->ownerId(), "a");
  const std::int64_t key = a.value()->createSession("v", "{}", 1).value();
  ASSERT_TRUE(a.value()->appendBatch(key, {1, 0, "a1"}).ok());

  // Another server beside a: it opens, but a's session is a's - not created
  // twice, not claimed while a renews, not written.
  Result<std::unique_ptr<PostgresStore>> b = PostgresStore::open(options("b", 0.0));
  ASSERT_TRUE(b.ok()) << b.status().toString();
  EXPECT_TRUE(b.value()->shared());
  const Result<std::int64_t> twice = b.value()->createSession("v", "{}", 2);
  ASSERT_FALSE(twice.ok());
  EXPECT_NE(twice.status().message().find("has an open session (owner 'a')"), std::string::npos)
      << twice.status().message();
  const Result<StoredSession> busy = b.value()->claimOpenSession("v");
  ASSERT_FALSE(busy.ok());
  EXPECT_EQ(busy.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(busy.status().message().find("owned by server 'a'"), std::string::npos) << busy.status().message();
  EXPECT_FALSE(b.value()->appendBatch(key, {2, 0, "b?"}).ok());
  EXPECT_EQ(b.value()->claimOpenSession("none").status().code(), StatusCode::kNotFound);

  // The same id again (a restart of a whose old process still runs): the
  // lease taken over at once, the token incremented; the old store's writes
  // are refused. The new one claims the session (its owner's token is gone).
  Result<std::unique_ptr<PostgresStore>> a2 = PostgresStore::open(options("a", 0.0));
  ASSERT_TRUE(a2.ok()) << a2.status().toString();
  EXPECT_EQ(a2.value()->leaseToken(), 2);  // +1 at every acquisition of a's row
  const Status late = a.value()->appendBatch(key, {2, 0, "stale"});
  ASSERT_FALSE(late.ok());
  EXPECT_EQ(late.code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(late.message().find("lease lost"), std::string::npos) << late.message();
  EXPECT_FALSE(a.value()->leaseHeld());
  EXPECT_TRUE(a.value()->notReadyReason().has_value());
  EXPECT_FALSE(a2.value()->notReadyReason().has_value());
  EXPECT_FALSE(a.value()->createSession("w", "{}", 2).ok());
  EXPECT_FALSE(a.value()->markEnded(key, 3).ok());
  EXPECT_FALSE(a2.value()->appendBatch(key, {2, 0, "unclaimed"}).ok()) << "written before it was claimed";
  Result<StoredSession> claimed = a2.value()->claimOpenSession("v");
  ASSERT_TRUE(claimed.ok()) << claimed.status().toString();
  EXPECT_EQ(claimed->key, key);
  ASSERT_EQ(claimed->batches.size(), 1u);
  ASSERT_TRUE(a2.value()->appendBatch(key, {2, 0, "a2"}).ok());
  EXPECT_TRUE(a.value()->loadAll().ok()) << "reads do not need the lease";

  // Released when its holder closes: another server claims at once.
  a2.value().reset();
  a.value().reset();
  Result<StoredSession> moved = b.value()->claimOpenSession("v");
  ASSERT_TRUE(moved.ok()) << moved.status().toString();
  ASSERT_EQ(moved->batches.size(), 2u);
  EXPECT_EQ(moved->batches[0].payload, "a1");
  EXPECT_EQ(moved->batches[1].payload, "a2");  // not the fenced "stale" nor "unclaimed"
  EXPECT_FALSE(moved->ended_utc_ns.has_value());
  EXPECT_TRUE(b.value()->appendBatch(key, {3, 0, "b3"}).ok());
}

// The database goes away under a running store (fast shutdown, then a crash)
// and comes back: calls in between fail with a Status, the same store object
// writes again afterwards, and every acknowledged batch is in the database.
TEST(PostgresStore, DatabaseDownFailsCleanlyAndReconnectsWithoutReopen) {
  REQUIRE_CLUSTER();
  const std::string db = freshDatabase();
  Result<std::unique_ptr<PostgresStore>> opened = PostgresStore::open(pgOptions(db));
  ASSERT_TRUE(opened.ok()) << opened.status().toString();
  PostgresStore& st = *opened.value();
  constexpr int kThreads = 4;
  std::vector<std::int64_t> keys;
  keys.reserve(kThreads);
  for (int t = 0; t < kThreads; ++t) keys.push_back(st.createSession("v" + std::to_string(t), "{}", t).value());

  // Writers append without pause the whole time and note what was acknowledged.
  std::atomic<bool> stop{false};
  std::atomic<int> failed{0};
  std::vector<std::set<std::uint64_t>> acked(kThreads);
  std::vector<std::thread> writers;
  writers.reserve(kThreads);
  for (int t = 0; t < kThreads; ++t) {
    writers.emplace_back([&, t] {
      for (std::uint64_t seq = 1; !stop; ++seq) {
        if (st.appendBatch(keys[static_cast<std::size_t>(t)], {seq, 0, "x"}).ok()) {
          acked[static_cast<std::size_t>(t)].insert(seq);
        } else {
          ++failed;
          std::this_thread::sleep_for(std::chrono::milliseconds(2));
        }
      }
    });
  }
  auto ackedTotal = [&] {
    std::size_t n = 0;
    for (const auto& a : acked) n += a.size();  // read after join only
    return n;
  };
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  for (int sig : {SIGINT, SIGQUIT}) {  // fast shutdown, then immediate (as a crash)
    cluster().stop(sig);
    const int failed_before = failed.load();
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    EXPECT_GT(failed.load(), failed_before) << "appends kept succeeding with the database down";
    // Every other call fails too, with a message and no throw.
    Result<std::int64_t> k = st.createSession("down", "{}", 0);
    ASSERT_FALSE(k.ok());
    EXPECT_EQ(k.status().code(), StatusCode::kIoError);
    EXPECT_NE(k.status().message().find("session store postgres"), std::string::npos) << k.status().message();
    EXPECT_FALSE(st.loadAll().ok());
    ASSERT_TRUE(cluster().start()) << cluster().error();
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
  }
  // Back: the same object appends again (the writers' last appends succeed).
  Status after = st.appendBatch(keys[0], {1'000'000, 0, "after"});
  EXPECT_TRUE(after.ok()) << after.toString();
  stop = true;
  for (std::thread& w : writers) w.join();
  EXPECT_GT(ackedTotal(), 0u);

  Result<std::vector<StoredSession>> all = st.loadAll();
  ASSERT_TRUE(all.ok()) << all.status().toString();
  ASSERT_EQ(all->size(), static_cast<std::size_t>(kThreads));
  for (int t = 0; t < kThreads; ++t) {
    std::set<std::uint64_t> stored;
    for (const StoredBatch& b : all.value()[static_cast<std::size_t>(t)].batches) stored.insert(b.seq);
    for (std::uint64_t seq : acked[static_cast<std::size_t>(t)]) {
      EXPECT_TRUE(stored.count(seq)) << "acknowledged batch " << seq << " of writer " << t << " lost";
    }
  }
  RecordProperty("acked", std::to_string(ackedTotal()));
  RecordProperty("failed_while_down", std::to_string(failed.load()));
  RecordProperty("connects", std::to_string(st.connectsMade()));
}

// Through the service and its HTTP adapter: the database down -> 503 with
// Retry-After and nothing applied; back -> the retry goes through; a new
// service on the same database recovers the session with the same last seq.
TEST(PostgresStore, ServiceAnswers503WithRetryAfterWhileTheDatabaseIsDown) {
  REQUIRE_CLUSTER();
  const std::string db = freshDatabase();
  const sim::SimData d = sim::simulate(testing::urbanSim(5, 5.0));
  const std::vector<IngestBatch> batches = testing::makeBatches(d, 10);
  SessionSpec spec;
  spec.vehicle_id = "v";
  spec.options_json = io::estimatorOptionsToJson(testing::matchedOptions(d));
  ServerConfig config;
  config.workers = 1;
  config.late_tolerance_s = 0.0;
  auto openService = [&] {
    Result<std::unique_ptr<PostgresStore>> s = PostgresStore::open(pgOptions(db));
    EXPECT_TRUE(s.ok()) << s.status().toString();
    auto svc = std::make_unique<Service>(config, nullptr, s.ok() ? std::move(s.value()) : nullptr);
    EXPECT_TRUE(svc->recover().ok());
    return svc;
  };
  {
    std::unique_ptr<Service> svc = openService();
    HttpServer http(svc.get());
    Result<int> port = http.start(0);
    ASSERT_TRUE(port.ok()) << port.status().toString();
    ASSERT_TRUE(svc->createSession(spec).ok());
    ASSERT_TRUE(svc->ingest("v", batches[0]).ok());

    cluster().stop(SIGINT);
    Outcome<IngestAck> refused = svc->ingest("v", batches[1]);
    ASSERT_FALSE(refused.ok());
    EXPECT_EQ(refused.error().kind, ErrorKind::kUnavailable);
    EXPECT_EQ(httpStatus(refused.error().kind), 503);
    EXPECT_EQ(svc->getSession("v")->last_seq, 1u);  // not applied
    httplib::Client client("127.0.0.1", port.value());
    httplib::Result r = client.Post("/v1/sessions", R"({"vehicle_id": "w"})", "application/json");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 503);
    EXPECT_EQ(r->get_header_value("Retry-After"), "1");
    EXPECT_NE(r->body.find("session store"), std::string::npos) << r->body;

    ASSERT_TRUE(cluster().start()) << cluster().error();
    Outcome<IngestAck> retried = svc->ingest("v", batches[1]);  // the client's retry, same service
    ASSERT_TRUE(retried.ok()) << retried.error().message;
    EXPECT_FALSE(retried->duplicate);
    ASSERT_TRUE(svc->ingest("v", batches[2]).ok());
    http.stop();
  }
  std::unique_ptr<Service> svc = openService();  // a restart on the same database
  Outcome<SessionInfo> info = svc->getSession("v");
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info->last_seq, 3u);
  EXPECT_TRUE(svc->ingest("v", batches[2])->duplicate);
}

}  // namespace
}  // namespace rtfgo::server

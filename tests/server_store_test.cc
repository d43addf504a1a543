// The session store with the real SQLite library (server/sqlite_store.h):
// append / load / end / prune / erase, the stored batch format, clear errors
// for a corrupt file, a missing parent directory and a data dir in use; and
// the service's recovery from it (server/service_recovery.cc): a service
// rebuilt from the store has the same sessions, last seqs, idempotency cache
// and trajectories as the one that wrote it.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <limits>
#include <mutex>
#include <new>
#include <string>
#include <thread>

#include "rtfgo/io/config_json.h"
#include "server/batch_codec.h"
#include "server/log.h"
#include "server/service.h"
#include "server/sqlite_store.h"
#include "server/test_support.h"

namespace rtfgo::server {

// The store's test seam (server/sqlite_store.h, private).
class SqliteStoreTestPeer {
 public:
  static void onQueued(SqliteStore& s, std::function<void()> f) { s.hooks_.queued = std::move(f); }
  static void inCommit(SqliteStore& s, std::function<void(std::size_t)> f) { s.hooks_.in_commit = std::move(f); }
  static bool committing(SqliteStore& s) {
    std::lock_guard<std::mutex> lock(s.queue_mu_);
    return s.committing_;
  }
  static void limitValueBytes(SqliteStore& s, int bytes) { s.limitValueBytesForTest(bytes); }
};

namespace {

// Counts events, and holds whoever waits until opened: the threads of a test
// meet at known points instead of sleeping.
class Gate {
 public:
  void arrive() {
    std::lock_guard<std::mutex> lock(mu_);
    ++count_;
    cv_.notify_all();
  }
  void waitFor(int n) {
    std::unique_lock<std::mutex> lock(mu_);
    cv_.wait(lock, [&] { return count_ >= n; });
  }
  // A bound for a test that fails by hanging, not a synchronization: false if
  // fewer than n arrived within limit_s.
  bool waitFor(int n, double limit_s) {
    std::unique_lock<std::mutex> lock(mu_);
    return cv_.wait_for(lock, std::chrono::duration<double>(limit_s), [&] { return count_ >= n; });
  }
  void open() {
    std::lock_guard<std::mutex> lock(mu_);
    open_ = true;
    cv_.notify_all();
  }
  void waitOpen() {
    std::unique_lock<std::mutex> lock(mu_);
    cv_.wait(lock, [&] { return open_; });
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  int count_ = 0;
  bool open_ = false;
};

// A fresh directory per test under the test temp dir, removed afterwards.
class TempDir {
 public:
  explicit TempDir(const std::string& name) {
    std::string tmpl = ::testing::TempDir() + "/rtfgo_store_" + name + "_XXXXXX";
    path_ = mkdtemp(tmpl.data()) != nullptr ? tmpl : "";
  }
  ~TempDir() {
    if (!path_.empty()) (void)std::system(("rm -rf '" + path_ + "'").c_str());
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

IngestBatch sampleBatch(std::uint64_t seq) {
  IngestBatch b;
  b.seq = seq;
  ImuSample s;
  s.t_ns = 1'000'000'000LL * 1400 + static_cast<TimeNs>(seq) * 10'000'000LL;
  s.f_b = {0.1, -0.2, -9.79 + 1e-13 * static_cast<double>(seq)};
  s.w_b = {1e-3, 2e-3, -3e-3};
  b.imu.push_back(s);
  GnssFix f;
  f.t_ns = s.t_ns;
  f.lat_deg = 22.3 + 1e-9;
  f.lon_deg = 114.2;
  f.h_m = 5.5;
  f.cov_enu_m2 = Eigen::Matrix3d::Identity() * 0.01;
  f.cov_v_enu_m2ps2 = Eigen::Matrix3d::Identity() * 0.04;
  f.quality = 1;
  f.num_sats = 17;
  f.has_velocity = true;
  f.v_enu_mps = {1.0, 2.0, 0.1};
  b.gnss.push_back(f);
  b.end_of_stream = seq % 2 == 0;
  return b;
}

TEST(BatchCodec, RoundTripsBitForBitAndRejectsDamage) {
  const IngestBatch b = sampleBatch(3);
  const std::string p = encodeBatch(b);
  Result<IngestBatch> back = decodeBatch(p);
  ASSERT_TRUE(back.ok()) << back.status().toString();
  EXPECT_EQ(batchDigest(back.value()), batchDigest(b));
  EXPECT_EQ(back->imu[0].f_b, b.imu[0].f_b);
  EXPECT_EQ(back->gnss[0].cov_enu_m2, b.gnss[0].cov_enu_m2);
  EXPECT_EQ(back->gnss[0].num_sats, 17);
  EXPECT_TRUE(back->gnss[0].has_velocity);
  EXPECT_FALSE(decodeBatch(p.substr(0, p.size() - 1)).ok());
  EXPECT_FALSE(decodeBatch(p + "x").ok());
  EXPECT_FALSE(decodeBatch("").ok());
  std::string other = p;
  other[0] = 9;  // another version
  EXPECT_NE(decodeBatch(other).status().message().find("version"), std::string::npos);
  std::string huge = p;
  huge[2] = '\xff';  // a corrupted count: an error, not a giant allocation
  huge[3] = '\xff';
  EXPECT_FALSE(decodeBatch(huge).ok());
}

TEST(SqliteStore, AppendLoadEndPruneErase) {
  TempDir dir("basic");
  ASSERT_FALSE(dir.path().empty());
  {
    Result<std::unique_ptr<SqliteStore>> s = SqliteStore::open(dir.path());
    ASSERT_TRUE(s.ok()) << s.status().toString();
    SqliteStore& st = *s.value();
    Result<std::int64_t> a = st.createSession("car-a", R"({"x":1})", 100);
    Result<std::int64_t> b = st.createSession("car-b", R"({"x":2})", 200);
    Result<std::int64_t> c = st.createSession("car-a", R"({"x":3})", 300);  // the same vehicle again
    ASSERT_TRUE(a.ok() && b.ok() && c.ok());
    EXPECT_NE(a.value(), c.value());
    const std::uint64_t big = std::numeric_limits<std::uint64_t>::max();
    ASSERT_TRUE(st.appendBatch(a.value(), {1, 11, "one"}).ok());
    ASSERT_TRUE(st.appendBatch(b.value(), {1, 12, std::string("b\0b", 3)}).ok());
    ASSERT_TRUE(st.appendBatch(a.value(), {big, 13, "max"}).ok());
    ASSERT_TRUE(st.appendBatch(a.value(), {2, 14, "two"}).ok());  // arrival order, not seq order
    ASSERT_TRUE(st.appendBatch(c.value(), {1, 15, "c"}).ok());
    ASSERT_TRUE(st.markEnded(a.value(), 1000).ok());
    ASSERT_TRUE(st.markEnded(b.value(), 5000).ok());
    EXPECT_EQ(st.counters().batches_written, 5u);
    EXPECT_EQ(st.counters().bytes_written, 3u + 3u + 3u + 3u + 1u);
  }
  Result<std::unique_ptr<SqliteStore>> s = SqliteStore::open(dir.path());  // reopened: everything is there
  ASSERT_TRUE(s.ok()) << s.status().toString();
  Result<std::vector<StoredSession>> all = s.value()->loadAll();
  ASSERT_TRUE(all.ok()) << all.status().toString();
  ASSERT_EQ(all->size(), 3u);
  const StoredSession& a = all.value()[0];
  EXPECT_EQ(a.vehicle_id, "car-a");
  EXPECT_EQ(a.spec_json, R"({"x":1})");
  EXPECT_EQ(a.created_utc_ns, 100);
  ASSERT_TRUE(a.ended_utc_ns.has_value());
  EXPECT_EQ(*a.ended_utc_ns, 1000);
  EXPECT_TRUE(a.batches.empty());  // ended: its batches are read on demand
  EXPECT_TRUE(all.value()[1].batches.empty());
  const StoredSession& c = all.value()[2];
  EXPECT_FALSE(c.ended_utc_ns.has_value());
  ASSERT_EQ(c.batches.size(), 1u);  // open: with its batches
  EXPECT_EQ(c.batches[0].payload, "c");
  Result<StoredSession> a_full = s.value()->loadSession(a.key);
  ASSERT_TRUE(a_full.ok()) << a_full.status().toString();
  EXPECT_EQ(a_full->vehicle_id, "car-a");
  EXPECT_EQ(a_full->spec_json, R"({"x":1})");
  ASSERT_TRUE(a_full->ended_utc_ns.has_value());
  EXPECT_EQ(*a_full->ended_utc_ns, 1000);
  ASSERT_EQ(a_full->batches.size(), 3u);
  EXPECT_EQ(a_full->batches[0].payload, "one");
  EXPECT_EQ(a_full->batches[1].seq, std::numeric_limits<std::uint64_t>::max());
  EXPECT_EQ(a_full->batches[1].receive_utc_ns, 13);
  EXPECT_EQ(a_full->batches[2].seq, 2u);
  Result<StoredSession> b_full = s.value()->loadSession(all.value()[1].key);
  ASSERT_TRUE(b_full.ok());
  ASSERT_EQ(b_full->batches.size(), 1u);
  EXPECT_EQ(b_full->batches[0].payload, std::string("b\0b", 3));
  EXPECT_EQ(s.value()->loadSession(c.key + 100).status().code(), StatusCode::kNotFound);

  Result<std::size_t> pruned = s.value()->pruneEndedBefore(2000);  // car-a (ended 1000) only
  ASSERT_TRUE(pruned.ok());
  EXPECT_EQ(pruned.value(), 1u);
  ASSERT_TRUE(s.value()->eraseSession(all.value()[2].key).ok());
  all = s.value()->loadAll();
  ASSERT_TRUE(all.ok());
  ASSERT_EQ(all->size(), 1u);
  EXPECT_EQ(all.value()[0].vehicle_id, "car-b");
  EXPECT_EQ(s.value()->loadSession(all.value()[0].key)->batches.size(), 1u);
}

TEST(SqliteStore, ConcurrentAppendsAreAllStoredInFewerCommits) {
  TempDir dir("group");
  ASSERT_FALSE(dir.path().empty());
  Result<std::unique_ptr<SqliteStore>> s = SqliteStore::open(dir.path());  // synchronous=FULL
  ASSERT_TRUE(s.ok()) << s.status().toString();
  SqliteStore& st = *s.value();
  constexpr int kThreads = 8, kPerThread = 50;
  std::vector<std::int64_t> keys;
  for (int t = 0; t < kThreads; ++t) keys.push_back(st.createSession("v" + std::to_string(t), "{}", t).value());
  const std::uint64_t commits_before = st.counters().commits;
  std::vector<std::thread> threads;
  std::atomic<int> failures{0};
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 1; i <= kPerThread; ++i) {
        if (!st.appendBatch(keys[static_cast<std::size_t>(t)], {static_cast<std::uint64_t>(i), i, "x"}).ok()) {
          ++failures;
        }
      }
    });
  }
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_EQ(st.counters().batches_written, static_cast<std::uint64_t>(kThreads * kPerThread));
  // Waiting writers share a transaction (one fsync) with the one committing.
  EXPECT_LT(st.counters().commits - commits_before, static_cast<std::uint64_t>(kThreads * kPerThread));
  Result<std::vector<StoredSession>> all = st.loadAll();
  ASSERT_TRUE(all.ok());
  for (const StoredSession& ss : all.value()) {
    ASSERT_EQ(ss.batches.size(), static_cast<std::size_t>(kPerThread));
    for (int i = 0; i < kPerThread; ++i) EXPECT_EQ(ss.batches[static_cast<std::size_t>(i)].seq, i + 1u);  // each writer's order kept
  }
}

TEST(SqliteStore, ClearErrors) {
  TempDir dir("errors");
  ASSERT_FALSE(dir.path().empty());
  // A parent that does not exist.
  Result<std::unique_ptr<SqliteStore>> missing = SqliteStore::open(dir.path() + "/no/such/dir");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("cannot create data dir"), std::string::npos)
      << missing.status().message();
  // A file that is not a database.
  const std::string corrupt = dir.path() + "/corrupt";
  ASSERT_EQ(mkdir(corrupt.c_str(), 0755), 0);
  std::ofstream(corrupt + "/sessions.db", std::ios::binary) << std::string(8192, 'x');
  Result<std::unique_ptr<SqliteStore>> bad = SqliteStore::open(corrupt);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("not a database"), std::string::npos) << bad.status().message();
  EXPECT_NE(bad.status().message().find(corrupt + "/sessions.db"), std::string::npos);
  // A data dir in use by another server.
  Result<std::unique_ptr<SqliteStore>> first = SqliteStore::open(dir.path(), {SqliteStoreOptions::Sync::kNormal, 0.0});
  ASSERT_TRUE(first.ok()) << first.status().toString();
  Result<std::unique_ptr<SqliteStore>> second = SqliteStore::open(dir.path(), {SqliteStoreOptions::Sync::kFull, 0.0});
  ASSERT_FALSE(second.ok());
  EXPECT_NE(second.status().message().find("locked"), std::string::npos) << second.status().message();
  EXPECT_FALSE(parseSqliteSync("FULLER").ok());
}

// One member of a group commit that the database refuses (here a batch for a
// session key that does not exist: a foreign key violation) is refused alone;
// the other vehicles' batches in the same transaction are stored and acked.
TEST(SqliteStore, ABadMemberOfAGroupCommitFailsAlone) {
  TempDir dir("badmember");
  ASSERT_FALSE(dir.path().empty());
  Result<std::unique_ptr<SqliteStore>> s = SqliteStore::open(dir.path(), {SqliteStoreOptions::Sync::kNormal, 2.0});
  ASSERT_TRUE(s.ok()) << s.status().toString();
  SqliteStore& st = *s.value();
  const std::int64_t a = st.createSession("a", "{}", 1).value();
  const std::int64_t b = st.createSession("b", "{}", 2).value();
  Gate queued, held, release;
  int transactions = 0;  // written under the store's connection mutex only
  SqliteStoreTestPeer::onQueued(st, [&] { queued.arrive(); });
  SqliteStoreTestPeer::inCommit(st, [&](std::size_t) {
    if (transactions++ == 0) {
      held.arrive();
      release.waitOpen();
    }
  });
  Status sa, sbad, sb;
  std::thread ta([&] { sa = st.appendBatch(a, {1, 10, "a"}); });
  held.waitFor(1);  // a's transaction is open: the next two wait and form one group
  std::thread tbad([&] { sbad = st.appendBatch(b + 1000, {1, 20, "bad"}); });
  std::thread tb([&] { sb = st.appendBatch(b, {1, 30, "b"}); });
  queued.waitFor(3);
  release.open();
  ta.join();
  tbad.join();
  tb.join();
  EXPECT_TRUE(sa.ok()) << sa.toString();
  EXPECT_FALSE(sbad.ok());
  EXPECT_NE(sbad.message().find("FOREIGN KEY"), std::string::npos) << sbad.toString();
  EXPECT_TRUE(sb.ok()) << sb.toString();  // innocent: stored
  EXPECT_EQ(transactions, 2);             // bad and b did share a transaction
  Result<std::vector<StoredSession>> all = st.loadAll();
  ASSERT_TRUE(all.ok());
  ASSERT_EQ(all->size(), 2u);
  EXPECT_EQ(all.value()[0].batches.size(), 1u);
  ASSERT_EQ(all.value()[1].batches.size(), 1u);
  EXPECT_EQ(all.value()[1].batches[0].payload, "b");
  EXPECT_EQ(st.counters().batches_written, 2u);
}

// A group commit that throws (out of memory in SQLite's or our code) answers
// every member of its group with an error instead of leaving them waiting,
// rolls its transaction back, and lets the next append commit.
TEST(SqliteStore, ACommitThatThrowsAnswersItsGroupAndFreesTheNext) {
  TempDir dir("throw");
  ASSERT_FALSE(dir.path().empty());
  Result<std::unique_ptr<SqliteStore>> s = SqliteStore::open(dir.path(), {SqliteStoreOptions::Sync::kNormal, 2.0});
  ASSERT_TRUE(s.ok()) << s.status().toString();
  // Leaked if the test fails by hanging: a thread still waiting inside it must not outlive it.
  SqliteStore* st = s.value().get();
  const std::int64_t k = st->createSession("a", "{}", 1).value();
  Gate queued, held, release, returned;
  int transactions = 0;
  SqliteStoreTestPeer::onQueued(*st, [&] { queued.arrive(); });
  SqliteStoreTestPeer::inCommit(*st, [&](std::size_t) {
    const int n = transactions++;
    if (n == 0) {
      held.arrive();
      release.waitOpen();
    } else if (n == 1) {
      throw std::bad_alloc();
    }
  });
  Status s1, s2, s3;
  bool threw = false;
  auto append = [&](std::uint64_t seq, Status* out) {
    try {
      *out = st->appendBatch(k, {seq, static_cast<std::int64_t>(seq), "x"});
    } catch (...) {
      threw = true;  // an exception out of the store is a failure too
      *out = Status(StatusCode::kInternal, "threw");
    }
    returned.arrive();
  };
  std::thread t1(append, 1, &s1);
  held.waitFor(1);
  std::thread t2(append, 2, &s2);
  std::thread t3(append, 3, &s3);
  queued.waitFor(3);
  release.open();  // 1 commits; then 2 and 3 form a group whose commit throws
  if (!returned.waitFor(3, 60.0)) {
    ADD_FAILURE() << "an append of the group whose commit threw never returned";
    t1.detach();
    t2.detach();
    t3.detach();
    (void)s.value().release();
    return;
  }
  t1.join();
  t2.join();
  t3.join();
  EXPECT_FALSE(threw);
  EXPECT_TRUE(s1.ok()) << s1.toString();
  EXPECT_FALSE(s2.ok());
  EXPECT_FALSE(s3.ok());
  EXPECT_FALSE(SqliteStoreTestPeer::committing(*st));
  const Status s4 = st->appendBatch(k, {4, 4, "x"});  // the store still works
  EXPECT_TRUE(s4.ok()) << s4.toString();
  Result<std::vector<StoredSession>> all = st->loadAll();
  ASSERT_TRUE(all.ok()) << all.status().toString();
  ASSERT_EQ(all->size(), 1u);
  ASSERT_EQ(all.value()[0].batches.size(), 2u);  // 2 and 3 rolled back
  EXPECT_EQ(all.value()[0].batches[0].seq, 1u);
  EXPECT_EQ(all.value()[0].batches[1].seq, 4u);
}

// A value a statement cannot bind (here longer than the connection's length
// limit) is an error naming the statement and the parameter, not a row
// written with a NULL in its place or a misleading constraint message.
TEST(SqliteStore, BindFailuresNameTheStatementAndParameter) {
  TempDir dir("bind");
  ASSERT_FALSE(dir.path().empty());
  Result<std::unique_ptr<SqliteStore>> s = SqliteStore::open(dir.path(), {SqliteStoreOptions::Sync::kNormal, 2.0});
  ASSERT_TRUE(s.ok()) << s.status().toString();
  SqliteStore& st = *s.value();
  SqliteStoreTestPeer::limitValueBytes(st, 64);
  Result<std::int64_t> c = st.createSession("v", std::string(100, 'x'), 1);
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find("create session: cannot bind spec_json"), std::string::npos)
      << c.status().toString();
  EXPECT_NE(c.status().message().find("too big"), std::string::npos) << c.status().toString();
  EXPECT_EQ(c.status().code(), StatusCode::kInvalidArgument);
  const std::int64_t k = st.createSession("v", "{}", 1).value();
  const Status a = st.appendBatch(k, {1, 1, std::string(100, 'p')});
  ASSERT_FALSE(a.ok());
  EXPECT_NE(a.message().find("append batch: cannot bind payload"), std::string::npos) << a.toString();
  EXPECT_EQ(a.code(), StatusCode::kInvalidArgument);
  EXPECT_TRUE(st.appendBatch(k, {2, 2, "small"}).ok());
  Result<std::vector<StoredSession>> all = st.loadAll();
  ASSERT_TRUE(all.ok());
  ASSERT_EQ(all->size(), 1u);
  ASSERT_EQ(all.value()[0].batches.size(), 1u);
  EXPECT_EQ(all.value()[0].batches[0].seq, 2u);
}

// --- recovery through the service ---

struct Run {
  ServerConfig config;
  std::unique_ptr<Service> service;
};

ServerConfig recoveryConfig() {
  ServerConfig c;
  c.workers = 1;
  c.late_tolerance_s = 0.0;
  c.max_seq_jump = 16;
  return c;
}

std::unique_ptr<Service> openService(const std::string& dir, const ServerConfig& c, Logger* logger = nullptr) {
  Result<std::unique_ptr<SqliteStore>> s = SqliteStore::open(dir, {SqliteStoreOptions::Sync::kNormal, 2.0});
  if (!s.ok()) {
    ADD_FAILURE() << s.status().toString();
    return nullptr;
  }
  auto svc = std::make_unique<Service>(c, logger, std::move(s.value()));
  const Status r = svc->recover();
  EXPECT_TRUE(r.ok()) << r.toString();
  return svc;
}

std::vector<EstimateOut> all(Service& s, const std::string& id, TrajectoryKind k) {
  Outcome<std::vector<EstimateOut>> t =
      s.trajectory(id, k, std::numeric_limits<TimeNs>::min(), std::numeric_limits<TimeNs>::max());
  EXPECT_TRUE(t.ok()) << t.error().message;
  return t.value();
}

void expectSame(const std::vector<EstimateOut>& a, const std::vector<EstimateOut>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].estimate.t_ns, b[i].estimate.t_ns);
    EXPECT_EQ(a[i].estimate.p_w_b, b[i].estimate.p_w_b) << i;  // bit for bit: the same inputs in the same order
  }
}

TEST(ServiceRecovery, RestartRebuildsSessionsSeqsAndTrajectories) {
  TempDir dir("recovery");
  ASSERT_FALSE(dir.path().empty());
  const sim::SimData d = sim::simulate(testing::urbanSim(7, 30.0));
  const EstimatorOptions o = testing::matchedOptions(d);
  const std::vector<IngestBatch> batches = testing::makeBatches(d, 10);
  const std::size_t half = batches.size() / 2;
  SessionSpec open_spec, done_spec;
  open_spec.vehicle_id = "open";
  open_spec.options_json = io::estimatorOptionsToJson(o);
  done_spec = open_spec;
  done_spec.vehicle_id = "done";
  ServerConfig c = recoveryConfig();
  std::vector<EstimateOut> rt_before, sm_done;
  SessionInfo info_before;
  {
    std::unique_ptr<Service> s = openService(dir.path(), c);
    ASSERT_TRUE(s);
    ASSERT_TRUE(s->createSession(open_spec).ok());
    ASSERT_TRUE(s->createSession(done_spec).ok());
    for (std::size_t i = 0; i < batches.size(); ++i) {
      if (i < half) {
        ASSERT_TRUE(s->ingest("open", batches[i]).ok());
      }
      IngestBatch b = batches[i];
      b.end_of_stream = i + 1 == batches.size();
      ASSERT_TRUE(s->ingest("done", b).ok());
    }
    ASSERT_TRUE(s->deleteSession("done").ok());
    sm_done = all(*s, "done", TrajectoryKind::kSmoothed);  // retained after the delete
    ASSERT_FALSE(sm_done.empty());
    rt_before = all(*s, "open", TrajectoryKind::kRealtime);
    info_before = s->getSession("open").value();
    s.reset();  // as SIGTERM: the service shuts down; the store has all it acknowledged
  }
  std::unique_ptr<Service> s = openService(dir.path(), c);
  ASSERT_TRUE(s);
  Outcome<SessionInfo> info = s->getSession("open");
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info->last_seq, info_before.last_seq);
  EXPECT_EQ(info->imu_accepted, info_before.imu_accepted);
  expectSame(all(*s, "open", TrajectoryKind::kRealtime), rt_before);
  expectSame(all(*s, "done", TrajectoryKind::kSmoothed), sm_done);  // ended: trajectory only
  EXPECT_EQ(s->getSession("done").error().kind, ErrorKind::kNotFound);
  // A retry of an acknowledged batch is a duplicate, exactly as before the restart.
  Outcome<IngestAck> dup = s->ingest("open", batches[half - 1]);
  ASSERT_TRUE(dup.ok());
  EXPECT_TRUE(dup->duplicate);
  // A seq jumping past max_seq_jump is refused and moves nothing.
  IngestBatch jump = batches[half];
  jump.seq = half + 100;
  EXPECT_EQ(s->ingest("open", jump).error().kind, ErrorKind::kConflict);
  EXPECT_EQ(s->getSession("open")->last_seq, info_before.last_seq);
  // The rest of the stream: the same smoothed trajectory as one uninterrupted run.
  for (std::size_t i = half; i < batches.size(); ++i) {
    IngestBatch b = batches[i];
    b.end_of_stream = i + 1 == batches.size();
    Outcome<IngestAck> a = s->ingest("open", b);
    ASSERT_TRUE(a.ok()) << a.error().message;
    EXPECT_FALSE(a->duplicate);
  }
  expectSame(all(*s, "open", TrajectoryKind::kSmoothed), sm_done);
}

TEST(ServiceRecovery, RetentionPrunesEndedSessions) {
  TempDir dir("retention");
  ASSERT_FALSE(dir.path().empty());
  ServerConfig c = recoveryConfig();
  const sim::SimData d = sim::simulate(testing::urbanSim(3, 5.0));
  SessionSpec spec;
  spec.vehicle_id = "gone";
  spec.options_json = io::estimatorOptionsToJson(testing::matchedOptions(d));
  {
    std::unique_ptr<Service> s = openService(dir.path(), c);
    ASSERT_TRUE(s);
    ASSERT_TRUE(s->createSession(spec).ok());
    for (const IngestBatch& b : testing::makeBatches(d, 10)) ASSERT_TRUE(s->ingest("gone", b).ok());
    ASSERT_TRUE(s->deleteSession("gone").ok());
  }
  c.retention_s = 0.0;  // restarted with no retention: pruned at start
  std::unique_ptr<Service> s = openService(dir.path(), c);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->trajectory("gone", TrajectoryKind::kRealtime, 0, std::numeric_limits<TimeNs>::max()).error().kind,
            ErrorKind::kNotFound);
  s.reset();
  Result<std::unique_ptr<SqliteStore>> st = SqliteStore::open(dir.path());
  ASSERT_TRUE(st.ok());
  EXPECT_TRUE(st.value()->loadAll()->empty());
}

// The fields of the first log line with this event, written to f.
nlohmann::json logged(std::FILE* f, const std::string& event) {
  std::fflush(f);
  std::rewind(f);
  char line[4096];
  while (std::fgets(line, sizeof line, f) != nullptr) {
    nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_object() && j.value("event", "") == event) return j;
  }
  return nlohmann::json();
}

// Two open rows of one vehicle (a session a crash left open, and a create of
// the same vehicle that came after it): recovery continues the newest (the
// one created last), marks the older one ended and says so in the log.
TEST(ServiceRecovery, TwoOpenRowsOfOneVehicleKeepTheNewest) {
  TempDir dir("twoopen");
  ASSERT_FALSE(dir.path().empty());
  const sim::SimData d = sim::simulate(testing::urbanSim(11, 5.0));
  const std::vector<IngestBatch> batches = testing::makeBatches(d, 10);
  ASSERT_GE(batches.size(), 6u);
  ServerConfig c = recoveryConfig();
  SessionSpec spec;
  spec.vehicle_id = "car";
  spec.options_json = io::estimatorOptionsToJson(testing::matchedOptions(d));
  {
    std::unique_ptr<Service> s = openService(dir.path(), c);
    ASSERT_TRUE(s);
    ASSERT_TRUE(s->createSession(spec).ok());
    for (std::size_t i = 0; i < 3; ++i) ASSERT_TRUE(s->ingest("car", batches[i]).ok());
  }  // shut down: its row stays open
  {
    Result<std::unique_ptr<SqliteStore>> st = SqliteStore::open(dir.path());
    ASSERT_TRUE(st.ok()) << st.status().toString();
    Result<std::vector<StoredSession>> rows = st.value()->loadAll();
    ASSERT_TRUE(rows.ok());
    ASSERT_EQ(rows->size(), 1u);
    const StoredSession older = rows.value()[0];
    Result<std::int64_t> newer = st.value()->createSession("car", older.spec_json, older.created_utc_ns + 1);
    ASSERT_TRUE(newer.ok());
    for (std::size_t i = 0; i < 6; ++i) {
      const StoredBatch stored{batches[i].seq, 1000 + static_cast<std::int64_t>(i), encodeBatch(batches[i])};
      ASSERT_TRUE(st.value()->appendBatch(newer.value(), stored).ok());
    }
  }
  std::FILE* log_file = std::tmpfile();
  ASSERT_NE(log_file, nullptr);
  {
    Logger logger(LogLevel::kInfo, log_file);
    std::unique_ptr<Service> s = openService(dir.path(), c, &logger);
    ASSERT_TRUE(s);
    Outcome<SessionInfo> info = s->getSession("car");
    ASSERT_TRUE(info.ok()) << info.error().message;
    EXPECT_EQ(info->last_seq, batches[5].seq);  // the newer row's
    const nlohmann::json superseded = logged(log_file, "session_superseded");
    EXPECT_TRUE(superseded.is_object()) << "recovery does not say it ended the older row";
  }
  std::fclose(log_file);
  Result<std::unique_ptr<SqliteStore>> st = SqliteStore::open(dir.path());
  ASSERT_TRUE(st.ok());
  Result<std::vector<StoredSession>> rows = st.value()->loadAll();
  ASSERT_TRUE(rows.ok());
  ASSERT_EQ(rows->size(), 2u);
  EXPECT_TRUE(rows.value()[0].ended_utc_ns.has_value());  // the older: ended
  EXPECT_FALSE(rows.value()[1].ended_utc_ns.has_value());
}

// Recovery replays only the open sessions: an ended one (deleted or
// idle-closed, kept until retention_s) is rebuilt from its stored batches the
// first time its trajectory is asked for, so start-up time does not grow with
// the ended sessions retained.
TEST(ServiceRecovery, EndedSessionsAreNotReplayedAtStart) {
  TempDir dir("ended");
  ASSERT_FALSE(dir.path().empty());
  const sim::SimData d = sim::simulate(testing::urbanSim(13, 15.0));
  const std::vector<IngestBatch> batches = testing::makeBatches(d, 10);
  ASSERT_GE(batches.size(), 30u);
  ServerConfig c = recoveryConfig();
  SessionSpec v, w;
  v.vehicle_id = "v";
  v.options_json = io::estimatorOptionsToJson(testing::matchedOptions(d));
  w = v;
  w.vehicle_id = "w";
  std::vector<EstimateOut> sm_v, rt_v, rt_w, sm_w_ended;
  const std::size_t w_open = batches.size() / 2;
  {
    std::unique_ptr<Service> s = openService(dir.path(), c);
    ASSERT_TRUE(s);
    for (std::size_t round = 0; round < 3; ++round) {  // v: three sessions, each shorter, all ended
      ASSERT_TRUE(s->createSession(v).ok());
      for (std::size_t i = 0; i < batches.size() - 5 * round; ++i) ASSERT_TRUE(s->ingest("v", batches[i]).ok());
      ASSERT_TRUE(s->deleteSession("v").ok());
    }
    sm_v = all(*s, "v", TrajectoryKind::kSmoothed);  // the last one's
    rt_v = all(*s, "v", TrajectoryKind::kRealtime);
    ASSERT_FALSE(sm_v.empty());
    ASSERT_TRUE(s->createSession(w).ok());  // w: one ended, one open
    for (const IngestBatch& b : batches) ASSERT_TRUE(s->ingest("w", b).ok());
    ASSERT_TRUE(s->deleteSession("w").ok());
    sm_w_ended = all(*s, "w", TrajectoryKind::kSmoothed);
    ASSERT_TRUE(s->createSession(w).ok());
    for (std::size_t i = 0; i < w_open; ++i) ASSERT_TRUE(s->ingest("w", batches[i]).ok());
    rt_w = all(*s, "w", TrajectoryKind::kRealtime);
  }
  std::FILE* log_file = std::tmpfile();
  ASSERT_NE(log_file, nullptr);
  Logger logger(LogLevel::kInfo, log_file);
  std::unique_ptr<Service> s = openService(dir.path(), c, &logger);
  ASSERT_TRUE(s);
  const nlohmann::json r = logged(log_file, "sessions_recovered");
  ASSERT_TRUE(r.is_object());
  EXPECT_EQ(r.value("open", -1), 1);
  EXPECT_EQ(r.value("batches", std::size_t{0}), w_open) << "ended sessions were replayed at start";
  // Queryable as before the restart, the newest ended session of a vehicle.
  expectSame(all(*s, "v", TrajectoryKind::kSmoothed), sm_v);
  expectSame(all(*s, "v", TrajectoryKind::kRealtime), rt_v);
  expectSame(all(*s, "v", TrajectoryKind::kSmoothed), sm_v);  // built once, kept
  expectSame(all(*s, "w", TrajectoryKind::kRealtime), rt_w);  // the open one
  // Deleted again: its trajectory replaces the older ended one's.
  ASSERT_TRUE(s->deleteSession("w").ok());
  EXPECT_LT(all(*s, "w", TrajectoryKind::kSmoothed).size(), sm_w_ended.size());
  s.reset();  // it logs until it is gone
  std::fclose(log_file);
}

// Start-up time with many ended sessions in the store (docs/server.md,
// Durability): run by hand with --gtest_also_run_disabled_tests.
TEST(ServiceRecovery, DISABLED_StartUpTimeWithManyEndedSessions) {
  TempDir dir("startup");
  ASSERT_FALSE(dir.path().empty());
  constexpr int kVehicles = 20, kSessionsPerVehicle = 3;
  const sim::SimData d = sim::simulate(testing::urbanSim(17, 60.0));
  const std::vector<IngestBatch> batches = testing::makeBatches(d, 10);
  nlohmann::json spec;
  spec["options"] = nlohmann::json::parse(io::estimatorOptionsToJson(testing::matchedOptions(d)));
  spec["late_tolerance_s"] = 0.0;
  spec["idle_timeout_s"] = 60.0;
  std::vector<std::string> payloads;
  payloads.reserve(batches.size());
  for (const IngestBatch& b : batches) payloads.push_back(encodeBatch(b));
  {
    Result<std::unique_ptr<SqliteStore>> st = SqliteStore::open(dir.path(), {SqliteStoreOptions::Sync::kNormal, 2.0});
    ASSERT_TRUE(st.ok());
    const std::int64_t now_ns = static_cast<std::int64_t>(
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
            .count());
    std::int64_t t = now_ns - 3600'000'000'000LL;
    for (int r = 0; r < kSessionsPerVehicle; ++r) {
      for (int v = 0; v < kVehicles; ++v) {
        const std::int64_t key = st.value()->createSession("car-" + std::to_string(v), spec.dump(), ++t).value();
        for (std::size_t i = 0; i < batches.size(); ++i) {
          ASSERT_TRUE(st.value()->appendBatch(key, {batches[i].seq, t, payloads[i]}).ok());
        }
        ASSERT_TRUE(st.value()->markEnded(key, ++t).ok());
      }
    }
  }
  ServerConfig c = recoveryConfig();
  const auto t0 = std::chrono::steady_clock::now();
  std::unique_ptr<Service> s = openService(dir.path(), c);
  const double recover_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(s);
  const auto t1 = std::chrono::steady_clock::now();
  EXPECT_FALSE(all(*s, "car-0", TrajectoryKind::kSmoothed).empty());
  const double first_query_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  std::printf("%d ended sessions (%d vehicles x %d) of %zu batches each: recover %.2f s, first query %.2f s\n",
              kVehicles * kSessionsPerVehicle, kVehicles, kSessionsPerVehicle, batches.size(), recover_s,
              first_query_s);
}

// A store whose writes fail on demand (a full disk, a yanked volume).
class FailingStore final : public SessionStore {
 public:
  bool fail_create = false, fail_append = false;
  Result<std::int64_t> createSession(const std::string&, const std::string&, std::int64_t) override {
    if (fail_create) return Status(StatusCode::kIoError, "disk full");
    return ++keys_;
  }
  Status appendBatch(std::int64_t, const StoredBatch&) override {
    if (fail_append) return Status(StatusCode::kIoError, "disk full");
    ++counters_.batches_written;
    return Status::Ok();
  }
  Status markEnded(std::int64_t, std::int64_t) override { return Status::Ok(); }
  Status eraseSession(std::int64_t) override { return Status::Ok(); }
  Result<std::vector<StoredSession>> loadAll() override { return std::vector<StoredSession>{}; }
  Result<StoredSession> loadSession(std::int64_t) override { return Status(StatusCode::kNotFound, "none"); }
  Result<std::size_t> pruneEndedBefore(std::int64_t) override { return std::size_t{0}; }
  Counters counters() const override { return counters_; }

 private:
  std::int64_t keys_ = 0;
  Counters counters_;
};

TEST(ServiceRecovery, StoreWriteFailuresAre503AndChangeNothing) {
  auto owned = std::make_unique<FailingStore>();
  FailingStore* store = owned.get();
  Service s(recoveryConfig(), nullptr, std::move(owned));
  ASSERT_TRUE(s.recover().ok());
  const sim::SimData d = sim::simulate(testing::urbanSim(5, 5.0));
  SessionSpec spec;
  spec.vehicle_id = "v";
  spec.options_json = io::estimatorOptionsToJson(testing::matchedOptions(d));
  store->fail_create = true;
  EXPECT_EQ(s.createSession(spec).error().kind, ErrorKind::kUnavailable);
  EXPECT_EQ(s.getSession("v").error().kind, ErrorKind::kNotFound);  // not created
  store->fail_create = false;
  ASSERT_TRUE(s.createSession(spec).ok());
  const std::vector<IngestBatch> batches = testing::makeBatches(d, 10);
  ASSERT_TRUE(s.ingest("v", batches[0]).ok());
  store->fail_append = true;
  Outcome<IngestAck> refused = s.ingest("v", batches[1]);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.error().kind, ErrorKind::kUnavailable);
  EXPECT_NE(refused.error().message.find("disk full"), std::string::npos) << refused.error().message;
  EXPECT_EQ(s.getSession("v")->last_seq, 1u);  // not applied
  EXPECT_TRUE(s.ingest("v", batches[0])->duplicate);  // a retry of a stored batch needs no write
  store->fail_append = false;
  Outcome<IngestAck> retried = s.ingest("v", batches[1]);  // the client's retry goes through
  ASSERT_TRUE(retried.ok()) << retried.error().message;
  EXPECT_FALSE(retried->duplicate);
  EXPECT_EQ(s.getSession("v")->last_seq, 2u);
  EXPECT_EQ(store->counters().batches_written, 2u);
}

// The real store, with its creates held until two meet (or a bound passes)
// and its erases failing (a full disk): what a lost create race leaves behind.
class MeetingStore final : public SessionStore {
 public:
  explicit MeetingStore(std::unique_ptr<SqliteStore> inner) : inner_(std::move(inner)) {}
  Result<std::int64_t> createSession(const std::string& id, const std::string& spec, std::int64_t t) override {
    creates_.arrive();
    (void)creates_.waitFor(2, 1.0);
    return inner_->createSession(id, spec, t);
  }
  Status appendBatch(std::int64_t key, const StoredBatch& b) override { return inner_->appendBatch(key, b); }
  Status markEnded(std::int64_t key, std::int64_t t) override { return inner_->markEnded(key, t); }
  Status eraseSession(std::int64_t) override { return Status(StatusCode::kIoError, "disk full"); }
  Result<std::vector<StoredSession>> loadAll() override { return inner_->loadAll(); }
  Result<StoredSession> loadSession(std::int64_t key) override { return inner_->loadSession(key); }
  Result<std::size_t> pruneEndedBefore(std::int64_t t) override { return inner_->pruneEndedBefore(t); }
  Counters counters() const override { return inner_->counters(); }

 private:
  std::unique_ptr<SqliteStore> inner_;
  Gate creates_;
};

// Two creates of one vehicle at once: one wins, the other is a 409 that
// wrote nothing, so no second open row exists for recovery to prefer over
// the winner's (an erase of the loser's row can fail).
TEST(ServiceRecovery, ConcurrentCreatesOfOneVehicleStoreOneRow) {
  TempDir dir("race");
  ASSERT_FALSE(dir.path().empty());
  const sim::SimData d = sim::simulate(testing::urbanSim(5, 5.0));
  const std::vector<IngestBatch> batches = testing::makeBatches(d, 10);
  SessionSpec spec;
  spec.vehicle_id = "car";
  spec.options_json = io::estimatorOptionsToJson(testing::matchedOptions(d));
  const ServerConfig c = recoveryConfig();
  {
    Result<std::unique_ptr<SqliteStore>> st = SqliteStore::open(dir.path(), {SqliteStoreOptions::Sync::kNormal, 2.0});
    ASSERT_TRUE(st.ok()) << st.status().toString();
    Service s(c, nullptr, std::make_unique<MeetingStore>(std::move(st.value())));
    ASSERT_TRUE(s.recover().ok());
    Outcome<SessionInfo> first = makeError(ErrorKind::kInternal, "not run");
    Outcome<SessionInfo> second = makeError(ErrorKind::kInternal, "not run");
    std::thread t1([&] { first = s.createSession(spec); });
    std::thread t2([&] { second = s.createSession(spec); });
    t1.join();
    t2.join();
    ASSERT_NE(first.ok(), second.ok());
    EXPECT_EQ((first.ok() ? second : first).error().kind, ErrorKind::kConflict);
    ASSERT_TRUE(s.ingest("car", batches[0]).ok());
  }
  {
    Result<std::unique_ptr<SqliteStore>> st = SqliteStore::open(dir.path());
    ASSERT_TRUE(st.ok()) << st.status().toString();
    Result<std::vector<StoredSession>> rows = st.value()->loadAll();
    ASSERT_TRUE(rows.ok());
    EXPECT_EQ(rows->size(), 1u);
  }
  std::unique_ptr<Service> s = openService(dir.path(), c);
  ASSERT_TRUE(s);
  Outcome<SessionInfo> info = s->getSession("car");
  ASSERT_TRUE(info.ok()) << info.error().message;
  EXPECT_EQ(info->last_seq, batches[0].seq);  // the winner's batch
}

}  // namespace
}  // namespace rtfgo::server

// The transport-independent service: sessions, idempotent ingest, reorder
// window, validation errors, overload (429/503), idle timeout, and a full
// simulated stream giving the in-process estimator's smoothed trajectory.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <future>
#include <limits>
#include <mutex>
#include <thread>
#include <cstdlib>

#include "rtfgo/io/config_json.h"
#include "server/service.h"
#include "server/test_support.h"
#include "tests/support/wait.h"

namespace rtfgo::server {
namespace {

using rtfgo::test::waitFor;

using testing::makeBatches;
using testing::matchedOptions;
using testing::urbanSim;

ServerConfig testConfig() {
  ServerConfig c;
  c.workers = 2;
  c.late_tolerance_s = 0.0;
  return c;
}

SessionSpec spec(const std::string& id, const EstimatorOptions* o = nullptr) {
  SessionSpec s;
  s.vehicle_id = id;
  if (o != nullptr) s.options_json = io::estimatorOptionsToJson(*o);
  return s;
}

TEST(ServerConfigJson, ShippedFileRoundTripAndErrors) {
  const char* env = std::getenv("RTFGO_SOURCE_DIR");
  const std::string file = __FILE__;
  const std::string root = env != nullptr ? env : file.substr(0, file.rfind("/tests/"));
  Result<ServerConfig> shipped = loadServerConfig(root + "/config/server.json");
  ASSERT_TRUE(shipped.ok()) << shipped.status().toString();
  EXPECT_EQ(shipped->http_host, "127.0.0.1");  // loopback by default
  EXPECT_EQ(shipped->dds_interface, "lo");
  ServerConfig c;
  c.max_sessions = 7;
  c.auth_token = "t";
  c.late_tolerance_s = 0.25;
  c.estimator.lag_s = 3.0;
  Result<ServerConfig> back = parseServerConfig(serverConfigToJson(c, /*redact_secrets=*/false));
  ASSERT_TRUE(back.ok()) << back.status().toString();
  EXPECT_EQ(back->max_sessions, 7u);
  EXPECT_EQ(back->auth_token, "t");
  EXPECT_DOUBLE_EQ(back->late_tolerance_s, 0.25);
  EXPECT_DOUBLE_EQ(back->estimator.lag_s, 3.0);
  EXPECT_EQ(serverConfigToJson(c).find("\"t\""), std::string::npos);  // redacted by default
  EXPECT_NE(parseServerConfig(R"({"max_sesions": 3})").status().message().find("max_sesions"), std::string::npos);
  EXPECT_NE(parseServerConfig(R"({"http_port": "80"})").status().message().find("http_port"), std::string::npos);
  EXPECT_FALSE(parseServerConfig(R"({"late_tolerance_s": -1})").ok());
  EXPECT_FALSE(parseServerConfig(R"({"estimator": {"lag_s": 500}})").ok());  // > max_lag_s
  EXPECT_FALSE(parseServerConfig(R"({"estimator": {"robust_window_s": 500}})").ok());  // > max_lag_s
  EXPECT_FALSE(parseServerConfig("[1]").ok());
}

TEST(ServerService, CreateListGetDelete) {
  Service svc(testConfig(), nullptr);
  ASSERT_TRUE(svc.createSession(spec("car-1")).ok());
  ASSERT_TRUE(svc.createSession(spec("car-2")).ok());
  Outcome<SessionInfo> dup = svc.createSession(spec("car-1"));
  ASSERT_FALSE(dup.ok());
  EXPECT_EQ(httpStatus(dup.error().kind), 409);
  Outcome<SessionInfo> bad = svc.createSession(spec("bad id/with slash"));
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(httpStatus(bad.error().kind), 422);
  EXPECT_EQ(bad.error().field, "vehicle_id");
  EXPECT_EQ(svc.listSessions().size(), 2u);
  EXPECT_TRUE(svc.getSession("car-2").ok());
  EXPECT_EQ(httpStatus(svc.getSession("nope").error().kind), 404);
  ASSERT_TRUE(svc.deleteSession("car-1").ok());
  EXPECT_EQ(httpStatus(svc.deleteSession("car-1").error().kind), 404);
  EXPECT_EQ(svc.listSessions().size(), 1u);
}

TEST(ServerService, OptionOverridesValidated) {
  ServerConfig c = testConfig();
  c.max_lag_s = 20.0;
  Service svc(c, nullptr);
  SessionSpec s = spec("v");
  s.options_json = R"({"lag_s": 30.0})";
  EXPECT_EQ(svc.createSession(s).error().field, "options.lag_s");
  s.options_json = R"({"imu": {"gyro_whte": 1}})";
  EXPECT_EQ(httpStatus(svc.createSession(s).error().kind), 422);
  s.options_json = R"({"lag_s": 8.0, "robust_window_s": 30.0})";  // the robust window is bounded too
  EXPECT_EQ(svc.createSession(s).error().field, "options.robust_window_s");
  s.options_json = R"({"smoothing_latency": 3, "lag_s": 8.0, "robust_window_s": 15.0})";
  Outcome<SessionInfo> ok = svc.createSession(s);
  ASSERT_TRUE(ok.ok());
  EXPECT_EQ(ok->tau, 3);
  EXPECT_DOUBLE_EQ(ok->lag_s, 8.0);
}

TEST(ServerService, RetryIsAcknowledgedNotAppliedTwice) {
  const sim::SimData d = sim::simulate(urbanSim(1, 5.0));
  ServerConfig cfg = testConfig();
  cfg.idempotency_window = 4;
  Service svc(cfg, nullptr);
  ASSERT_TRUE(svc.createSession(spec("v")).ok());
  std::vector<IngestBatch> batches = makeBatches(d, 10);
  Outcome<IngestAck> a1 = svc.ingest("v", batches[0]);
  ASSERT_TRUE(a1.ok());
  EXPECT_FALSE(a1->duplicate);
  EXPECT_EQ(a1->imu_accepted, 10u);
  Outcome<IngestAck> a2 = svc.ingest("v", batches[0]);  // the same batch again (a retry)
  ASSERT_TRUE(a2.ok());
  EXPECT_TRUE(a2->duplicate);
  EXPECT_EQ(a2->imu_accepted, 10u);
  Outcome<SessionInfo> info = svc.getSession("v");
  EXPECT_EQ(info->imu_accepted, 10u);  // not 20
  EXPECT_EQ(info->batches, 1u);
  // Same seq, other content: a conflict.
  IngestBatch other = batches[1];
  other.seq = 1;
  Outcome<IngestAck> c = svc.ingest("v", other);
  ASSERT_FALSE(c.ok());
  EXPECT_EQ(httpStatus(c.error().kind), 409);
  EXPECT_EQ(c.error().field, "seq");
  // Gaps up to the idempotency window (4 here) are allowed; a seq older than
  // the window is a conflict.
  IngestBatch b5 = batches[1];
  b5.seq = 5;
  ASSERT_TRUE(svc.ingest("v", b5).ok());
  IngestBatch b9 = batches[3];
  b9.seq = 9;
  ASSERT_TRUE(svc.ingest("v", b9).ok());
  IngestBatch b2 = batches[2];
  b2.seq = 2;
  EXPECT_EQ(httpStatus(svc.ingest("v", b2).error().kind), 409);
  EXPECT_EQ(svc.getSession("v")->imu_accepted, 30u);
  EXPECT_TRUE(svc.ingest("v", b9)->duplicate);
}

// The server-wide budget of stored estimates: three vehicles under a budget of 60
// points keep about a third each (the per-session cap alone would allow 36000 x 2),
// newest kept, and the total never exceeds the budget by more than a point per session.
TEST(ServerService, TrajectoryBudgetCapsStoredEstimatesOverAllSessions) {
  const sim::SimData d = sim::simulate(urbanSim(2, 20.0));
  ServerConfig cfg = testConfig();
  cfg.max_trajectory_points_total = 60;
  Service svc(cfg, nullptr);
  const std::vector<IngestBatch> batches = makeBatches(d, 10);
  for (const char* id : {"a", "b", "c"}) ASSERT_TRUE(svc.createSession(spec(id)).ok());
  for (const IngestBatch& b : batches) {
    for (const char* id : {"a", "b", "c"}) ASSERT_TRUE(svc.ingest(id, b).ok());
  }
  std::size_t total = 0;
  for (const char* id : {"a", "b", "c"}) {
    auto rt = svc.trajectory(id, TrajectoryKind::kRealtime, std::numeric_limits<TimeNs>::min(),
                             std::numeric_limits<TimeNs>::max());
    auto sm = svc.trajectory(id, TrajectoryKind::kSmoothed, std::numeric_limits<TimeNs>::min(),
                             std::numeric_limits<TimeNs>::max());
    ASSERT_TRUE(rt.ok() && sm.ok());
    ASSERT_FALSE(rt->empty());
    EXPECT_LE(rt->size() + sm->size(), 21u) << id;  // fair share 60 / 3 (+1 just stored)
    EXPECT_GE(rt->size() + sm->size(), 10u) << id;
    // The newest estimates are the ones kept.
    EXPECT_GE(rt->back().estimate.t_ns, batches.back().imu.back().t_ns - kNsPerS) << id;
    total += rt->size() + sm->size();
  }
  EXPECT_LE(total, 63u);
  EXPECT_NE(svc.metricsText().find("rtfgo_trajectory_points "), std::string::npos);
  // Closing a session returns its share to the budget.
  ASSERT_TRUE(svc.deleteSession("a").ok());
}

TEST(ServerService, LateBatchMergedWithinToleranceOlderRejected) {
  const sim::SimData d = sim::simulate(urbanSim(2, 5.0));
  ServerConfig c = testConfig();
  c.late_tolerance_s = 0.15;
  Service svc(c, nullptr);
  ASSERT_TRUE(svc.createSession(spec("v")).ok());
  std::vector<IngestBatch> b = makeBatches(d, 10);  // 0.1 s each
  ASSERT_TRUE(svc.ingest("v", b[0]).ok());
  ASSERT_TRUE(svc.ingest("v", b[2]).ok());  // b[1] arrives late, by one batch
  Outcome<IngestAck> late = svc.ingest("v", b[1]);
  ASSERT_TRUE(late.ok());
  EXPECT_EQ(late->imu_accepted, 10u);
  EXPECT_TRUE(late->rejected.empty());
  for (std::size_t k = 3; k < 8; ++k) ASSERT_TRUE(svc.ingest("v", b[k]).ok());
  // Now b[3]'s data lies behind the merge horizon: a re-sent copy under a new seq is rejected per sample.
  IngestBatch old = b[3];
  old.seq = 100;
  Outcome<IngestAck> r = svc.ingest("v", old);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->imu_accepted, 0u);
  ASSERT_EQ(r->rejected.size(), 10u);
  EXPECT_EQ(r->rejected[4].index, 4u);
  EXPECT_NE(r->rejected[4].reason.find("late"), std::string::npos);
  EXPECT_EQ(svc.getSession("v")->imu_accepted, 80u);
}

TEST(ServerService, InvalidValuesAre422AndTooLargeIs413) {
  const sim::SimData d = sim::simulate(urbanSim(3, 2.0));
  ServerConfig c = testConfig();
  c.max_batch_samples = 50;
  c.max_queued_samples = 100;
  Service svc(c, nullptr);
  ASSERT_TRUE(svc.createSession(spec("v")).ok());
  IngestBatch b = makeBatches(d, 20)[0];
  IngestBatch nan = b;
  nan.imu[3].f_b.x() = std::numeric_limits<double>::quiet_NaN();
  Outcome<IngestAck> e1 = svc.ingest("v", nan);
  EXPECT_EQ(httpStatus(e1.error().kind), 422);
  EXPECT_EQ(e1.error().field, "imu[3].f_b");
  IngestBatch back = b;
  back.imu[5].t_ns = back.imu[4].t_ns - 1;
  EXPECT_EQ(svc.ingest("v", back).error().field, "imu[5].t_ns");
  IngestBatch sigma = b;
  GnssFix f = d.gnss[0];
  f.cov_enu_m2(1, 1) = 0.0;
  sigma.gnss = {f};
  EXPECT_EQ(httpStatus(svc.ingest("v", sigma).error().kind), 422);
  IngestBatch zero = b;
  zero.seq = 0;
  EXPECT_EQ(svc.ingest("v", zero).error().field, "seq");
  IngestBatch big = makeBatches(d, 60)[0];
  EXPECT_EQ(httpStatus(svc.ingest("v", big).error().kind), 413);
  EXPECT_EQ(httpStatus(svc.ingest("ghost", b).error().kind), 404);
  // None of these consumed the sequence number.
  EXPECT_TRUE(svc.ingest("v", b).ok());
  EXPECT_FALSE(svc.ingest("v", b)->rejected.size());
}

// A gate that holds the worker inside a callback (which runs on the worker).
struct Gate {
  std::mutex mu;
  std::condition_variable cv;
  bool open = false, entered = false;
  void enterAndWait() {
    std::unique_lock<std::mutex> l(mu);
    entered = true;
    cv.notify_all();
    cv.wait(l, [&] { return open; });
  }
  void waitEntered() {
    std::unique_lock<std::mutex> l(mu);
    cv.wait(l, [&] { return entered; });
  }
  void release() {
    std::lock_guard<std::mutex> l(mu);
    open = true;
    cv.notify_all();
  }
};

TEST(ServerService, OverloadGives429PerSessionAnd503PerWorker) {
  const sim::SimData d = sim::simulate(urbanSim(4, 3.0));
  ServerConfig c = testConfig();
  c.workers = 1;
  c.max_batch_samples = 11;   // the first batch has 10 IMU samples + 1 fix
  c.max_queued_samples = 22;  // two batches may wait per session
  c.max_queued_tasks = 3;
  Service svc(c, nullptr);
  ASSERT_TRUE(svc.createSession(spec("a")).ok());
  ASSERT_TRUE(svc.createSession(spec("b")).ok());
  std::vector<IngestBatch> b = makeBatches(d, 10);
  Gate gate;
  std::promise<void> first_done;
  svc.ingestAsync("a", b[0], [&](const Outcome<IngestAck>&) {
    gate.enterAndWait();
    first_done.set_value();
  });
  gate.waitEntered();  // the only worker is now busy
  std::atomic<int> ok{0};
  auto count = [&](const Outcome<IngestAck>& a) { ok += a.ok() ? 1 : 0; };
  svc.ingestAsync("a", b[1], count);
  svc.ingestAsync("a", b[2], count);
  Outcome<IngestAck> r429 = Outcome<IngestAck>(makeError(ErrorKind::kInternal, ""));
  svc.ingestAsync("a", b[3], [&](const Outcome<IngestAck>& a) { r429 = a; });
  EXPECT_EQ(httpStatus(r429.error().kind), 429);
  svc.ingestAsync("b", b[0], count);  // third task on the worker queue
  Outcome<IngestAck> r503 = Outcome<IngestAck>(makeError(ErrorKind::kInternal, ""));
  svc.ingestAsync("b", b[1], [&](const Outcome<IngestAck>& a) { r503 = a; });
  EXPECT_EQ(httpStatus(r503.error().kind), 503);
  gate.release();
  first_done.get_future().wait();
  // Everything accepted into a queue is processed. (Each read waits for its
  // own session's queue only: sessions are not FIFO across each other.)
  EXPECT_EQ(svc.getSession("a")->imu_accepted, 30u);
  EXPECT_EQ(svc.getSession("b")->imu_accepted, 10u);
  EXPECT_EQ(ok.load(), 3);
}

TEST(ServerService, IdleSessionsAreClosed) {
  ServerConfig c = testConfig();
  c.idle_timeout_s = 0.2;
  Service svc(c, nullptr);
  ASSERT_TRUE(svc.createSession(spec("idle")).ok());
  SessionSpec keep = spec("keep");
  keep.idle_timeout_s = 100.0;
  ASSERT_TRUE(svc.createSession(keep).ok());
  EXPECT_TRUE(waitFor([&] { return svc.listSessions().size() <= 1; }, 10.0));
  const std::vector<SessionInfo> left = svc.listSessions();
  ASSERT_EQ(left.size(), 1u);
  EXPECT_EQ(left[0].vehicle_id, "keep");
  EXPECT_EQ(svc.metrics().sessions_idle_closed.load(), 1u);
}

TEST(ServerService, CreateOnFirstData) {
  const sim::SimData d = sim::simulate(urbanSim(5, 1.0));
  ServerConfig c = testConfig();
  c.create_on_first_data = true;
  Service svc(c, nullptr);
  ASSERT_TRUE(svc.ingest("auto-1", makeBatches(d, 10)[0]).ok());
  EXPECT_TRUE(svc.getSession("auto-1").ok());
}

void expectSameTrajectory(const std::vector<Estimate>& ref, const std::vector<EstimateOut>& got) {
  ASSERT_EQ(ref.size(), got.size());
  ASSERT_GT(ref.size(), 10u);
  for (std::size_t i = 0; i < ref.size(); ++i) {
    EXPECT_EQ(ref[i].t_ns, got[i].estimate.t_ns);
    EXPECT_LT((ref[i].p_w_b - got[i].estimate.p_w_b).norm(), 1e-6) << i;  // round-off level
    EXPECT_LT(ref[i].q_w_b.angularDistance(got[i].estimate.q_w_b), 1e-8) << i;
  }
}

// A full stream through the service = the in-process estimator (rtfgo-replay's
// feeding order), for several concurrent sessions on 2 workers: sessions are
// independent and nothing is lost or reordered.
TEST(ServerService, ConcurrentStreamsMatchInProcessEstimator) {
  constexpr int kSessions = 3;
  std::vector<sim::SimData> data;
  for (int k = 0; k < kSessions; ++k) data.push_back(sim::simulate(urbanSim(20 + k, 40.0)));
  ServerConfig c = testConfig();
  c.late_tolerance_s = 0.05;  // the reorder window must not change the result
  Service svc(c, nullptr);
  for (int k = 0; k < kSessions; ++k) {
    const EstimatorOptions o = matchedOptions(data[k]);
    ASSERT_TRUE(svc.createSession(spec("veh-" + std::to_string(k), &o)).ok());
  }
  std::vector<std::thread> clients;
  std::atomic<int> failures{0};
  for (int k = 0; k < kSessions; ++k) {
    clients.emplace_back([&, k] {
      std::vector<IngestBatch> batches = makeBatches(data[k], 10);
      batches.back().end_of_stream = true;
      for (IngestBatch& b : batches) {
        Outcome<IngestAck> a = svc.ingest("veh-" + std::to_string(k), b);
        if (!a.ok() || !a->rejected.empty()) ++failures;
      }
    });
  }
  for (std::thread& t : clients) t.join();
  EXPECT_EQ(failures.load(), 0);
  for (int k = 0; k < kSessions; ++k) {
    const std::vector<Estimate> ref = testing::referenceSmoothed(data[k], matchedOptions(data[k]));
    Outcome<std::vector<EstimateOut>> got =
        svc.trajectory("veh-" + std::to_string(k), TrajectoryKind::kSmoothed, std::numeric_limits<TimeNs>::min(),
                       std::numeric_limits<TimeNs>::max());
    ASSERT_TRUE(got.ok());
    expectSameTrajectory(ref, got.value());
  }
}

}  // namespace
}  // namespace rtfgo::server

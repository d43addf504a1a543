// rtfgo::Client::subscribe over HTTP (polling at ClientOptions::poll_rate_hz)
// against an in-process server: every smoothed state delivered once and in
// order while a simulated stream is sent, current estimates delivered as their
// time advances, a subscription made before its session exists, unsubscribe
// (also from inside the callback) stopping the calls, shutdown.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <thread>

#include "rtfgo/client.h"
#include "rtfgo/io/config_json.h"
#include "server/test_http_server.h"
#include "server/test_support.h"
#include "tests/support/wait.h"

namespace rtfgo {
namespace {

namespace st = server::testing;

server::ServerConfig config() { return st::httpTestConfig(8); }

using test::waitFor;

ClientOptions polling() {
  ClientOptions o;
  o.poll_rate_hz = 50.0;
  return o;
}

TEST(ClientSubscribe, PollingDeliversEverySmoothedStateOnceAndCurrentAsTimeAdvances) {
  st::LoopbackHttpServer f(config());
  const sim::SimData d = sim::simulate(st::urbanSim(61, 30.0));
  const EstimatorOptions o = st::matchedOptions(d);
  Client c(f.url(), polling());
  std::mutex mu;
  std::vector<Estimate> smoothed, current;
  // Subscribed before the session exists: the 404s are polled through.
  Result<SubscriptionId> s = c.subscribe("p", EstimateKind::kSmoothed, [&](const std::string& vid, const Estimate& e) {
    EXPECT_EQ(vid, "p");
    std::lock_guard<std::mutex> l(mu);
    smoothed.push_back(e);
  });
  Result<SubscriptionId> k = c.subscribe("p", EstimateKind::kCurrent, [&](const std::string&, const Estimate& e) {
    std::lock_guard<std::mutex> l(mu);
    current.push_back(e);
  });
  ASSERT_TRUE(s.ok() && k.ok());
  EXPECT_NE(s.value(), k.value());
  std::this_thread::sleep_for(std::chrono::milliseconds(60));
  ASSERT_TRUE(c.createSession("p", io::estimatorOptionsToJson(o)).ok());
  for (const server::IngestBatch& b : st::makeBatches(d, 10)) {
    ASSERT_TRUE(c.sendMeasurements("p", b.imu, b.gnss).ok());
    std::this_thread::sleep_for(std::chrono::microseconds(300));  // let a few polls interleave
  }
  ASSERT_TRUE(c.finish("p").ok());
  const std::vector<Estimate> ref = st::referenceSmoothed(d, o);
  ASSERT_GT(ref.size(), 10u);
  EXPECT_TRUE(waitFor([&] { std::lock_guard<std::mutex> l(mu); return smoothed.size() >= ref.size(); }, 10.0));
  ASSERT_TRUE(c.unsubscribe(s.value()).ok());
  ASSERT_TRUE(c.unsubscribe(k.value()).ok());
  std::lock_guard<std::mutex> l(mu);
  ASSERT_EQ(smoothed.size(), ref.size());
  for (std::size_t i = 0; i < ref.size(); ++i) {
    EXPECT_EQ(smoothed[i].t_ns, ref[i].t_ns) << i;
    EXPECT_EQ(smoothed[i].kind, EstimateKind::kSmoothed) << i;
    // 1e-6 m: runs of the server differ by ~1e-9 m (seen in server_dds_test too)
    EXPECT_LT((smoothed[i].p_w_b - ref[i].p_w_b).norm(), 1e-6) << i;
  }
  ASSERT_GE(current.size(), 2u);
  for (std::size_t i = 1; i < current.size(); ++i) EXPECT_GT(current[i].t_ns, current[i - 1].t_ns) << i;
}

TEST(ClientSubscribe, UnsubscribeStopsTheCallsAlsoFromInsideTheCallback) {
  st::LoopbackHttpServer f(config());
  const sim::SimData d = sim::simulate(st::urbanSim(62, 12.0));
  Client c(f.url(), polling());
  ASSERT_TRUE(c.createSession("u", io::estimatorOptionsToJson(st::matchedOptions(d))).ok());
  const std::vector<server::IngestBatch> batches = st::makeBatches(d, 10);
  std::size_t next = 0;
  auto sendSome = [&](std::size_t n) {
    for (std::size_t i = 0; i < n && next < batches.size(); ++i, ++next) {
      ASSERT_TRUE(c.sendMeasurements("u", batches[next].imu, batches[next].gnss).ok());
    }
  };
  std::atomic<int> outer{0}, self{0};
  SubscriptionId self_id = 0;
  std::mutex id_mu;
  std::unique_lock<std::mutex> id_lock(id_mu);  // the callback waits until self_id is known
  Result<SubscriptionId> a = c.subscribe("u", EstimateKind::kCurrent, [&](const std::string&, const Estimate&) { ++outer; });
  Result<SubscriptionId> b = c.subscribe("u", EstimateKind::kCurrent, [&](const std::string&, const Estimate&) {
    ++self;
    std::lock_guard<std::mutex> l(id_mu);
    EXPECT_TRUE(c.unsubscribe(self_id).ok());  // re-entrant: no deadlock
  });
  ASSERT_TRUE(a.ok() && b.ok());
  self_id = b.value();
  id_lock.unlock();
  sendSome(20);
  ASSERT_TRUE(waitFor([&] { return outer.load() > 0 && self.load() > 0; }, 10.0));
  ASSERT_TRUE(c.unsubscribe(a.value()).ok());
  const int outer_then = outer.load();
  sendSome(40);  // the current estimate advances; nobody is subscribed
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // ~10 polling periods
  EXPECT_EQ(outer.load(), outer_then);
  EXPECT_EQ(self.load(), 1);
  EXPECT_EQ(c.unsubscribe(a.value()).code(), StatusCode::kNotFound);
  EXPECT_EQ(c.subscribe("u", EstimateKind::kFinal, [](const std::string&, const Estimate&) {}).status().code(),
            StatusCode::kInvalidArgument);
  c.shutdown();
  c.shutdown();  // idempotent
  EXPECT_EQ(c.estimate("u").status().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(c.subscribe("u", EstimateKind::kCurrent, [](const std::string&, const Estimate&) {}).status().code(),
            StatusCode::kFailedPrecondition);
}

}  // namespace
}  // namespace rtfgo

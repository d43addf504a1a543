// rtfgo::BufferedSender over HTTP against an in-process server: batches go
// out when full (max_batch_samples) or when their first sample has waited
// 1 / flush_rate_hz (never earlier), each with the next sequence number; a
// sample-by-sample simulated stream gives the in-process estimator's
// trajectory; errors come back as values (a timer flush's at the next call).
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "rtfgo/buffered_sender.h"
#include "rtfgo/client.h"
#include "rtfgo/io/config_json.h"
#include "server/test_http_server.h"
#include "server/test_support.h"
#include "tests/support/wait.h"

namespace rtfgo {
namespace {

using rtfgo::test::waitFor;

namespace st = server::testing;

server::ServerConfig config() { return st::httpTestConfig(4); }

ImuSample imuAt(int i) {
  ImuSample s;
  s.t_ns = secondsToNs(1000.0) + i * 10'000'000LL;
  s.f_b = Eigen::Vector3d(0.0, 0.0, 9.8);
  return s;
}

server::SessionInfo info(st::LoopbackHttpServer& f, const std::string& id) { return f.svc.getSession(id).value(); }

TEST(ClientBatching, FullBatchesGoOutAtOnceEachWithTheNextSeq) {
  st::LoopbackHttpServer f(config());
  Client c(f.url());
  ASSERT_TRUE(c.createSession("b").ok());
  BufferedSenderOptions o;
  o.flush_rate_hz = 0.0;  // size and explicit flushes only
  o.max_batch_samples = 10;
  BufferedSender s(c, "b", o);
  for (int i = 0; i < 25; ++i) ASSERT_TRUE(s.addImu(imuAt(i)).ok());
  BufferedSenderStats st1 = s.stats();
  EXPECT_EQ(st1.batches_sent, 2u);
  EXPECT_EQ(st1.size_flushes, 2u);
  EXPECT_EQ(st1.samples_sent, 20u);
  EXPECT_EQ(st1.buffered, 5u);
  EXPECT_EQ(info(f, "b").batches, 2u);
  EXPECT_EQ(info(f, "b").last_seq, 2u);
  EXPECT_EQ(info(f, "b").imu_accepted, 20u);
  ASSERT_TRUE(s.flush().ok());
  ASSERT_TRUE(s.flush().ok());  // empty: nothing sent
  EXPECT_EQ(s.stats().batches_sent, 3u);
  EXPECT_EQ(s.stats().buffered, 0u);
  EXPECT_EQ(info(f, "b").imu_accepted, 25u);
  Result<IngestReply> end = s.finish();
  ASSERT_TRUE(end.ok()) << end.status().toString();
  EXPECT_TRUE(end->finished);
  EXPECT_EQ(end->seq, 4u);
  EXPECT_TRUE(info(f, "b").finished);
  EXPECT_EQ(s.stats().errors, 0u);
}

TEST(ClientBatching, TimerSendsABatchOnceItsFirstSampleWaitedThePeriod) {
  st::LoopbackHttpServer f(config());
  Client c(f.url());
  ASSERT_TRUE(c.createSession("t").ok());
  BufferedSenderOptions o;
  o.flush_rate_hz = 4.0;  // 250 ms
  o.max_batch_samples = 1000000;
  BufferedSender s(c, "t", o);
  for (int round = 0; round < 2; ++round) {
    const auto t0 = std::chrono::steady_clock::now();
    ASSERT_TRUE(s.addImu(imuAt(2 * round)).ok());
    ASSERT_TRUE(s.addImu(imuAt(2 * round + 1)).ok());
    ASSERT_TRUE(waitFor([&] { return s.stats().batches_sent >= static_cast<std::uint64_t>(round + 1); }, 10.0));
    const double waited_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ASSERT_EQ(s.stats().batches_sent, static_cast<std::uint64_t>(round + 1));
    EXPECT_GE(waited_s, 0.25);  // never before the period
    EXPECT_LT(waited_s, 10.0);
  }
  EXPECT_EQ(s.stats().timer_flushes, 2u);
  EXPECT_EQ(s.stats().samples_sent, 4u);
  EXPECT_EQ(info(f, "t").last_seq, 2u);
  EXPECT_EQ(info(f, "t").imu_accepted, 4u);
}

TEST(ClientBatching, SampleBySampleStreamGivesTheInProcessTrajectory) {
  st::LoopbackHttpServer f(config());
  const sim::SimData d = sim::simulate(st::urbanSim(51, 30.0));
  const EstimatorOptions eo = st::matchedOptions(d);
  Client c(f.url());
  ASSERT_TRUE(c.createSession("s", io::estimatorOptionsToJson(eo)).ok());
  BufferedSenderOptions o;
  o.flush_rate_hz = 20.0;
  o.max_batch_samples = 16;
  BufferedSender s(c, "s", o);
  std::size_t g = 0;
  for (const ImuSample& imu : d.imu) {  // rtfgo-replay's order
    ASSERT_TRUE(s.addImu(imu).ok());
    for (; g < d.gnss.size() && d.gnss[g].t_ns <= imu.t_ns; ++g) ASSERT_TRUE(s.addGnss(d.gnss[g]).ok());
  }
  Result<IngestReply> end = s.finish();
  ASSERT_TRUE(end.ok()) << end.status().toString();
  const BufferedSenderStats stats = s.stats();
  EXPECT_EQ(stats.samples_sent, d.imu.size() + d.gnss.size());
  EXPECT_EQ(stats.errors, 0u);
  EXPECT_EQ(info(f, "s").last_seq, stats.batches_sent);
  EXPECT_EQ(info(f, "s").imu_accepted, d.imu.size());
  const std::vector<Estimate> ref = st::referenceSmoothed(d, eo);
  Result<std::vector<Estimate>> got = c.trajectory("s", TrajectoryKind::kSmoothed);
  ASSERT_TRUE(got.ok());
  ASSERT_GT(ref.size(), 10u);
  ASSERT_EQ(got->size(), ref.size());
  for (std::size_t i = 0; i < ref.size(); ++i) {
    EXPECT_EQ(got.value()[i].t_ns, ref[i].t_ns) << i;
    // 1e-6 m: runs of the server differ by ~1e-9 m (seen in server_dds_test too)
    EXPECT_LT((got.value()[i].p_w_b - ref[i].p_w_b).norm(), 1e-6) << i;
  }
}

TEST(ClientBatching, ErrorsComeBackAsValues) {
  st::LoopbackHttpServer f(config());
  Client c(f.url());
  BufferedSenderOptions o;
  o.flush_rate_hz = 0.0;
  o.max_batch_samples = 1;
  BufferedSender s(c, "missing", o);  // no such session
  const Status e = s.addImu(imuAt(0));
  EXPECT_EQ(e.code(), StatusCode::kNotFound) << e.toString();
  EXPECT_EQ(s.stats().errors, 1u);

  BufferedSenderOptions timed;
  timed.flush_rate_hz = 50.0;
  BufferedSender t(c, "missing", timed);
  ASSERT_TRUE(t.addImu(imuAt(0)).ok());  // buffered
  ASSERT_TRUE(waitFor([&] { return t.stats().errors > 0; }, 10.0));
  ASSERT_EQ(t.stats().errors, 1u);
  EXPECT_EQ(t.addImu(imuAt(1)).code(), StatusCode::kNotFound);  // the timer flush's error
}

}  // namespace
}  // namespace rtfgo

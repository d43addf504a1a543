// rtfgo::Client over DDS ("dds://DOMAIN") against an in-process server with
// its DDS and HTTP adapters, inside a private network namespace (skipped when
// unshare(CLONE_NEWNET) is not permitted): sessions created and deleted over
// DDS, a simulated stream sent over DDS and over HTTP giving the same smoothed
// trajectory (and the in-process estimator's), estimates subscribed natively,
// errors with the server's message, and acks that come "too late" re-sent with
// the same sequence number and not applied twice.
#include <gtest/gtest.h>
#include <net/if.h>
#include <sched.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <mutex>
#include <thread>

#include "proto/dds_wire.h"
#include "rtfgo/client.h"
#include "rtfgo/io/config_json.h"
#include "server/dds_adapter.h"
#include "server/test_http_server.h"
#include "server/test_support.h"
#include "tests/support/netns.h"
#include "tests/support/wait.h"

namespace rtfgo {
namespace {

namespace st = server::testing;

int testDomain() { return 10 + static_cast<int>(getpid() % 100); }

// A Service with HTTP (port 0) and DDS adapters; sessions are created explicitly.
struct DdsServer : st::LoopbackDdsServer {
  explicit DdsServer(int domain) : st::LoopbackDdsServer(config(domain)) {}
  static server::ServerConfig config(int domain) {
    server::ServerConfig c = st::ddsTestConfig(domain);
    c.create_on_first_data = false;
    return c;
  }
};

ClientOptions ddsOptions() {
  ClientOptions o;
  o.max_attempts = 6;
  o.backoff_initial_s = 0.01;
  o.dds_reply_timeout_s = 2.0;
  return o;
}

// d in 10-sample mixed batches, then finish; counts failures.
int streamThrough(Client& c, const std::string& id, const sim::SimData& d) {
  int errors = 0;
  for (const server::IngestBatch& b : st::makeBatches(d, 10)) {
    Result<IngestReply> a = c.sendMeasurements(id, b.imu, b.gnss);
    if (!a.ok() || a->rejected != 0) ++errors;
  }
  Result<IngestReply> end = c.finish(id);
  if (!end.ok() || !end->finished) ++errors;
  return errors;
}

// tol: 1e-9 for one session read two ways; looser (1e-6 m) between runs, whose
// IMU/GNSS topics may be grouped differently by the server's reorder window.
void expectSame(const std::vector<Estimate>& ref, const std::vector<Estimate>& got, const char* what,
                double tol = 1e-9) {
  ASSERT_EQ(ref.size(), got.size()) << what;
  for (std::size_t i = 0; i < ref.size(); ++i) {
    EXPECT_EQ(got[i].t_ns, ref[i].t_ns) << what << " " << i;
    EXPECT_EQ(got[i].status, ref[i].status) << what << " " << i;
    EXPECT_LT((got[i].p_w_b - ref[i].p_w_b).norm(), tol) << what << " " << i;
    EXPECT_LT((got[i].v_w - ref[i].v_w).norm(), tol) << what << " " << i;
    EXPECT_LT(got[i].q_w_b.angularDistance(ref[i].q_w_b), tol) << what << " " << i;
    EXPECT_NEAR(std::sqrt(got[i].cov_p_m2(0, 0)), std::sqrt(ref[i].cov_p_m2(0, 0)), tol) << what << " " << i;
    // Biases and the full covariances (cross terms too), whichever transport carried them.
    EXPECT_LT((got[i].b_a - ref[i].b_a).norm(), tol) << what << " " << i;
    EXPECT_LT((got[i].b_g - ref[i].b_g).norm(), tol) << what << " " << i;
    EXPECT_LT((got[i].cov_p_m2 - ref[i].cov_p_m2).cwiseAbs().maxCoeff(), tol) << what << " " << i;
    EXPECT_LT((got[i].cov_v_m2ps2 - ref[i].cov_v_m2ps2).cwiseAbs().maxCoeff(), tol) << what << " " << i;
    EXPECT_LT((got[i].cov_theta_rad2 - ref[i].cov_theta_rad2).cwiseAbs().maxCoeff(), tol) << what << " " << i;
    EXPECT_EQ(got[i].gnss_quality, ref[i].gnss_quality) << what << " " << i;
    // Integrity arrives as the estimator made it, whichever transport carried it.
    EXPECT_EQ(got[i].integrity.degraded, ref[i].integrity.degraded) << what << " " << i;
    EXPECT_NEAR(got[i].integrity.protection_h_m, ref[i].integrity.protection_h_m, tol) << what << " " << i;
    EXPECT_NEAR(got[i].integrity.protection_v_m, ref[i].integrity.protection_v_m, tol) << what << " " << i;
    if (ref[i].status == EstimateStatus::kFused) {
      EXPECT_GT(ref[i].integrity.protection_h_m, 0.0) << what << " " << i;
    }
  }
}

using test::waitFor;

// The IDL estimate carries integrity both ways (no network needed): a degraded
// estimate stays degraded with its protection levels, and a message without the
// field (an older peer: all zero) reads as nominal.
TEST(ClientDds, EstimateWireCarriesIntegrity) {
  Estimate e;
  e.status = EstimateStatus::kFused;
  e.cov_p_m2 = Eigen::Vector3d(4.0, 1.0, 9.0).asDiagonal();
  e.integrity.degraded = true;
  e.integrity.protection_h_m = 12.0;
  e.integrity.protection_v_m = 15.99;
  const rtfgo_dds_Estimate m = dds_wire::toDds(e, "v", 7);
  EXPECT_STREQ(m.integrity, "degraded");
  const Estimate back = dds_wire::fromDds(m);
  EXPECT_TRUE(back.integrity.degraded);
  EXPECT_DOUBLE_EQ(back.integrity.protection_h_m, 12.0);
  EXPECT_DOUBLE_EQ(back.integrity.protection_v_m, 15.99);
  e.integrity.degraded = false;
  EXPECT_STREQ(dds_wire::toDds(e, "v", 7).integrity, "nominal");
  EXPECT_FALSE(dds_wire::fromDds(dds_wire::toDds(e, "v", 7)).integrity.degraded);
  // No state behind it (as HTTP's null integrity): "" and zero levels.
  Estimate none;
  none.status = EstimateStatus::kInitializing;
  none.integrity.protection_h_m = 3.0;
  EXPECT_STREQ(dds_wire::toDds(none, "v", 1).integrity, "");
  EXPECT_EQ(dds_wire::toDds(none, "v", 1).protection_h_m, 0.0);
  rtfgo_dds_Estimate old;
  std::memset(&old, 0, sizeof old);
  EXPECT_FALSE(dds_wire::fromDds(old).integrity.degraded);
}

TEST(ClientDds, BadUrlOrMissingInterfaceIsAnErrorOfEveryCall) {
  Client bad("dds://999");
  EXPECT_EQ(bad.transport(), TransportKind::kDds);
  EXPECT_EQ(bad.initStatus().code(), StatusCode::kInvalidArgument) << bad.initStatus().toString();
  EXPECT_EQ(bad.createSession("a").code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(Client("dds://x").initStatus().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(Client("http://127.0.0.1:1").transport(), TransportKind::kHttp);
  EXPECT_EQ(Client("ftp://h:1").initStatus().code(), StatusCode::kInvalidArgument);
  REQUIRE_NETNS();
  ClientOptions o = ddsOptions();
  o.dds_interface = "rtfgo-none0";  // never falls back to another interface
  Client none("dds://" + std::to_string(testDomain() + 1), o);
  EXPECT_EQ(none.initStatus().code(), StatusCode::kIoError) << none.initStatus().toString();
  EXPECT_EQ(none.sendImu("a", {}).status().code(), StatusCode::kIoError);
}

TEST(ClientDds, NoServerOnTheDomainGivesUpWithAnIoError) {
  REQUIRE_NETNS();
  ClientOptions o = ddsOptions();
  o.dds_match_timeout_s = 0.3;
  Client c("dds://" + std::to_string(testDomain() + 2), o);
  ASSERT_TRUE(c.initStatus().ok()) << c.initStatus().toString();
  const Status s = c.createSession("a");
  EXPECT_EQ(s.code(), StatusCode::kIoError) << s.toString();
  EXPECT_NE(s.message().find("no rtfgo-server"), std::string::npos) << s.message();
}

// The IDL estimate carries the biases, the full covariances and the input class
// (no network needed).
TEST(ClientDds, EstimateWireCarriesBiasesAndFullCovariance) {
  Estimate e;
  e.status = EstimateStatus::kFused;
  e.b_a = Eigen::Vector3d(0.01, -0.02, 0.03);
  e.b_g = Eigen::Vector3d(1e-4, -2e-4, 3e-4);
  e.cov_p_m2 << 0.09, -0.01, 0.004, -0.01, 0.16, -0.009, 0.004, -0.009, 0.25;
  e.cov_v_m2ps2 << 0.0025, 1e-4, 0, 1e-4, 0.0036, -2e-4, 0, -2e-4, 0.0049;
  e.cov_theta_rad2 << 1e-4, 0, 3e-6, 0, 4e-4, 0, 3e-6, 0, 9e-4;
  e.gnss_quality = 4;
  e.latency.fixes_rejected = 3;
  const Estimate back = dds_wire::fromDds(dds_wire::toDds(e, "v", 7));
  EXPECT_EQ(back.b_a, e.b_a);
  EXPECT_EQ(back.b_g, e.b_g);
  EXPECT_EQ(back.cov_p_m2, e.cov_p_m2);
  EXPECT_EQ(back.cov_v_m2ps2, e.cov_v_m2ps2);
  EXPECT_EQ(back.cov_theta_rad2, e.cov_theta_rad2);
  EXPECT_EQ(back.gnss_quality, 4);
  EXPECT_EQ(back.latency.fixes_rejected, 3);
}

TEST(ClientDds, StreamOverDdsEqualsHttpAndTheInProcessEstimator) {
  REQUIRE_NETNS();
  const int domain = testDomain();
  DdsServer srv(domain);
  ASSERT_NE(srv.dds, nullptr);
  const sim::SimData d = sim::simulate(st::urbanSim(41, 30.0));
  const EstimatorOptions o = st::matchedOptions(d);
  const std::string opts = io::estimatorOptionsToJson(o);

  ClientOptions co = ddsOptions();
  co.http_url = srv.http.url();
  Client dds("dds://" + std::to_string(domain), co);
  ASSERT_TRUE(dds.initStatus().ok()) << dds.initStatus().toString();
  Client http(srv.http.url());
  ASSERT_TRUE(dds.createSession("d", opts).ok());
  const Status again = dds.createSession("d", opts);
  EXPECT_EQ(again.code(), StatusCode::kFailedPrecondition) << again.toString();
  EXPECT_NE(again.message().find("409"), std::string::npos) << again.message();
  ASSERT_TRUE(http.createSession("h", opts).ok());

  std::mutex mu;
  std::vector<Estimate> live_smoothed;
  std::atomic<int> live_current{0}, other_vehicle{0};
  Result<SubscriptionId> sub_s = dds.subscribe("d", EstimateKind::kSmoothed, [&](const std::string& vid, const Estimate& e) {
    if (vid != "d") ++other_vehicle;
    std::lock_guard<std::mutex> l(mu);
    live_smoothed.push_back(e);
  });
  Result<SubscriptionId> sub_c = dds.subscribe("d", EstimateKind::kCurrent, [&](const std::string& vid, const Estimate& e) {
    if (vid != "d" || e.kind != EstimateKind::kCurrent) ++other_vehicle;
    ++live_current;
  });
  ASSERT_TRUE(sub_s.ok() && sub_c.ok());

  EXPECT_EQ(streamThrough(dds, "d", d), 0);
  EXPECT_EQ(streamThrough(http, "h", d), 0);
  const server::SessionInfo info = srv.http.svc.getSession("d").value();
  EXPECT_EQ(info.imu_accepted, d.imu.size());
  EXPECT_EQ(info.gnss_accepted, d.gnss.size());

  const std::vector<Estimate> ref = st::referenceSmoothed(d, o);
  ASSERT_GT(ref.size(), 10u);
  Result<std::vector<Estimate>> over_dds = dds.trajectory("d", TrajectoryKind::kSmoothed);
  Result<std::vector<Estimate>> over_http = http.trajectory("h", TrajectoryKind::kSmoothed);
  Result<std::vector<Estimate>> d_over_http = http.trajectory("d", TrajectoryKind::kSmoothed);
  ASSERT_TRUE(over_dds.ok()) << over_dds.status().toString();
  ASSERT_TRUE(over_http.ok() && d_over_http.ok());
  expectSame(ref, over_dds.value(), "dds vs reference", 1e-6);
  expectSame(over_http.value(), over_dds.value(), "dds vs http", 1e-6);
  expectSame(d_over_http.value(), over_dds.value(), "same session read over dds and http");
  // A time range, and the realtime trajectory, natively.
  const TimeNs mid = ref[ref.size() / 2].t_ns;
  Result<std::vector<Estimate>> tail = dds.trajectory("d", TrajectoryKind::kSmoothed, mid, std::nullopt);
  ASSERT_TRUE(tail.ok());
  EXPECT_EQ(tail->size(), ref.size() - ref.size() / 2);
  Result<std::vector<Estimate>> rt_dds = dds.trajectory("d", TrajectoryKind::kRealtime);
  Result<std::vector<Estimate>> rt_http = http.trajectory("d", TrajectoryKind::kRealtime);
  ASSERT_TRUE(rt_dds.ok() && rt_http.ok());
  EXPECT_GT(rt_dds->size(), 10u);
  expectSame(rt_http.value(), rt_dds.value(), "realtime dds vs http");
  Result<Estimate> e_dds = dds.estimate("d", mid);
  Result<Estimate> e_http = http.estimate("d", mid);
  ASSERT_TRUE(e_dds.ok() && e_http.ok()) << e_dds.status().toString();
  expectSame({e_http.value()}, {e_dds.value()}, "estimate at t");
  // What the comparisons above rest on is there: a learnt bias and correlated covariance.
  EXPECT_GT(e_http->b_g.norm(), 0.0);
  EXPECT_NE(e_http->cov_p_m2(0, 1), 0.0);
  EXPECT_NE(e_dds->cov_v_m2ps2(0, 1), 0.0);
  // trajectoryText goes to the optional HTTP URL.
  Result<std::string> pos = dds.trajectoryText("d", TrajectoryKind::kSmoothed, TrajectoryFormat::kPos);
  ASSERT_TRUE(pos.ok()) << pos.status().toString();
  EXPECT_GT(pos->size(), 100u);

  // Every smoothed state came through the subscription, once, in order.
  EXPECT_TRUE(waitFor([&] { std::lock_guard<std::mutex> l(mu); return live_smoothed.size() >= ref.size(); }, 5.0));
  {
    std::lock_guard<std::mutex> l(mu);
    ASSERT_EQ(live_smoothed.size(), ref.size());
    for (std::size_t i = 0; i < ref.size(); ++i) {
      EXPECT_EQ(live_smoothed[i].t_ns, ref[i].t_ns) << i;
      EXPECT_LT((live_smoothed[i].p_w_b - over_dds.value()[i].p_w_b).norm(), 1e-9) << i;
    }
  }
  EXPECT_GT(live_current.load(), 0);
  EXPECT_EQ(other_vehicle.load(), 0);  // "h" went over HTTP; nothing else matched
  ASSERT_TRUE(dds.unsubscribe(sub_s.value()).ok());
  EXPECT_EQ(dds.unsubscribe(sub_s.value()).code(), StatusCode::kNotFound);

  ASSERT_TRUE(dds.deleteSession("d").ok());
  EXPECT_EQ(http.estimate("d").status().code(), StatusCode::kNotFound);
  EXPECT_EQ(dds.deleteSession("d").code(), StatusCode::kNotFound);
  EXPECT_EQ(dds.retries(), 0u);
  dds.shutdown();
  EXPECT_EQ(dds.createSession("x").code(), StatusCode::kFailedPrecondition);
}

TEST(ClientDds, ServerErrorsComeBackWithTheServersMessage) {
  REQUIRE_NETNS();
  const int domain = testDomain() + 3;
  DdsServer srv(domain);
  ASSERT_NE(srv.dds, nullptr);
  Client c("dds://" + std::to_string(domain), ddsOptions());
  const Status bad_opts = c.createSession("x", R"({"lag_s": -1})");
  EXPECT_EQ(bad_opts.code(), StatusCode::kInvalidArgument) << bad_opts.toString();
  EXPECT_NE(bad_opts.message().find("422"), std::string::npos) << bad_opts.message();
  EXPECT_NE(bad_opts.message().find("lag_s"), std::string::npos) << bad_opts.message();
  ASSERT_TRUE(c.createSession("v").ok());
  ImuSample nan;
  nan.t_ns = 1;
  nan.f_b = Eigen::Vector3d(std::nan(""), 0, 9.8);
  Result<IngestReply> n = c.sendImu("v", {nan});
  EXPECT_EQ(n.status().code(), StatusCode::kInvalidArgument) << n.status().toString();
  EXPECT_NE(n.status().message().find("imu[0].f_b"), std::string::npos) << n.status().message();
  EXPECT_EQ(c.sendImu("nope", {}).status().code(), StatusCode::kNotFound);
  EXPECT_EQ(c.estimate("nope").status().code(), StatusCode::kNotFound);
  EXPECT_EQ(c.trajectoryText("v", TrajectoryKind::kSmoothed, TrajectoryFormat::kCsv).status().code(),
            StatusCode::kFailedPrecondition);  // no http_url
  EXPECT_EQ(c.subscribe("v", EstimateKind::kFinal, [](const std::string&, const Estimate&) {}).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(c.retries(), 0u);  // none of these is transient
  // Resuming over DDS (request op "get"): a second client continues after the
  // last applied seq (the refused NaN batch applied nothing).
  Client other("dds://" + std::to_string(domain), ddsOptions());
  Result<std::uint64_t> last = other.resumeSession("v");
  ASSERT_TRUE(last.ok()) << last.status().toString();
  EXPECT_EQ(last.value(), 0u);
  ImuSample ok;
  ok.t_ns = 1'400'000'000'000'000'000LL;
  ok.f_b = Eigen::Vector3d(0, 0, -9.8);
  Result<IngestReply> sent = other.sendImu("v", {ok});
  ASSERT_TRUE(sent.ok()) << sent.status().toString();
  EXPECT_EQ(sent->seq, 1u);
  EXPECT_EQ(c.resumeSession("v").value(), 1u);
  EXPECT_EQ(other.resumeSession("nope").status().code(), StatusCode::kNotFound);
}

TEST(ClientDds, LateAcksAreResentWithTheSameSeqAndNotAppliedTwice) {
  REQUIRE_NETNS();
  const int domain = testDomain() + 4;
  DdsServer srv(domain);
  ASSERT_NE(srv.dds, nullptr);
  const sim::SimData d = sim::simulate(st::urbanSim(43, 20.0));
  const EstimatorOptions o = st::matchedOptions(d);
  ClientOptions co = ddsOptions();
  // Waits far shorter than a round trip: most first answers come "too late",
  // so batches and requests are re-published with the same seq / request id.
  co.dds_reply_timeout_s = 1e-4;
  co.max_attempts = 17;  // the wait doubles: the last ones are seconds long
  Client c("dds://" + std::to_string(domain), co);
  ASSERT_TRUE(c.createSession("r", io::estimatorOptionsToJson(o)).ok());
  EXPECT_EQ(streamThrough(c, "r", d), 0);
  EXPECT_GT(c.retries(), 0u);
  const server::SessionInfo info = srv.http.svc.getSession("r").value();
  EXPECT_EQ(info.imu_accepted, d.imu.size());
  EXPECT_EQ(info.gnss_accepted, d.gnss.size());
  Result<std::vector<Estimate>> got = c.trajectory("r", TrajectoryKind::kSmoothed);
  ASSERT_TRUE(got.ok()) << got.status().toString();
  expectSame(st::referenceSmoothed(d, o), got.value(), "with retries", 1e-6);
  ASSERT_TRUE(c.deleteSession("r").ok());  // a re-sent delete is answered from the server's cache
}

}  // namespace
}  // namespace rtfgo

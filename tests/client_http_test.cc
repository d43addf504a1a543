// rtfgo::Client against an in-process rtfgo-server on 127.0.0.1, port 0:
// session lifecycle, server errors as Status with the server's message, a
// simulated stream giving the in-process estimator's trajectory, and retries
// (lost response, timed-out response, refused connection) that re-send the
// same sequence number and are not applied twice.
#include <gtest/gtest.h>

#include <Eigen/Core>
// clang-format off
#include <httplib.h>
// clang-format on
#include <nlohmann/json.hpp>

#include <atomic>
#include <chrono>
#include <fstream>
#include <sstream>
#include <map>
#include <thread>

#include "rtfgo/client.h"
#include "rtfgo/io/config_json.h"
#include "server/http_server.h"
#include "server/json_codec.h"
#include "server/service.h"
#include "server/test_http_server.h"
#include "server/test_support.h"

namespace rtfgo {
namespace {

using json = nlohmann::json;
namespace st = server::testing;

struct ServerFixture : st::LoopbackHttpServer {
  ServerFixture() : LoopbackHttpServer(config()) {}
  static server::ServerConfig config() {
    server::ServerConfig c;
    c.workers = 2;
    c.http_threads = 8;
    c.late_tolerance_s = 0.0;
    return c;
  }
  // The session counters, read over raw HTTP (not through the client under test).
  json session(const std::string& id) const {
    httplib::Client c("127.0.0.1", port);
    auto r = c.Get(("/v1/sessions/" + id).c_str());
    return r && r->status == 200 ? json::parse(r->body, nullptr, false) : json();
  }
};

ClientOptions fastRetries() {
  ClientOptions o;
  o.max_attempts = 4;
  o.backoff_initial_s = 0.01;
  o.backoff_max_s = 0.05;
  o.retry_for_s = 0.0;  // by attempts only: the dead-server case gives up at once
  return o;
}

TEST(ClientHttp, SessionLifecycle) {
  ServerFixture f;
  Client c(f.url(), fastRetries());
  ASSERT_TRUE(c.createSession("car-1").ok());
  const Status again = c.createSession("car-1");
  EXPECT_EQ(again.code(), StatusCode::kFailedPrecondition) << again.toString();
  EXPECT_NE(again.message().find("409"), std::string::npos) << again.message();

  const sim::SimData d = sim::simulate(st::urbanSim(3, 2.0));
  const std::vector<ImuSample> first(d.imu.begin(), d.imu.begin() + 20);
  Result<IngestReply> a = c.sendImu("car-1", first);
  ASSERT_TRUE(a.ok()) << a.status().toString();
  EXPECT_EQ(a->seq, 1u);
  EXPECT_FALSE(a->duplicate);
  EXPECT_EQ(a->imu_accepted, 20);
  Result<IngestReply> g = c.sendGnss("car-1", {d.gnss.front()});
  ASSERT_TRUE(g.ok()) << g.status().toString();
  EXPECT_EQ(g->seq, 2u);
  EXPECT_EQ(g->gnss_accepted, 1);
  EXPECT_EQ(f.session("car-1")["imu_accepted"], 20);
  EXPECT_EQ(f.session("car-1")["gnss_accepted"], 1);
  EXPECT_EQ(f.session("car-1")["last_seq"], 2);

  Result<Estimate> e = c.estimate("car-1");
  ASSERT_TRUE(e.ok()) << e.status().toString();
  EXPECT_NE(e->status, EstimateStatus::kFused);  // one fix: not initialized yet

  ASSERT_TRUE(c.deleteSession("car-1").ok());
  const Status gone = c.deleteSession("car-1");
  EXPECT_EQ(gone.code(), StatusCode::kNotFound) << gone.toString();
  EXPECT_EQ(c.estimate("car-1").status().code(), StatusCode::kNotFound);
  // Re-created: the sequence numbers start again at 1.
  ASSERT_TRUE(c.createSession("car-1").ok());
  Result<IngestReply> b = c.sendImu("car-1", first);
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(b->seq, 1u);
  EXPECT_EQ(c.retries(), 0u);
}

TEST(ClientHttp, ServerErrorsComeBackAsStatusWithTheServersMessage) {
  ServerFixture f;
  // What the server says, read raw.
  httplib::Client raw("127.0.0.1", f.port);
  auto r = raw.Post("/v1/sessions", R"({"vehicle_id": "x", "options": {"lag_s": -1}})", "application/json");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 422);
  const std::string server_message = json::parse(r->body)["error"]["message"];
  ASSERT_FALSE(server_message.empty());

  Client c(f.url(), fastRetries());
  const Status s = c.createSession("x", R"({"lag_s": -1})");
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find(server_message), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("422"), std::string::npos) << s.message();
  EXPECT_EQ(c.createSession("y", "{not json").code(), StatusCode::kParseError);

  ASSERT_TRUE(c.createSession("v").ok());
  ImuSample bad;
  bad.t_ns = 1;
  bad.f_b = Eigen::Vector3d(std::nan(""), 0, 9.8);
  Result<IngestReply> n = c.sendImu("v", {bad});
  EXPECT_FALSE(n.ok());
  EXPECT_EQ(n.status().code(), StatusCode::kInvalidArgument) << n.status().toString();
  EXPECT_NE(n.status().message().find("imu[0].f_b"), std::string::npos) << n.status().message();
  EXPECT_EQ(c.sendImu("nope", {}).status().code(), StatusCode::kNotFound);
  Result<std::vector<Estimate>> t = c.trajectory("v", TrajectoryKind::kSmoothed, secondsToNs(20), secondsToNs(10));
  EXPECT_EQ(t.status().code(), StatusCode::kInvalidArgument) << t.status().toString();
  EXPECT_NE(t.status().message().find("'from'"), std::string::npos) << t.status().message();
  EXPECT_EQ(c.retries(), 0u);  // none of these is transient

  Client malformed("127.0.0.1:80");
  EXPECT_EQ(malformed.createSession("z").code(), StatusCode::kInvalidArgument);
}

// A GnssFix has no default covariance: one left unset is refused by the client
// before anything is sent (no sequence number used, nothing applied), with the
// field named, over any transport.
TEST(ClientHttp, AFixWithoutCovarianceIsRefusedBeforeSending) {
  ServerFixture f;
  Client c(f.url(), fastRetries());
  ASSERT_TRUE(c.createSession("v").ok());
  const sim::SimData d = sim::simulate(st::urbanSim(3, 2.0));
  GnssFix unset;
  unset.t_ns = d.gnss.front().t_ns;
  unset.lat_deg = d.gnss.front().lat_deg;
  unset.lon_deg = d.gnss.front().lon_deg;
  unset.h_m = d.gnss.front().h_m;
  Result<IngestReply> g = c.sendGnss("v", {d.gnss.front(), unset});
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.status().code(), StatusCode::kInvalidArgument) << g.status().toString();
  EXPECT_NE(g.status().message().find("gnss[1].cov_enu_m2"), std::string::npos) << g.status().message();
  EXPECT_NE(g.status().message().find("not set"), std::string::npos) << g.status().message();
  const std::vector<ImuSample> imu(d.imu.begin(), d.imu.begin() + 5);
  EXPECT_EQ(c.sendMeasurements("v", imu, {unset}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(f.session("v")["gnss_accepted"], 0);
  EXPECT_EQ(f.session("v")["imu_accepted"], 0);
  EXPECT_EQ(f.session("v")["last_seq"], 0);
  Result<IngestReply> ok = c.sendGnss("v", {d.gnss.front()});  // the next batch is seq 1
  ASSERT_TRUE(ok.ok()) << ok.status().toString();
  EXPECT_EQ(ok->seq, 1u);
}

// Sends d in 10-sample mixed batches through c, then finishes; counts failures.
int streamThrough(Client& c, const std::string& id, const sim::SimData& d, int* duplicates) {
  int errors = 0;
  for (const server::IngestBatch& b : st::makeBatches(d, 10)) {
    Result<IngestReply> a = c.sendMeasurements(id, b.imu, b.gnss);
    if (!a.ok() || a->rejected != 0) ++errors;
    if (a.ok() && a->duplicate) ++*duplicates;
  }
  Result<IngestReply> end = c.finish(id);
  if (!end.ok() || !end->finished) ++errors;
  return errors;
}

void expectSameTrajectory(const std::vector<Estimate>& ref, const std::vector<Estimate>& got) {
  ASSERT_GT(ref.size(), 10u);
  ASSERT_EQ(ref.size(), got.size());
  for (std::size_t i = 0; i < ref.size(); ++i) {
    EXPECT_EQ(got[i].t_ns, ref[i].t_ns) << i;
    EXPECT_EQ(got[i].kind, EstimateKind::kSmoothed) << i;
    EXPECT_LT((got[i].p_w_b - ref[i].p_w_b).norm(), 1e-6) << i;
    EXPECT_LT((got[i].v_w - ref[i].v_w).norm(), 1e-6) << i;
    EXPECT_LT(got[i].q_w_b.angularDistance(ref[i].q_w_b), 1e-8) << i;
    EXPECT_EQ(got[i].integrity.degraded, ref[i].integrity.degraded) << i;
    EXPECT_NEAR(got[i].integrity.protection_h_m, ref[i].integrity.protection_h_m, 1e-6) << i;
    EXPECT_NEAR(got[i].integrity.protection_v_m, ref[i].integrity.protection_v_m, 1e-6) << i;
    EXPECT_GT(got[i].integrity.protection_h_m, 0.0) << i;
  }
}

TEST(ClientHttp, SimulatedStreamGivesTheInProcessEstimates) {
  ServerFixture f;
  const sim::SimData d = sim::simulate(st::urbanSim(31, 30.0));
  const EstimatorOptions o = st::matchedOptions(d);
  Client c(f.url(), fastRetries());
  ASSERT_TRUE(c.createSession("sim", io::estimatorOptionsToJson(o)).ok());
  int dup = 0;
  EXPECT_EQ(streamThrough(c, "sim", d, &dup), 0);
  EXPECT_EQ(dup, 0);
  Result<std::vector<Estimate>> got = c.trajectory("sim", TrajectoryKind::kSmoothed);
  ASSERT_TRUE(got.ok()) << got.status().toString();
  expectSameTrajectory(st::referenceSmoothed(d, o), got.value());
  // A time range returns the matching sub-span.
  const TimeNs mid = got->at(got->size() / 2).t_ns;
  Result<std::vector<Estimate>> part = c.trajectory("sim", TrajectoryKind::kSmoothed, mid, std::nullopt);
  ASSERT_TRUE(part.ok()) << part.status().toString();
  ASSERT_FALSE(part->empty());
  EXPECT_GE(part->front().t_ns, mid);
  EXPECT_LT(part->size(), got->size());
  Result<std::vector<Estimate>> rt = c.trajectory("sim", TrajectoryKind::kRealtime);
  ASSERT_TRUE(rt.ok());
  EXPECT_GT(rt->size(), 10u);
  Result<std::string> pos = c.trajectoryText("sim", TrajectoryKind::kSmoothed, TrajectoryFormat::kPos);
  ASSERT_TRUE(pos.ok());
  EXPECT_EQ(pos->rfind("%", 0), 0u);
}

// A second client (the first one's restart) continues the session: it reads
// the last applied seq and numbers its batches after it - nothing applied twice,
// the same smoothed trajectory as one client streaming everything.
TEST(ClientHttp, ResumeSessionContinuesAfterTheLastAppliedSeq) {
  ServerFixture f;
  const sim::SimData d = sim::simulate(st::urbanSim(32, 20.0));
  const EstimatorOptions o = st::matchedOptions(d);
  const std::vector<server::IngestBatch> batches = st::makeBatches(d, 10);
  const std::size_t half = batches.size() / 2;
  {
    Client first(f.url(), fastRetries());
    ASSERT_TRUE(first.createSession("resumed", io::estimatorOptionsToJson(o)).ok());
    for (std::size_t i = 0; i < half; ++i) ASSERT_TRUE(first.sendMeasurements("resumed", batches[i].imu, batches[i].gnss).ok());
  }
  Client second(f.url(), fastRetries());
  EXPECT_EQ(second.createSession("resumed", io::estimatorOptionsToJson(o)).code(), StatusCode::kFailedPrecondition);
  Result<std::uint64_t> last = second.resumeSession("resumed");
  ASSERT_TRUE(last.ok()) << last.status().toString();
  EXPECT_EQ(last.value(), half);
  for (std::size_t i = half; i < batches.size(); ++i) {
    Result<IngestReply> r = second.sendMeasurements("resumed", batches[i].imu, batches[i].gnss, i + 1 == batches.size());
    ASSERT_TRUE(r.ok()) << r.status().toString();
    EXPECT_EQ(r->seq, i + 1);
    EXPECT_FALSE(r->duplicate);
  }
  Result<std::vector<Estimate>> got = second.trajectory("resumed", TrajectoryKind::kSmoothed);
  ASSERT_TRUE(got.ok()) << got.status().toString();
  expectSameTrajectory(st::referenceSmoothed(d, o), got.value());
  EXPECT_EQ(second.resumeSession("nope").status().code(), StatusCode::kNotFound);
}

// The client reads the server's integrity object (a degraded estimate, whose
// levels the simulated stream above does not produce) from the server's own
// codec, and leaves the defaults when the object is null (no state).
TEST(ClientHttp, EstimateCarriesTheServersIntegrity) {
  server::EstimateOut degraded;
  Estimate& e = degraded.estimate;
  e.t_ns = 1000 * kNsPerS;
  e.status = EstimateStatus::kPropagating;
  e.cov_p_m2 = Eigen::Vector3d(4.0, 1.0, 9.0).asDiagonal();
  e.integrity.degraded = true;
  e.integrity.protection_h_m = 12.0;
  e.integrity.protection_v_m = 15.99;
  server::EstimateOut none;
  none.estimate.t_ns = 1000 * kNsPerS;
  none.estimate.status = EstimateStatus::kInitializing;
  httplib::Server canned;
  canned.Get("/v1/sessions/deg/estimate", [&](const httplib::Request&, httplib::Response& res) {
    res.set_content(server::json_codec::estimateJson("deg", degraded), "application/json");
  });
  canned.Get("/v1/sessions/none/estimate", [&](const httplib::Request&, httplib::Response& res) {
    res.set_content(server::json_codec::estimateJson("none", none), "application/json");
  });
  const int port = canned.bind_to_any_port("127.0.0.1");
  std::thread t([&] { canned.listen_after_bind(); });
  Result<Estimate> got = Status(StatusCode::kInternal, "not asked"), empty = got;
  {
    Client c("http://127.0.0.1:" + std::to_string(port), fastRetries());
    got = c.estimate("deg");
    empty = c.estimate("none");
  }  // closed before stop(): stop() need not wait out the keep-alive
  canned.stop();
  t.join();
  ASSERT_TRUE(got.ok()) << got.status().toString();
  EXPECT_TRUE(got->integrity.degraded);
  EXPECT_DOUBLE_EQ(got->integrity.protection_h_m, 12.0);
  EXPECT_DOUBLE_EQ(got->integrity.protection_v_m, 15.99);
  ASSERT_TRUE(empty.ok()) << empty.status().toString();
  EXPECT_FALSE(empty->integrity.degraded);
  EXPECT_EQ(empty->integrity.protection_h_m, 0.0);
}

// A loopback proxy in front of the server that forwards every request, but
// for chosen ingest requests (1-based count) loses the server's answer: either
// replies 503 instead, or holds the reply past the client's read timeout.
class LossyProxy {
 public:
  enum class Loss { k503, kTimeout };
  LossyProxy(int upstream_port, std::map<int, Loss> losses) : upstream_(upstream_port), losses_(std::move(losses)) {
    const auto forward = [this](const httplib::Request& req, httplib::Response& res) {
      httplib::Client up("127.0.0.1", upstream_);
      up.set_read_timeout(10, 0);
      up.set_tcp_nodelay(true);
      httplib::Result r = req.method == "GET"      ? up.Get(req.target.c_str())
                          : req.method == "DELETE" ? up.Delete(req.target.c_str())
                                                   : up.Post(req.target.c_str(), req.body, "application/json");
      if (!r) {
        res.status = 502;
        return;
      }
      int n = 0;
      if (req.path.find("/measurements") != std::string::npos) n = ++ingests_;
      const auto loss = losses_.find(n);
      if (loss != losses_.end() && loss->second == Loss::k503) {
        res.status = 503;
        res.set_content(R"({"error": {"code": "unavailable", "message": "proxy lost the answer", "field": ""}})",
                        "application/json");
        return;
      }
      if (loss != losses_.end()) std::this_thread::sleep_for(std::chrono::milliseconds(2000));
      res.status = r->status;
      res.set_content(r->body, "application/json");
    };
    server_.set_tcp_nodelay(true);
    server_.Get(".*", forward);
    server_.Post(".*", forward);
    server_.Delete(".*", forward);
    port_ = server_.bind_to_any_port("127.0.0.1");
    thread_ = std::thread([this] { server_.listen_after_bind(); });
    // bind_to_any_port already listens: early connections queue until accept.
  }
  ~LossyProxy() {
    server_.stop();
    thread_.join();
  }
  int port() const { return port_; }
  int ingests() const { return ingests_.load(); }

 private:
  int upstream_;
  std::map<int, Loss> losses_;
  std::atomic<int> ingests_{0};
  httplib::Server server_;
  std::thread thread_;
  int port_ = 0;
};

TEST(ClientHttp, RetriesAfterALostAnswerAreNotAppliedTwice) {
  ServerFixture f;
  const sim::SimData d = sim::simulate(st::urbanSim(31, 30.0));
  const EstimatorOptions o = st::matchedOptions(d);
  // Ingest 3: 503 after the server applied it; ingest 8: answer held 2 s, past
  // the client's 1 s read timeout (a connection that died after the request).
  LossyProxy proxy(f.port, {{3, LossyProxy::Loss::k503}, {8, LossyProxy::Loss::kTimeout}});
  ClientOptions co = fastRetries();
  co.read_timeout_s = 1.0;
  Client c("http://127.0.0.1:" + std::to_string(proxy.port()), co);
  ASSERT_TRUE(c.createSession("r", io::estimatorOptionsToJson(o)).ok());
  int dup = 0;
  EXPECT_EQ(streamThrough(c, "r", d, &dup), 0);
  // Every retry here re-sent an applied batch, and each was acknowledged as a
  // duplicate (>= 2: a heavily loaded machine may add a slow answer or two).
  EXPECT_GE(dup, 2);
  EXPECT_EQ(c.retries(), static_cast<std::uint64_t>(dup));
  const std::size_t batches = st::makeBatches(d, 10).size();
  EXPECT_EQ(proxy.ingests(), static_cast<int>(batches) + 1 + dup);  // + finish + retries
  const json s = f.session("r");
  EXPECT_EQ(s["imu_accepted"], d.imu.size());
  EXPECT_EQ(s["gnss_accepted"], d.gnss.size());
  EXPECT_EQ(s["last_seq"], batches + 1);
  Result<std::vector<Estimate>> got = c.trajectory("r", TrajectoryKind::kSmoothed);
  ASSERT_TRUE(got.ok()) << got.status().toString();
  expectSameTrajectory(st::referenceSmoothed(d, o), got.value());
}

TEST(ClientHttp, RefusedConnectionGivesUpWithAnIoError) {
  int dead_port = 0;
  {
    ServerFixture gone;  // a port that was just free, now closed again
    dead_port = gone.port;
  }
  ClientOptions co = fastRetries();
  co.max_attempts = 3;
  Client c("http://127.0.0.1:" + std::to_string(dead_port), co);
  const Status s = c.createSession("a");
  EXPECT_EQ(s.code(), StatusCode::kIoError) << s.toString();
  EXPECT_NE(s.message().find("3 attempts"), std::string::npos) << s.message();
  EXPECT_EQ(c.retries(), 2u);
}

// The public header stays free of transport / JSON / solver headers (pimpl):
// every #include in it is a standard header or another rtfgo/ public header.
TEST(ClientHttp, PublicHeaderPullsInNoTransportHeaders) {
  const char* env = std::getenv("RTFGO_SOURCE_DIR");
  const std::string file = __FILE__;
  const std::string root = env != nullptr ? env : file.substr(0, file.rfind("/tests/"));
  std::ifstream in(root + "/include/rtfgo/client.h");
  ASSERT_TRUE(in.good());
  int includes = 0;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("#include", 0) != 0) continue;
    ++includes;
    const bool rtfgo_public = line.find("\"rtfgo/") != std::string::npos;
    const bool standard = line.find('<') != std::string::npos && line.find('.') == std::string::npos;
    EXPECT_TRUE(rtfgo_public || standard) << line;
  }
  EXPECT_GT(includes, 3);
}

}  // namespace
}  // namespace rtfgo

// HTTP adapter on 127.0.0.1, port 0: every endpoint, every error status,
// bearer auth, idempotent retries, concurrent sessions, and a full simulated
// stream over HTTP giving the in-process estimator's trajectory.
#include <gtest/gtest.h>

#include <Eigen/Core>
// clang-format off
#include <httplib.h>
// clang-format on
#include <nlohmann/json.hpp>

#include <atomic>
#include <cstdlib>
#include <fstream>
#include <unistd.h>
#include <condition_variable>
#include <future>
#include <thread>

#include "rtfgo/io/config_json.h"
#include "rtfgo/io/gnss_file.h"
#include "rtfgo/io/imu_csv.h"
#include "server/http_server.h"
#include "server/json_codec.h"
#include "server/test_http_server.h"
#include "server/test_support.h"
#include "tests/support/wait.h"
#include "tools/replay/replay.h"

namespace rtfgo::server {
namespace {

using rtfgo::test::waitFor;

using json = nlohmann::json;
using json_codec::BatchShape;
using json_codec::batchJson;

struct Fixture : testing::LoopbackHttpServer {
  explicit Fixture(ServerConfig c = base()) : LoopbackHttpServer(c) {}
  static ServerConfig base() {
    ServerConfig c;
    c.workers = 2;
    c.http_threads = 8;
    c.late_tolerance_s = 0.0;
    return c;
  }
  httplib::Client client() {
    httplib::Client cli("127.0.0.1", port);
    cli.set_read_timeout(10, 0);
    return cli;
  }
};

json body(const httplib::Result& r) { return json::parse(r->body, nullptr, false); }

void expectError(const httplib::Result& r, int status, const std::string& code, const std::string& field = "*") {
  ASSERT_TRUE(r) << "no response";
  EXPECT_EQ(r->status, status) << r->body;
  const json j = body(r);
  ASSERT_TRUE(j.contains("error")) << r->body;
  EXPECT_EQ(j["error"]["code"], code) << r->body;
  EXPECT_TRUE(j["error"].contains("message"));
  if (field != "*") {
    EXPECT_EQ(j["error"]["field"], field) << r->body;
  }
}

std::string createBody(const std::string& id, const EstimatorOptions* o = nullptr) {
  json j = {{"vehicle_id", id}};
  if (o != nullptr) j["options"] = json::parse(io::estimatorOptionsToJson(*o));
  return j.dump();
}

TEST(ServerHttp, HealthReadyMetrics) {
  Fixture f;
  httplib::Client c = f.client();
  auto h = c.Get("/healthz");
  ASSERT_TRUE(h);
  EXPECT_EQ(h->status, 200);
  EXPECT_EQ(c.Get("/readyz")->status, 200);
  auto m = c.Get("/metrics");
  ASSERT_TRUE(m);
  EXPECT_EQ(m->status, 200);
  EXPECT_NE(m->body.find("# TYPE rtfgo_sessions gauge"), std::string::npos);
  EXPECT_NE(m->body.find("rtfgo_solve_time_seconds_bucket{le=\"+Inf\"}"), std::string::npos);
  EXPECT_NE(m->body.find("rtfgo_worker_queue_depth{worker=\"1\"}"), std::string::npos);
  expectError(c.Get("/v2/nothing"), 404, "not_found");
}

TEST(ServerHttp, SessionLifecycleAndErrors) {
  Fixture f;
  httplib::Client c = f.client();
  auto r = c.Post("/v1/sessions", createBody("car-1"), "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 201);
  EXPECT_EQ(body(r)["vehicle_id"], "car-1");
  expectError(c.Post("/v1/sessions", createBody("car-1"), "application/json"), 409, "conflict", "vehicle_id");
  expectError(c.Post("/v1/sessions", "{not json", "application/json"), 400, "bad_request");
  expectError(c.Post("/v1/sessions", R"({"vehicle_id": 5})", "application/json"), 400, "bad_request", "vehicle_id");
  expectError(c.Post("/v1/sessions", R"({"vehicle_id": "x", "colour": 1})", "application/json"), 400, "bad_request",
              "colour");
  expectError(c.Post("/v1/sessions", R"({"vehicle_id": "x", "options": {"lag_s": -1}})", "application/json"), 422,
              "invalid_value", "options");
  expectError(c.Post("/v1/sessions", createBody("has space"), "application/json"), 422, "invalid_value", "vehicle_id");
  auto g = c.Get("/v1/sessions/car-1");
  ASSERT_TRUE(g);
  EXPECT_EQ(g->status, 200);
  EXPECT_EQ(body(g)["options"]["lag_s"], 10.0);
  // An IMU grade preset in the session options (io/imu_presets.h): the session
  // reports the resolved figures; an unknown preset is refused naming the known ones.
  auto t =
      c.Post("/v1/sessions", R"({"vehicle_id": "fog-1", "options": {"imu_preset": "tactical"}})", "application/json");
  ASSERT_TRUE(t);
  EXPECT_EQ(t->status, 201) << t->body;
  auto tg = c.Get("/v1/sessions/fog-1");
  ASSERT_TRUE(tg);
  EXPECT_EQ(body(tg)["options"]["earth_rotation"], true);
  EXPECT_NEAR(body(tg)["options"]["imu"]["gyro_white_radps_sqrthz"].get<double>(), 0.1 * M_PI / 180.0 / 60.0, 1e-12);
  EXPECT_EQ(c.Delete("/v1/sessions/fog-1")->status, 200);
  auto unknown =
      c.Post("/v1/sessions", R"({"vehicle_id": "x", "options": {"imu_preset": "automotive"}})", "application/json");
  expectError(unknown, 422, "invalid_value", "options");
  EXPECT_NE(unknown->body.find("known: consumer, industrial, tactical, navigation"), std::string::npos)
      << unknown->body;
  EXPECT_EQ(body(c.Get("/v1/sessions"))["sessions"].size(), 1u);
  expectError(c.Get("/v1/sessions/nope"), 404, "not_found");
  expectError(c.Get("/v1/sessions/nope/estimate"), 404, "not_found");
  expectError(c.Post("/v1/sessions/nope/imu", R"({"seq":1,"samples":[]})", "application/json"), 404, "not_found");
  EXPECT_EQ(c.Delete("/v1/sessions/car-1")->status, 200);
  expectError(c.Delete("/v1/sessions/car-1"), 404, "not_found");
}

TEST(ServerHttp, IngestErrorsAndRetry) {
  ServerConfig cfg = Fixture::base();
  cfg.max_batch_samples = 50;
  cfg.max_queued_samples = 100;
  cfg.max_payload_bytes = 64 * 1024;
  Fixture f(cfg);
  httplib::Client c = f.client();
  ASSERT_EQ(c.Post("/v1/sessions", createBody("v"), "application/json")->status, 201);
  const sim::SimData d = sim::simulate(testing::urbanSim(1, 3.0));
  std::vector<IngestBatch> b = testing::makeBatches(d, 10);
  const std::string url = "/v1/sessions/v/measurements";
  auto a1 = c.Post(url, batchJson(b[0], BatchShape::kMixed), "application/json");
  ASSERT_TRUE(a1);
  ASSERT_EQ(a1->status, 200) << a1->body;
  EXPECT_EQ(body(a1)["accepted"]["imu"], 10);
  EXPECT_EQ(body(a1)["duplicate"], false);
  auto a2 = c.Post(url, batchJson(b[0], BatchShape::kMixed), "application/json");  // retry
  ASSERT_EQ(a2->status, 200);
  EXPECT_EQ(body(a2)["duplicate"], true);
  EXPECT_EQ(body(c.Get("/v1/sessions/v"))["imu_accepted"], 10);
  IngestBatch other = b[1];
  other.seq = 1;
  expectError(c.Post(url, batchJson(other, BatchShape::kMixed), "application/json"), 409, "conflict", "seq");
  // 400: malformed
  expectError(c.Post(url, "][", "application/json"), 400, "bad_request");
  expectError(c.Post(url, R"({"imu": []})", "application/json"), 400, "bad_request", "seq");
  expectError(c.Post(url, R"({"seq": 2, "imu": [{"t_ns": 1, "f_b": [1, 2], "w_b": [0, 0, 0]}]})", "application/json"),
              400, "bad_request", "imu[0].f_b");
  expectError(c.Post("/v1/sessions/v/imu", R"({"seq": 2, "samples": [{"t_ns": "x", "f_b": [1,2,3], "w_b": [0,0,0]}]})",
                     "application/json"),
              400, "bad_request", "imu[0].t_ns");
  // 422: NaN, time going backwards, sigma <= 0
  expectError(c.Post("/v1/sessions/v/imu",
                     R"({"seq": 2, "samples": [{"t_ns": 1, "f_b": ["NaN", 0, 9.8], "w_b": [0, 0, 0]}]})",
                     "application/json"),
              422, "invalid_value", "imu[0].f_b");
  expectError(c.Post("/v1/sessions/v/imu",
                     R"({"seq": 2, "samples": [{"t_ns": 5, "f_b": [0, 0, 9.8], "w_b": [0, 0, 0]},
                                               {"t_ns": 4, "f_b": [0, 0, 9.8], "w_b": [0, 0, 0]}]})",
                     "application/json"),
              422, "invalid_value", "imu[1].t_ns");
  expectError(c.Post("/v1/sessions/v/gnss",
                     R"({"seq": 2, "fixes": [{"t_ns": 5, "lat_deg": 22, "lon_deg": 114, "h_m": 3,
                                              "sd_enu_m": [1, 0, 1]}]})",
                     "application/json"),
              422, "invalid_value", "gnss[0].sd_enu_m");
  // A fix without any covariance (neither cov_enu_m2 nor sd_enu_m) is refused, naming both.
  expectError(
      c.Post("/v1/sessions/v/gnss", R"({"seq": 2, "fixes": [{"t_ns": 5, "lat_deg": 22, "lon_deg": 114, "h_m": 3}]})",
             "application/json"),
      400, "bad_request", "gnss[0].cov_enu_m2");
  expectError(c.Get("/v1/sessions/v/estimate?t=1e300"), 422, "invalid_value", "t");
  expectError(c.Get("/v1/sessions/v/estimate?t=abc"), 400, "bad_request", "t");
  // 413: too many samples, and a body over max_payload_bytes
  expectError(c.Post(url, batchJson(testing::makeBatches(d, 60)[0], BatchShape::kMixed), "application/json"), 413,
              "payload_too_large");
  expectError(c.Post(url, std::string(70 * 1024, ' '), "application/json"), 413, "payload_too_large");
  // Still healthy, and the good batch 2 goes through afterwards.
  IngestBatch two = b[1];
  two.seq = 2;
  EXPECT_EQ(c.Post(url, batchJson(two, BatchShape::kMixed), "application/json")->status, 200);
  EXPECT_EQ(body(c.Get("/v1/sessions/v"))["imu_accepted"], 20);
}

TEST(ServerHttp, OverloadStatuses) {
  ServerConfig cfg = Fixture::base();
  cfg.workers = 1;
  cfg.max_batch_samples = 11;
  cfg.max_queued_samples = 11;
  cfg.max_queued_tasks = 1;
  Fixture f(cfg);
  httplib::Client c = f.client();
  ASSERT_EQ(c.Post("/v1/sessions", createBody("a"), "application/json")->status, 201);
  ASSERT_EQ(c.Post("/v1/sessions", createBody("b"), "application/json")->status, 201);
  const sim::SimData d = sim::simulate(testing::urbanSim(2, 2.0));
  std::vector<IngestBatch> b = testing::makeBatches(d, 10);
  // Hold the only worker inside a completion callback.
  std::mutex mu;
  std::condition_variable cv;
  bool entered = false, open = false;
  std::promise<void> done;
  f.svc.ingestAsync("a", b[0], [&](const Outcome<IngestAck>&) {
    std::unique_lock<std::mutex> l(mu);
    entered = true;
    cv.notify_all();
    cv.wait(l, [&] { return open; });
    done.set_value();
  });
  {
    std::unique_lock<std::mutex> l(mu);
    cv.wait(l, [&] { return entered; });
  }
  std::atomic<int> status1{0};
  std::thread t([&] {  // queued (fills the session's quota and the worker queue)
    httplib::Client c2 = f.client();
    auto r = c2.Post("/v1/sessions/a/measurements", batchJson(b[1], BatchShape::kMixed), "application/json");
    status1 = r ? r->status : -1;
  });
  ASSERT_TRUE(waitFor([&] { return f.svc.metricsText().find("rtfgo_queued_samples 10") != std::string::npos; }, 30.0));
  expectError(c.Post("/v1/sessions/a/measurements", batchJson(b[2], BatchShape::kMixed), "application/json"), 429,
              "too_many_requests");
  expectError(c.Post("/v1/sessions/b/measurements", batchJson(b[0], BatchShape::kMixed), "application/json"), 503,
              "unavailable");
  {
    std::lock_guard<std::mutex> l(mu);
    open = true;
    cv.notify_all();
  }
  done.get_future().wait();
  t.join();
  EXPECT_EQ(status1.load(), 200);
  EXPECT_NE(c.Get("/metrics")->body.find("rtfgo_errors_total{code=\"too_many_requests\"} 1"), std::string::npos);
}

TEST(ServerHttp, BearerToken) {
  ServerConfig cfg = Fixture::base();
  cfg.auth_token = "s3cret";
  Fixture f(cfg);
  httplib::Client c = f.client();
  EXPECT_EQ(c.Get("/healthz")->status, 200);
  expectError(c.Get("/v1/sessions"), 401, "unauthorized");
  c.set_bearer_token_auth("wrong");
  expectError(c.Get("/v1/sessions"), 401, "unauthorized");
  c.set_bearer_token_auth("s3cret");
  EXPECT_EQ(c.Get("/v1/sessions")->status, 200);
}

// Random bytes and mutated valid JSON at every POST route: never a 500, never a crash.
TEST(ServerHttp, FuzzedBodiesNeverCrashOrGive500) {
  Fixture f;
  httplib::Client c = f.client();
  ASSERT_EQ(c.Post("/v1/sessions", createBody("fz"), "application/json")->status, 201);
  const sim::SimData d = sim::simulate(testing::urbanSim(3, 2.0));
  const std::string valid = batchJson(testing::makeBatches(d, 5)[0], BatchShape::kMixed);
  std::mt19937_64 rng(42);
  const char* routes[] = {"/v1/sessions", "/v1/sessions/fz/imu", "/v1/sessions/fz/gnss",
                          "/v1/sessions/fz/measurements"};
  int statuses_4xx = 0;
  for (int i = 0; i < 300; ++i) {
    std::string b;
    if (i % 3 == 0) {
      b.resize(rng() % 200);
      for (char& ch : b) ch = static_cast<char>(rng() & 0xff);
    } else {
      b = valid;
      const int edits = 1 + static_cast<int>(rng() % 6);
      for (int e = 0; e < edits; ++e) {
        const std::size_t pos = rng() % b.size();
        switch (rng() % 4) {
          case 0: b[pos] = static_cast<char>(rng() & 0xff); break;
          case 1: b.erase(pos, 1 + rng() % 20); break;
          case 2: b.insert(pos, (rng() & 1) ? "\"NaN\"" : "-1e999,"); break;
          default: b.insert(pos, (rng() & 1) ? "[" : "{\"x\":"); break;
        }
        if (b.empty()) b = "{";
      }
    }
    auto r = c.Post(routes[i % 4], b, "application/json");
    ASSERT_TRUE(r) << "server stopped answering at iteration " << i;
    EXPECT_LT(r->status, 500) << r->body;
    statuses_4xx += r->status >= 400 ? 1 : 0;
  }
  EXPECT_GT(statuses_4xx, 250);
  EXPECT_EQ(c.Get("/healthz")->status, 200);
}

// Parser-level fuzz (no sockets): many more iterations of the same idea.
TEST(ServerHttp, ParserFuzz) {
  const sim::SimData d = sim::simulate(testing::urbanSim(4, 1.0));
  const std::string valid = batchJson(testing::makeBatches(d, 3)[0], BatchShape::kMixed);
  std::mt19937_64 rng(7);
  int ok = 0;
  for (int i = 0; i < 20000; ++i) {
    std::string b = valid;
    for (int e = 0; e < 1 + static_cast<int>(rng() % 4); ++e) {
      b[rng() % b.size()] = static_cast<char>(rng() & 0xff);
    }
    Outcome<IngestBatch> p = json_codec::parseBatch(b, static_cast<BatchShape>(i % 3));
    Outcome<SessionSpec> s = json_codec::parseSessionSpec(b);
    ok += p.ok() ? 1 : 0;
    if (!p.ok()) {
      EXPECT_TRUE(p.error().kind == ErrorKind::kBadRequest || p.error().kind == ErrorKind::kInvalidValue);
    }
    if (!s.ok()) {
      EXPECT_NE(s.error().kind, ErrorKind::kInternal);
    }
  }
  EXPECT_GT(ok, 0);  // some mutations land in digits and still parse
}

std::vector<json> smoothedOverHttp(httplib::Client& c, const std::string& id) {
  auto r = c.Get("/v1/sessions/" + id + "/trajectory?kind=smoothed&format=json");
  EXPECT_TRUE(r && r->status == 200);
  return r ? body(r)["estimates"].get<std::vector<json>>() : std::vector<json>{};
}

// Full simulated streams over HTTP (3 sessions concurrently, /imu + /gnss for one,
// /measurements for the others) = the in-process estimator, to 1e-6 m (round-off:
// Eigen's kernels sum in an order that depends on buffer alignment).
TEST(ServerHttp, StreamsMatchInProcessEstimatorAndStayIndependent) {
  constexpr int kSessions = 3;
  Fixture f;
  std::vector<sim::SimData> data;
  for (int k = 0; k < kSessions; ++k) data.push_back(sim::simulate(testing::urbanSim(30 + k, 30.0)));
  {
    httplib::Client c = f.client();
    for (int k = 0; k < kSessions; ++k) {
      const EstimatorOptions o = testing::matchedOptions(data[k]);
      json spec = json::parse(createBody("h" + std::to_string(k), &o));
      // Session 0 posts IMU then GNSS separately: its reorder window (0.2 s > one
      // batch) lets each fix overtake the IMU samples after it, as in rtfgo-replay.
      if (k == 0) spec["late_tolerance_s"] = 0.2;
      ASSERT_EQ(c.Post("/v1/sessions", spec.dump(), "application/json")->status, 201);
    }
  }
  std::atomic<int> errors{0};
  std::vector<std::thread> th;
  for (int k = 0; k < kSessions; ++k) {
    th.emplace_back([&, k] {
      httplib::Client c = f.client();
      const std::string base = "/v1/sessions/h" + std::to_string(k);
      std::vector<IngestBatch> batches = testing::makeBatches(data[k], 10);
      std::uint64_t seq = 0;
      for (IngestBatch& b : batches) {
        if (k == 0) {  // separate endpoints, own sequence numbers
          IngestBatch imu = b, gnss = b;
          imu.gnss.clear();
          imu.seq = ++seq;
          auto r = c.Post(base + "/imu", batchJson(imu, BatchShape::kImu), "application/json");
          if (!r || r->status != 200) ++errors;
          if (!b.gnss.empty()) {
            gnss.imu.clear();
            gnss.seq = ++seq;
            auto g = c.Post(base + "/gnss", batchJson(gnss, BatchShape::kGnss), "application/json");
            if (!g || g->status != 200) ++errors;
          }
        } else {
          auto r = c.Post(base + "/measurements", batchJson(b, BatchShape::kMixed), "application/json");
          if (!r || r->status != 200 || !body(r)["rejected"].empty()) ++errors;
        }
      }
      IngestBatch end;
      end.seq = (k == 0 ? seq : batches.size()) + 1;  // the next seq (a jump is bounded by max_seq_jump)
      end.end_of_stream = true;
      auto r = c.Post(base + "/measurements", batchJson(end, BatchShape::kMixed), "application/json");
      if (!r || r->status != 200 || body(r)["finished"] != true) ++errors;
    });
  }
  for (std::thread& t : th) t.join();
  EXPECT_EQ(errors.load(), 0);
  httplib::Client c = f.client();
  for (int k = 0; k < kSessions; ++k) {
    const std::vector<Estimate> ref = testing::referenceSmoothed(data[k], testing::matchedOptions(data[k]));
    const std::vector<json> got = smoothedOverHttp(c, "h" + std::to_string(k));
    ASSERT_EQ(ref.size(), got.size());
    ASSERT_GT(ref.size(), 10u);
    for (std::size_t i = 0; i < ref.size(); ++i) {
      EXPECT_EQ(got[i]["t_ns"].get<TimeNs>(), ref[i].t_ns);
      const Eigen::Vector3d p(got[i]["p_w_b_enu_m"][0], got[i]["p_w_b_enu_m"][1], got[i]["p_w_b_enu_m"][2]);
      EXPECT_LT((p - ref[i].p_w_b).norm(), 1e-6) << "session " << k << " estimate " << i;
      EXPECT_TRUE(got[i]["latency"].contains("queue_s"));
      EXPECT_TRUE(got[i]["latency"].contains("refined_epochs"));
    }
  }
  // Other formats of the same trajectory.
  auto csv = c.Get("/v1/sessions/h1/trajectory?kind=smoothed&format=csv");
  ASSERT_EQ(csv->status, 200);
  EXPECT_EQ(csv->body.rfind("t_gps_s,kind,status", 0), 0u);
  auto pos = c.Get("/v1/sessions/h1/trajectory?format=pos");
  ASSERT_EQ(pos->status, 200);
  EXPECT_EQ(pos->body.rfind("%", 0), 0u);
  auto geo = c.Get("/v1/sessions/h1/trajectory?format=geojson");
  ASSERT_EQ(geo->status, 200);
  EXPECT_EQ(body(geo)["features"][0]["geometry"]["type"], "LineString");
  auto rt = c.Get("/v1/sessions/h1/trajectory?kind=realtime");
  ASSERT_EQ(rt->status, 200);
  EXPECT_GT(body(rt)["estimates"].size(), 10u);
  expectError(c.Get("/v1/sessions/h1/trajectory?format=kml"), 400, "bad_request", "format");
  expectError(c.Get("/v1/sessions/h1/trajectory?from=20&to=10"), 422, "invalid_value", "from");
  auto e = c.Get("/v1/sessions/h1/estimate");
  ASSERT_EQ(e->status, 200);
  EXPECT_TRUE(body(e).contains("latency"));
}

// A real dataset (tests/data/drive-0708, ~9 min) streamed over HTTP gives
// rtfgo-replay's smoothed trajectory (tau 2), estimate by estimate.
TEST(ServerHttp, DatasetOverHttpMatchesRtfgoReplay) {
  const char* env = std::getenv("RTFGO_SOURCE_DIR");
  const std::string file = __FILE__;
  const std::string root = env != nullptr ? env : file.substr(0, file.rfind("/tests/"));
  const std::string dir = root + "/tests/data/drive-0708";
  if (access((dir + "/imu.csv").c_str(), R_OK) != 0) GTEST_SKIP() << "no dataset at " << dir;
  // No wall-time cap on solves, so both runs are deterministic whatever the machine load.
  const std::string cfg_path = ::testing::TempDir() + "/server_http_test_estimator.json";
  {
    std::ofstream cfg(cfg_path);
    cfg << R"({"max_solve_time_s": 10.0})";
  }
  replay::ReplayConfig rc;
  rc.dataset_dir = dir;
  rc.config_path = cfg_path;
  rc.tau = 2;
  Result<replay::ReplayResult> ref = replay::runReplay(rc);
  ASSERT_TRUE(ref.ok()) << ref.status().toString();
  ASSERT_GT(ref->outputs.size(), 100u);
  Result<std::vector<ImuSample>> imu = io::readImuCsv(dir + "/imu.csv");
  Result<std::vector<GnssFix>> gnss = io::readGnss(dir + "/gnss.pos");
  ASSERT_TRUE(imu.ok() && gnss.ok());

  Fixture f;
  httplib::Client c = f.client();
  json spec = {{"vehicle_id", "drive-0708"}, {"options", json::parse(io::estimatorOptionsToJson(ref->options))}};
  ASSERT_EQ(c.Post("/v1/sessions", spec.dump(), "application/json")->status, 201);
  std::size_t g = 0;
  std::uint64_t seq = 0;
  int errors = 0;
  for (std::size_t i = 0; i < imu->size(); i += 10) {
    IngestBatch b;
    b.seq = ++seq;
    b.imu.assign(imu->begin() + static_cast<std::ptrdiff_t>(i),
                 imu->begin() + static_cast<std::ptrdiff_t>(std::min(imu->size(), i + 10)));
    for (; g < gnss->size() && gnss.value()[g].t_ns <= b.imu.back().t_ns; ++g) b.gnss.push_back(gnss.value()[g]);
    b.end_of_stream = i + 10 >= imu->size();
    auto r = c.Post("/v1/sessions/drive-0708/measurements", batchJson(b, BatchShape::kMixed), "application/json");
    if (!r || r->status != 200) ++errors;
  }
  EXPECT_EQ(errors, 0);
  const std::vector<json> got = smoothedOverHttp(c, "drive-0708");
  ASSERT_EQ(got.size(), ref->outputs.size());
  double worst_m = 0.0;
  for (std::size_t i = 0; i < got.size(); ++i) {
    ASSERT_EQ(got[i]["t_ns"].get<TimeNs>(), ref->outputs[i].t_ns) << i;
    const Eigen::Vector3d p(got[i]["p_w_b_enu_m"][0], got[i]["p_w_b_enu_m"][1], got[i]["p_w_b_enu_m"][2]);
    worst_m = std::max(worst_m, (p - ref->outputs[i].p_w_b).norm());
    EXPECT_EQ(got[i]["latency"]["tau"], 2);
  }
  EXPECT_LT(worst_m, 1e-6);
}

}  // namespace
}  // namespace rtfgo::server

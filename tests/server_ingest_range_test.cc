// Range checks at ingest (issue 15, finding 9): physically impossible IMU
// values, non-positive or absurd timestamps and samples far ahead of the
// session's newest one are refused synchronously in the batch's own answer
// (422 naming the field, nothing applied) - not accepted and rejected by the
// estimator in a later batch's ack; query times are plain decimal GPS seconds.
#include <gtest/gtest.h>

#include <Eigen/Core>
// clang-format off
#include <httplib.h>
// clang-format on
#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>

#include "server/test_http_server.h"

namespace rtfgo::server {
namespace {

using json = nlohmann::json;

constexpr std::int64_t kT0 = 1400000000LL * 1000000000LL;  // GPS ns
constexpr std::int64_t kDayNs = 86400LL * 1000000000LL;

ServerConfig config() {
  ServerConfig c;
  c.workers = 1;
  c.http_threads = 4;
  c.late_tolerance_s = 0.1;  // a reorder window: the estimator sees samples a batch later
  return c;
}

std::string imu(std::int64_t t_ns, const std::string& f_b = "[0, 0, 9.8]", const std::string& w_b = "[0, 0, 0]") {
  return "{\"t_ns\": " + std::to_string(t_ns) + ", \"f_b\": " + f_b + ", \"w_b\": " + w_b + "}";
}
std::string fix(std::int64_t t_ns) {
  return "{\"t_ns\": " + std::to_string(t_ns) + R"(, "lat_deg": 22, "lon_deg": 114, "h_m": 3, "sd_enu_m": [1, 1, 1]})";
}
std::string batch(int seq, const std::string& imu_items, const std::string& gnss_items = "") {
  return "{\"seq\": " + std::to_string(seq) + ", \"imu\": [" + imu_items + "], \"gnss\": [" + gnss_items + "]}";
}

struct Server : testing::LoopbackHttpServer {
  Server() : LoopbackHttpServer(config()), cli("127.0.0.1", port) {
    cli.set_read_timeout(10, 0);
    EXPECT_EQ(cli.Post("/v1/sessions", R"({"vehicle_id":"v"})", "application/json")->status, 201);
  }
  httplib::Result post(const std::string& body) {
    return cli.Post("/v1/sessions/v/measurements", body, "application/json");
  }
  json session() { return json::parse(cli.Get("/v1/sessions/v")->body); }
  httplib::Client cli;
};

void expectRefused(const httplib::Result& r, int status, const std::string& field) {
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, status) << r->body;
  const json j = json::parse(r->body, nullptr, false);
  ASSERT_TRUE(j.contains("error")) << r->body;
  EXPECT_EQ(j["error"]["field"], field) << r->body;
}

TEST(ServerIngestRange, ImpossibleImuValuesAreRefusedInTheirOwnAnswer) {
  Server s;
  ASSERT_EQ(s.post(batch(1, imu(kT0)))->status, 200);
  expectRefused(s.post(batch(2, imu(kT0 + 10000000, "[1e308, 0, 0]"))), 422, "imu[0].f_b");
  expectRefused(s.post(batch(2, imu(kT0 + 10000000, "[0, 0, 9.8]", "[0, 200, 0]"))), 422, "imu[0].w_b");
  expectRefused(s.post(batch(2, imu(kT0 + 10000000) + "," + imu(kT0 + 20000000, "[0, 0, -2000]"))), 422,
                "imu[1].f_b");
  EXPECT_EQ(s.session()["imu_accepted"], 1);
  // The next good batch is not answered with an earlier batch's deferred rejection.
  auto ok = s.post(batch(2, imu(kT0 + 10000000)));
  ASSERT_EQ(ok->status, 200) << ok->body;
  const json a = json::parse(ok->body);
  EXPECT_EQ(a["accepted"]["imu"], 1);
  EXPECT_TRUE(a["rejected"].empty()) << ok->body;
}

TEST(ServerIngestRange, NonPositiveAbsurdAndFarFutureTimesAreRefused) {
  Server s;
  expectRefused(s.post(batch(1, imu(0))), 422, "imu[0].t_ns");
  expectRefused(s.post(batch(1, imu(-5))), 422, "imu[0].t_ns");
  expectRefused(s.post(batch(1, imu(INT64_MAX))), 422, "imu[0].t_ns");
  expectRefused(s.post(R"({"seq": 1, "imu": [{"t_s": -1.5, "f_b": [0, 0, 9.8], "w_b": [0, 0, 0]}]})"), 422,
                "imu[0].t_s");
  expectRefused(s.post(batch(1, "", fix(0))), 422, "gnss[0].t_ns");
  ASSERT_EQ(s.post(batch(1, imu(kT0)))->status, 200);
  // A day ahead of the newest sample: refused, and the session does not move.
  expectRefused(s.post(batch(2, imu(kT0 + kDayNs))), 422, "imu[0].t_ns");
  expectRefused(s.post(batch(2, imu(kT0 + 10000000), fix(kT0 + kDayNs))), 422, "gnss[0].t_ns");
  const json info = s.session();
  EXPECT_EQ(info["imu_accepted"], 1);
  EXPECT_EQ(info["gnss_accepted"], 0);
  EXPECT_EQ(info["last_seq"], 1);
  // A jump inside the batch, after samples close to the newest, is refused too.
  expectRefused(s.post(batch(2, imu(kT0 + 10000000) + "," + imu(kT0 + kDayNs))), 422, "imu[1].t_ns");
  // Within max_time_jump_s is a gap, accepted.
  auto ok = s.post(batch(2, imu(kT0 + 10000000), fix(kT0 + 10000000)));
  ASSERT_EQ(ok->status, 200) << ok->body;
  EXPECT_EQ(json::parse(ok->body)["accepted"]["gnss"], 1);
  // A long batch of fixes 1 s apart spans more than max_time_jump_s (600 s): accepted.
  std::string fixes;
  for (int k = 1; k <= 700; ++k) fixes += (k > 1 ? "," : "") + fix(kT0 + k * 1000000000LL);
  auto long_batch = s.post(batch(3, "", fixes));
  ASSERT_EQ(long_batch->status, 200) << long_batch->body.substr(0, 300);
  EXPECT_EQ(json::parse(long_batch->body)["accepted"]["gnss"], 700);
}

TEST(ServerIngestRange, QueryTimesArePlainDecimalSeconds) {
  Server s;
  ASSERT_EQ(s.post(batch(1, imu(kT0) + "," + imu(kT0 + 10000000) + "," + imu(kT0 + 200000000)))->status, 200);
  for (const char* bad : {"-1", "0x10", "inf", "nan", "+5", " 5", "5 ", "1,5", "1.", ".5", ""}) {
    auto r = s.cli.Get((std::string("/v1/sessions/v/estimate?t=") + bad).c_str());
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 400) << "t=" << bad << ": " << r->body;
  }
  for (const char* bad : {"-1", "0x10"}) {
    auto r = s.cli.Get((std::string("/v1/sessions/v/trajectory?from=") + bad).c_str());
    EXPECT_EQ(r->status, 400) << "from=" << bad;
  }
  EXPECT_EQ(s.cli.Get("/v1/sessions/v/trajectory?from=0&to=1400000001.5")->status, 200);
  EXPECT_EQ(s.cli.Get("/v1/sessions/v/estimate?t=1400000000.01")->status, 200);
  EXPECT_EQ(s.cli.Get("/v1/sessions/v/estimate?t=1e300")->status, 422);
}

}  // namespace
}  // namespace rtfgo::server

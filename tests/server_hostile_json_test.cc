// Hostile request bodies (issue 15, findings 1, 5, 6): a body nested 100,000
// deep, an object with 200,000 keys and batch keys that the route would not
// read are answered 400 naming the limit or the field, by the real server on
// 127.0.0.1; the server keeps serving afterwards.
#include <gtest/gtest.h>

#include <Eigen/Core>
// clang-format off
#include <httplib.h>
// clang-format on
#include <nlohmann/json.hpp>

#include <string>

#include "server/json_codec.h"
#include "server/json_limits.h"
#include "server/test_http_server.h"

namespace rtfgo::server {
namespace {

using json = nlohmann::json;

ServerConfig config() { return testing::hostileTestConfig(); }

httplib::Client client(int port) {
  httplib::Client cli("127.0.0.1", port);
  cli.set_read_timeout(30, 0);
  return cli;
}

// {"a":{"a":...1...}} nested `depth` objects deep.
std::string nested(std::size_t depth) {
  std::string s;
  s.reserve(depth * 6 + 1);
  for (std::size_t i = 0; i < depth; ++i) s += "{\"a\":";
  s += "1";
  s.append(depth, '}');
  return s;
}

// "k0":0,"k1":0,... (n distinct keys, no braces).
std::string manyKeys(std::size_t n) {
  std::string s;
  s.reserve(n * 12);
  for (std::size_t i = 0; i < n; ++i) s += (i > 0 ? ",\"k" : "\"k") + std::to_string(i) + "\":0";
  return s;
}

void expect400(const httplib::Result& r, const std::string& message_part, const std::string& field = "*") {
  ASSERT_TRUE(r) << "no response (server crashed?)";
  EXPECT_EQ(r->status, 400) << r->body.substr(0, 300);
  const json j = json::parse(r->body, nullptr, false);
  ASSERT_TRUE(j.contains("error")) << r->body.substr(0, 300);
  EXPECT_EQ(j["error"]["code"], "bad_request");
  EXPECT_NE(j["error"]["message"].get<std::string>().find(message_part), std::string::npos) << r->body;
  if (field != "*") {
    EXPECT_EQ(j["error"]["field"], field) << r->body;
  }
}

TEST(ServerHostileJson, OptionsNested100000DeepAre400AndTheServerLives) {
  testing::LoopbackHttpServer s(config());
  httplib::Client c = client(s.port);
  const std::string body = "{\"vehicle_id\":\"deep\",\"options\":" + nested(100000) + "}";
  expect400(c.Post("/v1/sessions", body, "application/json"), "nested deeper than the limit of 64");
  // Deep arrays in an ingest body, and unbalanced openers, are refused the same way.
  expect400(c.Post("/v1/sessions", std::string(100000, '['), "application/json"), "nested deeper");
  ASSERT_EQ(c.Post("/v1/sessions", R"({"vehicle_id":"car"})", "application/json")->status, 201);
  expect400(c.Post("/v1/sessions/car/measurements", "{\"seq\":1,\"imu\":" + std::string(100000, '[') + "}",
                   "application/json"),
            "nested deeper");
  auto h = c.Get("/healthz");
  ASSERT_TRUE(h);
  EXPECT_EQ(h->status, 200);
}

TEST(ServerHostileJson, DepthLimitIsExactAndIgnoresBracketsInStrings) {
  EXPECT_FALSE(json_codec::checkJsonLimits(nested(json_codec::kMaxJsonDepth)));
  EXPECT_TRUE(json_codec::checkJsonLimits(nested(json_codec::kMaxJsonDepth + 1)));
  // Brackets, colons and escaped quotes inside strings are text, not structure.
  const std::string in_string = "{\"a\":\"" + std::string(1000, '[') + "\\\"" + std::string(2000, ':') + "\"}";
  EXPECT_FALSE(json_codec::checkJsonLimits(in_string));
  // A valid session body with options nested within the limit still parses.
  Outcome<SessionSpec> ok = json_codec::parseSessionSpec("{\"vehicle_id\":\"v\",\"options\":" + nested(10) + "}");
  ASSERT_TRUE(ok.ok());
  EXPECT_TRUE(ok->options_json.has_value());
}

TEST(ServerHostileJson, ObjectWith200000KeysIs400NamingTheKeyLimit) {
  testing::LoopbackHttpServer s(config());
  httplib::Client c = client(s.port);
  ASSERT_EQ(c.Post("/v1/sessions", R"({"vehicle_id":"car"})", "application/json")->status, 201);
  const std::string keys = manyKeys(200000);
  expect400(c.Post("/v1/sessions/car/measurements", "{\"seq\":1," + keys + "}", "application/json"),
            "more than the limit of 1024 keys");
  expect400(c.Post("/v1/sessions", "{\"vehicle_id\":\"x\",\"options\":{" + keys + "}}", "application/json"),
            "more than the limit of 1024 keys");
  // At the limit the body is parsed (and its unknown keys reported by name).
  EXPECT_FALSE(json_codec::checkJsonLimits("{" + manyKeys(json_codec::kMaxJsonObjectKeys) + "}"));
  EXPECT_TRUE(json_codec::checkJsonLimits("{" + manyKeys(json_codec::kMaxJsonObjectKeys + 1) + "}"));
  expect400(c.Post("/v1/sessions/car/measurements", "{\"seq\":1," + manyKeys(1000) + "}", "application/json"),
            "unknown field", "k0");
}

TEST(ServerHostileJson, BatchKeysTheRouteDoesNotReadAre400NotDropped) {
  testing::LoopbackHttpServer s(config());
  httplib::Client c = client(s.port);
  ASSERT_EQ(c.Post("/v1/sessions", R"({"vehicle_id":"car"})", "application/json")->status, 201);
  const std::string imu = R"([{"t_ns": 1000000000, "f_b": [0, 0, 9.8], "w_b": [0, 0, 0]}])";
  const std::string fix = R"([{"t_ns": 1000000000, "lat_deg": 22, "lon_deg": 114, "h_m": 3, "sd_enu_m": [1, 1, 1]}])";
  expect400(c.Post("/v1/sessions/car/measurements", "{\"seq\":1,\"samples\":" + imu + "}", "application/json"),
            "not read by this route", "samples");
  expect400(c.Post("/v1/sessions/car/measurements", "{\"seq\":1,\"fixes\":" + fix + "}", "application/json"),
            "not read by this route", "fixes");
  expect400(c.Post("/v1/sessions/car/imu", "{\"seq\":1,\"imu\":" + imu + "}", "application/json"),
            "not read by this route", "imu");
  expect400(c.Post("/v1/sessions/car/imu", "{\"seq\":1,\"samples\":[],\"gnss\":" + fix + "}", "application/json"),
            "not read by this route", "gnss");
  expect400(c.Post("/v1/sessions/car/gnss", "{\"seq\":1,\"fixes\":[],\"samples\":" + imu + "}", "application/json"),
            "not read by this route", "samples");
  // Nothing was applied; the same seq with the route's own keys is accepted.
  auto ok = c.Post("/v1/sessions/car/measurements", "{\"seq\":1,\"imu\":" + imu + "}", "application/json");
  ASSERT_TRUE(ok);
  ASSERT_EQ(ok->status, 200) << ok->body;
  EXPECT_EQ(json::parse(ok->body)["accepted"]["imu"], 1);
}

}  // namespace
}  // namespace rtfgo::server

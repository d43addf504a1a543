// HTTP protocol edges (issue 15, finding 10) on the real server over 127.0.0.1:
// every error answer is counted in rtfgo_errors_total (also httplib's own
// 404/413), a body without a length is refused at once (411) instead of being
// read until the read timeout, a non-JSON Content-Type is 415, an estimate
// without a solution carries no made-up numbers (null, as in the acks), and an
// existing route answers other methods with 405 and an Allow header.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <Eigen/Core>
// clang-format off
#include <httplib.h>
// clang-format on
#include <nlohmann/json.hpp>

#include <regex>
#include <string>

#include "server/test_http_server.h"

namespace rtfgo::server {
namespace {

using json = nlohmann::json;

ServerConfig config() {
  ServerConfig c = testing::hostileTestConfig();
  c.max_payload_bytes = 1024;
  c.http_read_timeout_s = 3.0;
  return c;
}

struct Server : testing::LoopbackHttpServer {
  Server() : LoopbackHttpServer(config()), cli("127.0.0.1", port) { cli.set_read_timeout(10, 0); }
  double errors(const std::string& code) {
    const std::string text = cli.Get("/metrics")->body;
    std::smatch m;
    const std::regex re("rtfgo_errors_total\\{code=\"" + code + "\"\\} ([0-9]+)");
    return std::regex_search(text, m, re) ? std::stod(m[1]) : -1.0;
  }
  httplib::Client cli;
};

// Sends `request` on a fresh connection and returns the status line (bounded by a 10 s receive timeout).
std::string rawStatusLine(int port, const std::string& request) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  timeval tv{10, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  std::string got;
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 &&
      ::send(fd, request.data(), request.size(), 0) == static_cast<ssize_t>(request.size())) {
    char buf[512];
    while (got.find("\r\n") == std::string::npos) {
      const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
      if (n <= 0) break;
      got.append(buf, static_cast<std::size_t>(n));
    }
  }
  ::close(fd);
  return got.substr(0, got.find("\r\n"));
}

TEST(ServerHttpProtocol, EveryErrorIsCountedIncludingTheHttpLayersOwn) {
  Server s;
  const double nf = s.errors("not_found"), big = s.errors("payload_too_large");
  ASSERT_GE(nf, 0.0);
  EXPECT_EQ(s.cli.Get("/no/such/route")->status, 404);
  EXPECT_EQ(s.cli.Get("/v1/sessions/nobody")->status, 404);
  EXPECT_EQ(s.cli.Post("/v1/sessions", std::string(2048, ' '), "application/json")->status, 413);
  EXPECT_EQ(s.errors("not_found"), nf + 2);
  EXPECT_EQ(s.errors("payload_too_large"), big + 1);
  const double bad = s.errors("bad_request");
  EXPECT_EQ(s.cli.Post("/v1/sessions", "{", "application/json")->status, 400);
  EXPECT_EQ(s.errors("bad_request"), bad + 1);
}

TEST(ServerHttpProtocol, BodyWithoutLengthIs411NotReadUntilTheTimeout) {
  Server s;
  const std::string head = "POST /v1/sessions HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n";
  EXPECT_EQ(rawStatusLine(s.port, head + "\r\n{\"vehicle_id\":\"a\"}"), "HTTP/1.1 411 Length Required");
  EXPECT_EQ(s.errors("length_required"), 1.0);
  // Chunked bodies carry their length: accepted.
  const std::string chunk = "{\"vehicle_id\":\"b\"}";
  char size_hex[16];
  std::snprintf(size_hex, sizeof size_hex, "%zx", chunk.size());
  const std::string chunked = head + "Transfer-Encoding: chunked\r\n\r\n" + size_hex + "\r\n" + chunk + "\r\n0\r\n\r\n";
  EXPECT_EQ(rawStatusLine(s.port, chunked), "HTTP/1.1 201 Created");
}

TEST(ServerHttpProtocol, NonJsonContentTypeIs415) {
  Server s;
  for (const char* type : {"text/plain", "application/x-www-form-urlencoded", "application/xml"}) {
    auto r = s.cli.Post("/v1/sessions", R"({"vehicle_id":"a"})", type);
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 415) << type;
    EXPECT_EQ(json::parse(r->body)["error"]["code"], "unsupported_media_type") << r->body;
  }
  EXPECT_EQ(s.cli.Post("/v1/sessions", R"({"vehicle_id":"a"})", "application/json; charset=utf-8")->status, 201);
  EXPECT_EQ(s.cli.Post("/v1/sessions/a/imu", R"({"seq":1,"samples":[]})", "text/csv")->status, 415);
  EXPECT_EQ(s.errors("unsupported_media_type"), 4.0);
}

TEST(ServerHttpProtocol, EstimateWithoutASolutionHasNoMadeUpNumbers) {
  Server s;
  ASSERT_EQ(s.cli.Post("/v1/sessions", R"({"vehicle_id":"a"})", "application/json")->status, 201);
  auto g = s.cli.Get("/v1/sessions/a/estimate");
  ASSERT_EQ(g->status, 200) << g->body;
  json e = json::parse(g->body);
  EXPECT_EQ(e["status"], "initializing");
  for (const char* k : {"t_ns", "lat_deg", "lon_deg", "h_m", "p_w_b_enu_m", "v_w_enu_mps", "q_w_b_xyzw"}) {
    EXPECT_TRUE(e[k].is_null()) << k << " = " << e[k];
  }
  // IMU only (no fix): still no solution; the ack and the estimate say the same.
  auto a = s.cli.Post("/v1/sessions/a/imu",
                      R"({"seq":1,"samples":[{"t_ns":1400000000000000000,"f_b":[0,0,9.8],"w_b":[0,0,0]}]})",
                      "application/json");
  ASSERT_EQ(a->status, 200) << a->body;
  const json cur = json::parse(a->body)["current"];
  e = json::parse(s.cli.Get("/v1/sessions/a/estimate")->body);
  EXPECT_NE(e["status"], "fused");
  EXPECT_NE(e["status"], "propagating");
  EXPECT_TRUE(e["lat_deg"].is_null()) << e.dump();
  EXPECT_TRUE(e["p_w_b_enu_m"].is_null()) << e.dump();
  EXPECT_EQ(e["t_ns"], 1400000000000000000LL);
  ASSERT_TRUE(cur.is_object()) << a->body;
  EXPECT_EQ(cur["status"], e["status"]);
  EXPECT_TRUE(cur["lat_deg"].is_null()) << cur.dump();
}

TEST(ServerHttpProtocol, OtherMethodsOnExistingRoutesAre405WithAllow) {
  Server s;
  ASSERT_EQ(s.cli.Post("/v1/sessions", R"({"vehicle_id":"a"})", "application/json")->status, 201);
  auto check = [](const httplib::Result& r, const std::string& allow) {
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 405) << r->body;
    EXPECT_EQ(r->get_header_value("Allow"), allow);
    EXPECT_EQ(json::parse(r->body, nullptr, false)["error"]["code"], "method_not_allowed") << r->body;
  };
  check(s.cli.Put("/v1/sessions/a", "{}", "application/json"), "GET, DELETE");
  check(s.cli.Patch("/v1/sessions/a", "{}", "application/json"), "GET, DELETE");
  check(s.cli.Options("/v1/sessions/a/imu"), "POST");
  check(s.cli.Delete("/v1/sessions"), "GET, POST");
  check(s.cli.Get("/v1/sessions/a/measurements"), "POST");
  check(s.cli.Post("/v1/sessions/a/estimate", "{}", "application/json"), "GET");
  check(s.cli.Post("/healthz", "{}", "application/json"), "GET");
  EXPECT_EQ(s.cli.Put("/v1/nothing", "{}", "application/json")->status, 404);
  EXPECT_EQ(s.errors("method_not_allowed"), 7.0);
}

}  // namespace
}  // namespace rtfgo::server

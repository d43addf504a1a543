// What rtfgo-server serves besides the JSON API: the contract at /openapi.json
// (the source file, no token needed), the /docs page (Redoc, bundled at build
// time; rendered in headless Chromium driven by playwright-core, skipped when
// node, chromium or the bundle are missing) and an estimate as NMEA sentences
// (GET .../estimate?format=nmea) whose class is the one of the fixes fed in.
#include <gtest/gtest.h>

#include <Eigen/Core>  // before httplib: its <resolv.h> defines _res, a name Eigen uses
// clang-format off
#include <httplib.h>
// clang-format on
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "rtfgo/io/config_json.h"
#include "io/nmea_sentence.h"
#include "server/api_docs.h"
#include "server/json_codec.h"
#include "server/test_http_server.h"
#include "server/test_support.h"
#include "tests/support/test_files.h"

#ifndef RTFGO_NODE_MODULES
#define RTFGO_NODE_MODULES ""
#endif

namespace rtfgo::server {
namespace {

using json = nlohmann::json;

struct Fixture : testing::LoopbackHttpServer {
  explicit Fixture(const ServerConfig& c = base()) : LoopbackHttpServer(c) {}
  static ServerConfig base() {
    ServerConfig c;
    c.workers = 1;
    c.http_threads = 4;
    c.late_tolerance_s = 0.0;
    c.auth_token = "s3cret";  // the contract and the page are public all the same
    return c;
  }
  httplib::Client client() {
    httplib::Client cli("127.0.0.1", port);
    cli.set_read_timeout(30, 0);
    return cli;
  }
};

TEST(ServerApiDocs, OpenApiJsonIsTheContract) {
  Fixture f;
  httplib::Client c = f.client();
  auto r = c.Get("/openapi.json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(r->get_header_value("Content-Type"), "application/json");
  std::ifstream in(test::sourceDir() + "/proto/openapi.json");
  const json file = json::parse(in, nullptr, false);
  const json served = json::parse(r->body, nullptr, false);
  ASSERT_FALSE(served.is_discarded());
  EXPECT_EQ(served, file);
  EXPECT_EQ(served["info"]["title"], "rtfgo-server HTTP JSON API");
  EXPECT_EQ(c.Post("/openapi.json", "{}", "application/json")->status, 405);
}

TEST(ServerApiDocs, DocsPageLoadsOnlyFromThisServer) {
  Fixture f;
  httplib::Client c = f.client();
  auto r = c.Get("/docs");
  ASSERT_TRUE(r);
  if (api_docs::redocBundle().empty()) {
    EXPECT_EQ(r->status, 404);
    EXPECT_NE(r->body.find("RTFGO_API_DOCS"), std::string::npos) << r->body;
    GTEST_SKIP() << "built without -DRTFGO_API_DOCS=ON: /docs says so (404)";
  }
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(r->get_header_value("Content-Type"), "text/html; charset=utf-8");
  EXPECT_EQ(r->body.find("http://"), std::string::npos) << r->body;
  EXPECT_EQ(r->body.find("https://"), std::string::npos) << r->body;
  auto js = c.Get("/docs/redoc.standalone.js");
  ASSERT_TRUE(js);
  EXPECT_EQ(js->status, 200);
  EXPECT_GT(js->body.size(), 100000u);
  EXPECT_EQ(js->body.find("https://cdn."), std::string::npos);  // its one CDN load was inlined at build time
}

// The page rendered by a real browser: title and operations from the contract,
// no console error, no failed request, nothing requested from another host.
TEST(ServerApiDocs, DocsPageRendersInHeadlessChromium) {
  if (api_docs::redocBundle().empty()) GTEST_SKIP() << "built without -DRTFGO_API_DOCS=ON";
  const std::string modules = RTFGO_NODE_MODULES;
  if (modules.empty() || std::system(("test -d " + modules + "/playwright-core").c_str()) != 0) {
    GTEST_SKIP() << "playwright-core not installed by the build (RTFGO_API_DOCS)";
  }
  if (std::system("command -v node >/dev/null 2>&1") != 0) GTEST_SKIP() << "node not installed";
  std::string chromium;
  for (const char* p : {"/usr/bin/chromium", "/usr/bin/chromium-browser"}) {
    if (std::system((std::string("test -x ") + p).c_str()) == 0) chromium = p;
  }
  if (chromium.empty()) GTEST_SKIP() << "chromium not installed (Debian chromium)";
  Fixture f;
  const std::string out = test::tempPath("apidocs", "check.json");
  const std::string cmd = "NODE_PATH=" + modules + " node " + test::sourceDir() + "/tests/support/docs_page_check.js " +
                          f.url() + " " + chromium + " > " + out + " 2>&1";
  const int rc = std::system(cmd.c_str());
  std::ifstream in(out);
  std::stringstream ss;
  ss << in.rdbuf();
  ASSERT_EQ(rc, 0) << ss.str();
  const json j = json::parse(ss.str(), nullptr, false);
  ASSERT_TRUE(j.is_object()) << ss.str();
  EXPECT_NE(j["title"].get<std::string>().find("rtfgo-server HTTP JSON API"), std::string::npos) << ss.str();
  bool has_estimate = false;
  for (const json& op : j["operations"])
    has_estimate |= op.get<std::string>().find("Current estimate") != std::string::npos;
  EXPECT_TRUE(has_estimate) << ss.str();
  EXPECT_TRUE(j["consoleErrors"].empty()) << ss.str();
  EXPECT_TRUE(j["failed"].empty()) << ss.str();
  EXPECT_TRUE(j["external"].empty()) << ss.str();
}

TEST(ServerApiDocs, EstimateAsNmea) {
  Fixture f;
  httplib::Client c = f.client();
  c.set_bearer_token_auth("s3cret");
  sim::SimData d = sim::simulate(testing::urbanSim(7, 12.0));
  for (GnssFix& g : d.gnss) g.quality = 4;  // DGPS fixes in: a DGPS-class output
  const EstimatorOptions o = testing::matchedOptions(d);
  const json spec = {{"vehicle_id", "n"}, {"options", json::parse(io::estimatorOptionsToJson(o))}};
  ASSERT_EQ(c.Post("/v1/sessions", spec.dump(), "application/json")->status, 201);
  for (const IngestBatch& b : testing::makeBatches(d, 20)) {
    auto r = c.Post("/v1/sessions/n/measurements", json_codec::batchJson(b, json_codec::BatchShape::kMixed),
                    "application/json");
    ASSERT_TRUE(r && r->status == 200) << (r ? r->body : "no response");
  }
  auto j = c.Get("/v1/sessions/n/estimate");
  ASSERT_TRUE(j && j->status == 200);
  const json e = json::parse(j->body);
  ASSERT_TRUE(e["status"] == "fused" || e["status"] == "propagating") << j->body;
  EXPECT_EQ(e["gnss_quality"], 4) << j->body;
  ASSERT_TRUE(e["cov_p_enu_m2"].is_array()) << j->body;
  const double t_s = e["t_ns"].get<double>() * 1e-9;
  auto r = c.Get("/v1/sessions/n/estimate?format=nmea&t=" + std::to_string(t_s));
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  EXPECT_EQ(r->get_header_value("Content-Type"), "text/plain");
  std::istringstream lines(r->body);
  std::string line;
  int gga = 0, rmc = 0, gst = 0;
  while (std::getline(lines, line)) {
    std::string_view payload;
    ASSERT_TRUE(io::nmea::checkFrame(line, &payload).ok()) << line;
    io::nmea::Sentence s;
    ASSERT_TRUE(io::nmea::decodeSentence(payload, &s).ok()) << line;
    if (const auto* g = std::get_if<io::nmea::Gga>(&s)) {
      ++gga;
      EXPECT_EQ(g->quality, 2) << line;  // NMEA DGPS
      EXPECT_NEAR(g->lat_deg, e["lat_deg"].get<double>(), 1e-6) << line;
      EXPECT_NEAR(g->lon_deg, e["lon_deg"].get<double>(), 1e-6) << line;
    } else if (std::holds_alternative<io::nmea::Rmc>(s)) {
      ++rmc;
    } else if (const auto* st = std::get_if<io::nmea::Gst>(&s)) {
      ++gst;
      EXPECT_NEAR(st->sd_alt_m, std::sqrt(e["cov_p_enu_m2"][2][2].get<double>()), 1e-4) << line;
    }
  }
  EXPECT_EQ(gga, 1);
  EXPECT_EQ(rmc, 1);
  EXPECT_EQ(gst, 1);
  auto bad = c.Get("/v1/sessions/n/estimate?format=xml");
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status, 400);
  EXPECT_NE(bad->body.find("format"), std::string::npos);
}

}  // namespace
}  // namespace rtfgo::server

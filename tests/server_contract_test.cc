// The server against its written contract, proto/openapi.json: every response
// of a scripted session (success and error paths) must have a status listed
// for its operation and a body valid against the listed schema (a small
// validator: type, nullable, allOf, required, properties, items, enum,
// min/maxItems), each body under the media type of its Content-Type (csv, pos
// and geojson trajectories included); and the document's own rules that
// redocly lint checks in CI (.ci/run) and that a code generator relies on.
#include <gtest/gtest.h>

#include <Eigen/Core>
// clang-format off
#include <httplib.h>
// clang-format on
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <fstream>
#include <functional>
#include <regex>

#include "server/http_server.h"
#include "server/json_codec.h"
#include "server/test_support.h"

namespace rtfgo::server {
namespace {

using json = nlohmann::json;

json loadContract() {
  const char* env = std::getenv("RTFGO_SOURCE_DIR");
  std::string root = env != nullptr ? env : std::string(__FILE__).substr(0, std::string(__FILE__).rfind("/tests/"));
  std::ifstream in(root + "/proto/openapi.json");
  return json::parse(in, nullptr, false);
}

class Validator {
 public:
  explicit Validator(const json& spec) : spec_(spec) {}
  const json& resolve(const json& s) const {
    if (!s.contains("$ref")) return s;
    const std::string ref = s["$ref"];
    return spec_["components"]["schemas"][ref.substr(ref.rfind('/') + 1)];
  }
  // Returns "" if valid, else the first problem with its path.
  std::string check(const json& v, const json& schema_in, const std::string& at) const {
    if (!schema_in.is_object()) return at + ": schema is not an object (contract error)";
    const bool nullable = schema_in.value("nullable", false);
    const json& s = resolve(schema_in);
    if (!s.is_object()) return at + ": unresolved schema " + schema_in.dump();
    if (v.is_null() && (nullable || s.value("nullable", false))) return "";
    if (s.contains("allOf")) {
      for (const json& sub : s["allOf"]) {
        std::string e = check(v, sub, at);
        if (!e.empty()) return e;
      }
    }
    const std::string type = s.value("type", "");
    auto fail = [&](const std::string& m) { return at + ": " + m; };
    if (type == "object" && !v.is_object()) return fail("not an object");
    if (type == "array" && !v.is_array()) return fail("not an array");
    if (type == "string" && !v.is_string()) return fail("not a string");
    if (type == "integer" && !v.is_number_integer()) return fail("not an integer");
    if (type == "number" && !v.is_number()) return fail("not a number");
    if (type == "boolean" && !v.is_boolean()) return fail("not a boolean");
    if (s.contains("enum") && std::find(s["enum"].begin(), s["enum"].end(), v) == s["enum"].end()) {
      return fail("not in enum: " + v.dump());
    }
    if (v.is_object()) {
      const json none = json::object();
      const json& required = s.contains("required") ? s["required"] : none;
      for (const auto& r : required) {
        if (!v.contains(r.get<std::string>())) return fail("missing required '" + r.get<std::string>() + "'");
      }
      const json& props = s.contains("properties") ? s["properties"] : none;
      for (const auto& [k, sub] : props.items()) {
        if (v.contains(k)) {
          std::string e = check(v[k], sub, at + "." + k);
          if (!e.empty()) return e;
        }
      }
    }
    if (v.is_array()) {
      if (s.contains("minItems") && v.size() < s["minItems"].get<std::size_t>()) return fail("too few items");
      if (s.contains("maxItems") && v.size() > s["maxItems"].get<std::size_t>()) return fail("too many items");
      if (s.contains("items")) {
        for (std::size_t i = 0; i < v.size(); ++i) {
          std::string e = check(v[i], s["items"], at + "[" + std::to_string(i) + "]");
          if (!e.empty()) return e;
        }
      }
    }
    return "";
  }

 private:
  const json& spec_;
};

class ContractClient {
 public:
  ContractClient(const json& spec, int port) : spec_(spec), validator_(spec), cli_("127.0.0.1", port) {}
  // Finds the operation for (method, path), checks the status is documented and the body matches.
  void expect(const char* method, const std::string& path, const httplib::Result& r, int want_status) {
    ASSERT_TRUE(r) << method << " " << path;
    EXPECT_EQ(r->status, want_status) << method << " " << path << " -> " << r->body;
    const std::string bare = path.substr(0, path.find('?'));
    const json* op = nullptr;
    for (const auto& [tmpl, ops] : spec_["paths"].items()) {
      const std::regex re("^" + std::regex_replace(tmpl, std::regex(R"(\{[^}]+\})"), "[^/]+") + "$");
      if (std::regex_match(bare, re) && ops.contains(method)) op = &ops[method];
    }
    ASSERT_NE(op, nullptr) << "operation not in the contract: " << method << " " << bare;
    const std::string code = std::to_string(r->status);
    ASSERT_TRUE((*op)["responses"].contains(code)) << method << " " << bare << ": status " << code
                                                   << " not documented";
    ++checked;
    const json& resp = (*op)["responses"][code];
    if (!resp.contains("content")) return;
    const std::string type = r->get_header_value("Content-Type").substr(0, r->get_header_value("Content-Type").find(';'));
    ASSERT_TRUE(resp["content"].contains(type)) << method << " " << path << ": media type " << type << " not documented";
    const json& schema = resp["content"][type]["schema"];
    if (type.find("json") == std::string::npos) {
      EXPECT_EQ(schema.value("type", ""), "string") << method << " " << path;
      return;
    }
    const json body = json::parse(r->body, nullptr, false);
    ASSERT_FALSE(body.is_discarded()) << r->body;
    const std::string err = validator_.check(body, schema, "body");
    EXPECT_EQ(err, "") << method << " " << path;
  }
  httplib::Client& http() { return cli_; }
  int checked = 0;

 private:
  const json& spec_;
  Validator validator_;
  httplib::Client cli_;
};

TEST(ServerContract, ResponsesMatchOpenApi) {
  const json spec = loadContract();
  ASSERT_FALSE(spec.is_discarded()) << "proto/openapi.json missing or invalid";
  ServerConfig cfg;
  cfg.workers = 2;
  cfg.http_threads = 4;
  cfg.late_tolerance_s = 0.0;
  cfg.max_batch_samples = 100;
  cfg.max_queued_samples = 200;
  Service svc(cfg, nullptr);
  HttpServer http(&svc);
  Result<int> port = http.start(0);
  ASSERT_TRUE(port.ok());
  ContractClient c(spec, port.value());
  auto& h = c.http();
  const std::string js = "application/json";
  c.expect("get", "/healthz", h.Get("/healthz"), 200);
  c.expect("get", "/readyz", h.Get("/readyz"), 200);
  c.expect("get", "/metrics", h.Get("/metrics"), 200);
  c.expect("post", "/v1/sessions", h.Post("/v1/sessions", R"({"vehicle_id":"k1","options":{"smoothing_latency":0}})", js), 201);
  c.expect("post", "/v1/sessions", h.Post("/v1/sessions", R"({"vehicle_id":"k1"})", js), 409);
  c.expect("post", "/v1/sessions", h.Post("/v1/sessions", R"({"vehicle_id":"k 1"})", js), 422);
  c.expect("post", "/v1/sessions", h.Post("/v1/sessions", "nope", js), 400);
  c.expect("get", "/v1/sessions", h.Get("/v1/sessions"), 200);
  c.expect("get", "/v1/sessions/k1", h.Get("/v1/sessions/k1"), 200);
  c.expect("get", "/v1/sessions/zz", h.Get("/v1/sessions/zz"), 404);
  c.expect("get", "/v1/sessions/k1/estimate", h.Get("/v1/sessions/k1/estimate"), 200);
  const sim::SimData d = sim::simulate(testing::urbanSim(8, 20.0));
  for (const IngestBatch& b : testing::makeBatches(d, 10)) {
    const std::string body = json_codec::batchJson(b, json_codec::BatchShape::kMixed);
    c.expect("post", "/v1/sessions/k1/measurements", h.Post("/v1/sessions/k1/measurements", body, js), 200);
  }
  IngestBatch imu = testing::makeBatches(d, 10).back();
  imu.seq = 300;  // a jump within max_seq_jump: seq 1 is then older than the window
  imu.gnss.clear();
  c.expect("post", "/v1/sessions/k1/imu",
           h.Post("/v1/sessions/k1/imu", json_codec::batchJson(imu, json_codec::BatchShape::kImu), js), 200);
  c.expect("post", "/v1/sessions/k1/gnss", h.Post("/v1/sessions/k1/gnss", R"({"seq": 301, "fixes": []})", js), 200);
  c.expect("post", "/v1/sessions/k1/imu", h.Post("/v1/sessions/k1/imu", R"({"seq": 1, "samples": []})", js), 409);
  c.expect("post", "/v1/sessions/k1/imu", h.Post("/v1/sessions/k1/imu", R"({"seq": "1", "samples": []})", js), 400);
  c.expect("post", "/v1/sessions/k1/imu",
           h.Post("/v1/sessions/k1/imu", R"({"seq": 302, "samples": [{"t_ns": 1, "f_b": ["inf", 0, 0], "w_b": [0, 0, 0]}]})", js),
           422);
  c.expect("post", "/v1/sessions/k1/measurements",
           h.Post("/v1/sessions/k1/measurements",
                  json_codec::batchJson(testing::makeBatches(d, 200)[1], json_codec::BatchShape::kMixed), js),
           413);
  c.expect("post", "/v1/sessions/zz/gnss", h.Post("/v1/sessions/zz/gnss", R"({"seq": 1, "fixes": []})", js), 404);
  c.expect("get", "/v1/sessions/k1/estimate", h.Get("/v1/sessions/k1/estimate"), 200);
  c.expect("get", "/v1/sessions/k1/estimate?t=x", h.Get("/v1/sessions/k1/estimate?t=x"), 400);
  c.expect("get", "/v1/sessions/k1/trajectory?kind=realtime", h.Get("/v1/sessions/k1/trajectory?kind=realtime"), 200);
  c.expect("get", "/v1/sessions/k1/trajectory", h.Get("/v1/sessions/k1/trajectory"), 200);
  for (const char* f : {"json", "csv", "pos", "geojson"}) {
    const std::string q = std::string("/v1/sessions/k1/trajectory?kind=realtime&format=") + f;
    c.expect("get", q, h.Get(q), 200);
  }
  c.expect("get", "/v1/sessions/k1/trajectory?kind=x", h.Get("/v1/sessions/k1/trajectory?kind=x"), 400);
  c.expect("get", "/v1/sessions/zz/trajectory", h.Get("/v1/sessions/zz/trajectory"), 404);
  c.expect("delete", "/v1/sessions/k1", h.Delete("/v1/sessions/k1"), 200);
  c.expect("delete", "/v1/sessions/k1", h.Delete("/v1/sessions/k1"), 404);
  EXPECT_GT(c.checked, 200);
}

// Every schema node of the document, with its JSON pointer.
void eachSchemaNode(const json& v, const std::string& at, const std::function<void(const json&, const std::string&)>& f) {
  if (v.is_object()) {
    f(v, at);
    for (const auto& [k, sub] : v.items()) eachSchemaNode(sub, at + "/" + k, f);
  } else if (v.is_array()) {
    for (std::size_t i = 0; i < v.size(); ++i) eachSchemaNode(v[i], at + "/" + std::to_string(i), f);
  }
}

// What redocly lint found (issue 15, finding 11), checked without npm: path
// parameters declared, query parameters typed, operations summarized, security
// optional (the default server has no token), no sibling beside a $ref (ignored
// in OpenAPI 3.0: nullable went unseen), nanosecond integers int64.
TEST(ServerContract, DocumentIsCompleteForGenerators) {
  const json spec = loadContract();
  ASSERT_FALSE(spec.is_discarded());
  ASSERT_TRUE(spec.contains("security"));
  EXPECT_TRUE(std::find(spec["security"].begin(), spec["security"].end(), json::object()) != spec["security"].end())
      << "security must allow no token: " << spec["security"].dump();
  for (const auto& [tmpl, item] : spec["paths"].items()) {
    const bool has_id = tmpl.find("{id}") != std::string::npos;
    json params = item.value("parameters", json::array());
    for (const auto& [method, op] : item.items()) {
      if (method == "parameters") continue;
      EXPECT_TRUE(op.contains("summary")) << method << " " << tmpl;
      EXPECT_TRUE(op.contains("operationId")) << method << " " << tmpl;
      EXPECT_TRUE(op.contains("security") || spec.contains("security")) << method << " " << tmpl;
      json all = params;
      for (const json& p : op.value("parameters", json::array())) all.push_back(p);
      bool id_declared = false;
      for (const json& p : all) {
        EXPECT_TRUE(p.contains("schema")) << method << " " << tmpl << " parameter " << p.value("name", "?");
        if (p.value("in", "") == "path" && p.value("name", "") == "id" && p.value("required", false)) id_declared = true;
      }
      EXPECT_EQ(id_declared, has_id) << method << " " << tmpl;
    }
  }
  eachSchemaNode(spec, "#", [](const json& node, const std::string& at) {
    if (node.contains("$ref")) {
      EXPECT_EQ(node.size(), 1u) << at << ": siblings beside $ref: " << node.dump();
    }
    if (node.contains("properties") && node["properties"].is_object()) {
      for (const auto& [name, sub] : node["properties"].items()) {
        const bool ns = name.size() > 3 && name.compare(name.size() - 3, 3, "_ns") == 0;
        if (ns && sub.is_object() && sub.value("type", "") == "integer") {
          EXPECT_EQ(sub.value("format", ""), "int64") << at << "/properties/" << name;
        }
      }
    }
  });
}

}  // namespace
}  // namespace rtfgo::server

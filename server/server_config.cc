#include "server/server_config.h"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <variant>
#include <vector>

#include "rtfgo/io/config_json.h"
#include "server/postgres_pool.h"

namespace rtfgo::server {
namespace {

using json = nlohmann::ordered_json;
using FieldPtr = std::variant<bool*, int*, std::size_t*, double*, std::string*>;
struct Field {
  const char* key;
  FieldPtr ptr;
};

// The one table of fields (JSON key == C++ field name).
std::vector<Field> fields(ServerConfig& c) {
  return {{"http", &c.http},
          {"http_host", &c.http_host},
          {"http_port", &c.http_port},
          {"http_threads", &c.http_threads},
          {"max_payload_bytes", &c.max_payload_bytes},
          {"http_read_timeout_s", &c.http_read_timeout_s},
          {"http_write_timeout_s", &c.http_write_timeout_s},
          {"http_keep_alive_s", &c.http_keep_alive_s},
          {"http_header_timeout_s", &c.http_header_timeout_s},
          {"health_port", &c.health_port},
          {"auth_token", &c.auth_token},
          {"dds", &c.dds},
          {"dds_domain", &c.dds_domain},
          {"dds_interface", &c.dds_interface},
          {"dds_peer", &c.dds_peer},
          {"dds_config_file", &c.dds_config_file},
          {"dds_ingest_on_receive", &c.dds_ingest_on_receive},
          {"workers", &c.workers},
          {"max_sessions", &c.max_sessions},
          {"max_batch_samples", &c.max_batch_samples},
          {"max_queued_samples", &c.max_queued_samples},
          {"max_queued_tasks", &c.max_queued_tasks},
          {"max_trajectory_points", &c.max_trajectory_points},
          {"max_trajectory_points_total", &c.max_trajectory_points_total},
          {"max_lag_s", &c.max_lag_s},
          {"late_tolerance_s", &c.late_tolerance_s},
          {"idle_timeout_s", &c.idle_timeout_s},
          {"create_on_first_data", &c.create_on_first_data},
          {"idempotency_window", &c.idempotency_window},
          {"max_seq_jump", &c.max_seq_jump},
          {"max_time_jump_s", &c.max_time_jump_s},
          {"estimator_config", &c.estimator_config},
          {"log_level", &c.log_level},
          {"data_dir", &c.data_dir},
          {"store_synchronous", &c.store_synchronous},
          {"store", &c.store},
          {"store_pool_size", &c.store_pool_size},
          {"store_connect_timeout_s", &c.store_connect_timeout_s},
          {"store_owner", &c.store_owner},
          {"store_lease_s", &c.store_lease_s},
          {"store_lease_wait_s", &c.store_lease_wait_s},
          {"retention_s", &c.retention_s}};
}

Status typeError(const std::string& key, const char* want) {
  return Status(StatusCode::kInvalidArgument, "key '" + key + "' must be " + want);
}

Status assign(const std::string& key, const json& v, const FieldPtr& ptr) {
  if (auto* b = std::get_if<bool*>(&ptr)) {
    if (!v.is_boolean()) return typeError(key, "true or false");
    **b = v.get<bool>();
  } else if (auto* i = std::get_if<int*>(&ptr)) {
    if (!v.is_number_integer()) return typeError(key, "an integer");
    const auto x = v.get<std::int64_t>();
    if (x < -(1LL << 31) || x > (1LL << 31) - 1) return typeError(key, "a 32-bit integer");
    **i = static_cast<int>(x);
  } else if (auto* u = std::get_if<std::size_t*>(&ptr)) {
    if (!v.is_number_integer() || v.get<std::int64_t>() < 0) return typeError(key, "a non-negative integer");
    **u = static_cast<std::size_t>(v.get<std::int64_t>());
  } else if (auto* d = std::get_if<double*>(&ptr)) {
    if (!v.is_number()) return typeError(key, "a number");
    **d = v.get<double>();
  } else if (auto* s = std::get_if<std::string*>(&ptr)) {
    if (!v.is_string()) return typeError(key, "a string");
    **s = v.get<std::string>();
  }
  return Status::Ok();
}

json toJsonValue(const FieldPtr& ptr) {
  return std::visit([](auto* p) { return json(*p); }, ptr);
}

}  // namespace

Status ServerConfig::validate() const {
  auto bad = [](const std::string& m) { return Status(StatusCode::kInvalidArgument, m); };
  if (http_port < 0 || http_port > 65535) return bad("http_port must be in [0, 65535]");
  if (http_threads < 1 || http_threads > 4096) return bad("http_threads must be in [1, 4096]");
  if (max_payload_bytes < 1024) return bad("max_payload_bytes must be >= 1024");
  if (health_port < -1 || health_port > 65535) return bad("health_port must be -1 (none) or in [0, 65535]");
  for (double t : {http_read_timeout_s, http_write_timeout_s, http_keep_alive_s, http_header_timeout_s}) {
    if (!(t > 0.0 && t <= 3600.0)) return bad("http timeouts must be in (0, 3600] s");
  }
  if (dds_domain < 0 || dds_domain > 232) return bad("dds_domain must be in [0, 232]");
  if (dds && dds_interface.empty() && dds_config_file.empty()) return bad("dds_interface must not be empty");
  if (workers < 0 || workers > 256) return bad("workers must be in [0, 256]");
  if (max_sessions < 1) return bad("max_sessions must be >= 1");
  if (max_batch_samples < 1) return bad("max_batch_samples must be >= 1");
  if (max_queued_samples < max_batch_samples) return bad("max_queued_samples must be >= max_batch_samples");
  if (max_queued_tasks < 1) return bad("max_queued_tasks must be >= 1");
  if (max_trajectory_points < 1) return bad("max_trajectory_points must be >= 1");
  if (max_trajectory_points_total < 2) return bad("max_trajectory_points_total must be >= 2");
  if (!(max_lag_s > 0.0) || !std::isfinite(max_lag_s)) return bad("max_lag_s must be finite and > 0");
  if (!(late_tolerance_s >= 0.0 && late_tolerance_s <= 10.0)) return bad("late_tolerance_s must be in [0, 10] s");
  if (!(idle_timeout_s > 0.0)) return bad("idle_timeout_s must be > 0 s");
  if (idempotency_window < 1) return bad("idempotency_window must be >= 1");
  if (max_seq_jump < 1) return bad("max_seq_jump must be >= 1");
  if (!(max_time_jump_s > 0.0 && max_time_jump_s <= 86400.0)) return bad("max_time_jump_s must be in (0, 86400] s");
  if (log_level != "debug" && log_level != "info" && log_level != "warn" && log_level != "error") {
    return bad("log_level must be debug|info|warn|error");
  }
  if (data_dir.empty()) return bad("data_dir must be a directory or \"none\"");
  if (store_synchronous != "full" && store_synchronous != "normal") return bad("store_synchronous must be full|normal");
  if (!store.empty()) {
    if (!isPostgresUri(store)) {
      return bad("store must be \"\" (SQLite in data_dir) or a postgres:// or postgresql:// URI");
    }
    PostgresStoreOptions pg;
    pg.conninfo = store;
    pg.pool_size = store_pool_size;
    pg.connect_timeout_s = store_connect_timeout_s;
    pg.owner_id = store_owner;
    pg.lease_ttl_s = store_lease_s;
    pg.lease_wait_s = store_lease_wait_s;
    if (Status s = pg.validate(); !s.ok()) return bad("store: " + s.message());
  }
  if (!(retention_s >= 0.0 && retention_s <= 3.2e7)) return bad("retention_s must be in [0, 3.2e7] s (about a year)");
  if (!(estimator.lag_s <= max_lag_s)) return bad("estimator.lag_s exceeds max_lag_s");
  if (!(estimator.robust_window_s <= max_lag_s)) return bad("estimator.robust_window_s exceeds max_lag_s");
  return estimator.validate();
}

Result<ServerConfig> parseServerConfig(const std::string& json_text, const ServerConfig& base) {
  const json j = json::parse(json_text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return Status(StatusCode::kParseError, "server config is not valid JSON");
  if (!j.is_object()) return Status(StatusCode::kParseError, "server config must be a JSON object");
  ServerConfig c = base;
  std::vector<Field> table = fields(c);
  // estimator_config first (a file of session defaults), then the inline "estimator" object.
  if (const auto it = j.find("estimator_config"); it != j.end()) {
    Status s = assign("estimator_config", *it, &c.estimator_config);
    if (!s.ok()) return s;
    if (!c.estimator_config.empty()) {
      Result<EstimatorOptions> o = io::loadEstimatorOptions(c.estimator_config, c.estimator);
      if (!o.ok()) return Status(o.status().code(), "estimator_config: " + o.status().message());
      c.estimator = o.value();
    }
  }
  for (const auto& [key, value] : j.items()) {
    if (!key.empty() && key[0] == '_') continue;
    if (key == "estimator_config") continue;
    if (key == "estimator") {
      if (!value.is_object()) return typeError(key, "an object");
      Result<EstimatorOptions> o = io::parseEstimatorOptions(value.dump(), c.estimator);
      if (!o.ok()) return Status(o.status().code(), "estimator: " + o.status().message());
      c.estimator = o.value();
      continue;
    }
    bool known = false;
    for (const Field& f : table) {
      if (key != f.key) continue;
      known = true;
      Status s = assign(key, value, f.ptr);
      if (!s.ok()) return s;
    }
    if (!known) return Status(StatusCode::kInvalidArgument, "unknown key '" + key + "'");
  }
  Status v = c.validate();
  if (!v.ok()) return v;
  return c;
}

Result<ServerConfig> loadServerConfig(const std::string& path, const ServerConfig& base) {
  std::ifstream in(path);
  if (!in) return Status(StatusCode::kIoError, "cannot open server config '" + path + "'");
  std::ostringstream ss;
  ss << in.rdbuf();
  Result<ServerConfig> r = parseServerConfig(ss.str(), base);
  if (!r.ok()) return Status(r.status().code(), path + ": " + r.status().message());
  return r;
}

std::string serverConfigToJson(const ServerConfig& config, bool redact_secrets) {
  ServerConfig c = config;
  json j = json::object();
  for (const Field& f : fields(c)) j[f.key] = toJsonValue(f.ptr);
  // estimatorOptionsToJson writes inf as "inf" strings; keep its text as the nested object.
  j["estimator"] = json::parse(io::estimatorOptionsToJson(c.estimator), nullptr, false);
  if (redact_secrets && !c.auth_token.empty()) j["auth_token"] = "***";  // never print the secret
  if (redact_secrets) j["store"] = redactPostgresUri(c.store);
  return j.dump(2);
}

}  // namespace rtfgo::server

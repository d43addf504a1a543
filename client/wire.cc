#include "client/wire.h"

#include <cmath>
#include <nlohmann/json.hpp>

namespace rtfgo::client_wire {
namespace {

using json = nlohmann::json;

json vec(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

std::string dump(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

// Reading helpers: a missing or mistyped field leaves the default (the server
// writes null for infinite durations).
double num(const json& j, const char* key, double dflt = 0.0) {
  const auto it = j.find(key);
  return it != j.end() && it->is_number() ? it->get<double>() : dflt;
}
std::int64_t integer(const json& j, const char* key, std::int64_t dflt = 0) {
  const auto it = j.find(key);
  return it != j.end() && it->is_number_integer() ? it->get<std::int64_t>() : dflt;
}
std::string str(const json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_string() ? it->get<std::string>() : std::string();
}
bool flag(const json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_boolean() && it->get<bool>();
}
Eigen::Vector3d vec3(const json& j, const char* key) {
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  const auto it = j.find(key);
  if (it == j.end() || !it->is_array() || it->size() != 3) return v;
  for (int i = 0; i < 3; ++i) v[i] = (*it)[static_cast<std::size_t>(i)].is_number() ? (*it)[static_cast<std::size_t>(i)].get<double>() : 0.0;
  return v;
}
// A 3x3 array of numbers -> *m; anything else leaves *m.
void mat3(const json& j, const char* key, Eigen::Matrix3d* m) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_array() || it->size() != 3) return;
  Eigen::Matrix3d out;
  for (std::size_t r = 0; r < 3; ++r) {
    const json& row = (*it)[r];
    if (!row.is_array() || row.size() != 3) return;
    for (std::size_t c = 0; c < 3; ++c) {
      if (!row[c].is_number()) return;
      out(static_cast<int>(r), static_cast<int>(c)) = row[c].get<double>();
    }
  }
  *m = out;
}
// Standard deviations -> diagonal covariance (older servers send the diagonal only).
Eigen::Matrix3d covFromSd(const Eigen::Vector3d& sd) { return sd.cwiseProduct(sd).asDiagonal(); }

Result<Estimate> estimateFrom(const json& j) {
  if (!j.is_object() || !j.contains("t_ns")) return Status(StatusCode::kParseError, "estimate: not an estimate object");
  Estimate e;
  e.t_ns = integer(j, "t_ns");
  const std::string status = str(j, "status");
  bool known = false;
  for (EstimateStatus s : {EstimateStatus::kInitializing, EstimateStatus::kFused, EstimateStatus::kPropagating,
                           EstimateStatus::kNoSolution}) {
    if (status == toString(s)) e.status = s, known = true;
  }
  if (!known) return Status(StatusCode::kParseError, "estimate: unknown status '" + status + "'");
  const std::string kind = str(j, "kind");
  for (EstimateKind k : {EstimateKind::kCurrent, EstimateKind::kSmoothed, EstimateKind::kFinal}) {
    if (kind == toString(k)) e.kind = k;
  }
  e.state_id = integer(j, "state_id", -1);
  e.lat_deg = num(j, "lat_deg");
  e.lon_deg = num(j, "lon_deg");
  e.h_m = num(j, "h_m");
  e.p_w_b = vec3(j, "p_w_b_enu_m");
  e.v_w = vec3(j, "v_w_enu_mps");
  if (const auto q = j.find("q_w_b_xyzw"); q != j.end() && q->is_array() && q->size() == 4) {
    const auto at = [&](std::size_t i) { return (*q)[i].is_number() ? (*q)[i].get<double>() : 0.0; };
    e.q_w_b = Eigen::Quaterniond(at(3), at(0), at(1), at(2));  // ctor order w, x, y, z
  }
  e.b_a = vec3(j, "b_a_mps2");
  e.b_g = vec3(j, "b_g_radps");
  e.cov_p_m2 = covFromSd(vec3(j, "sd_p_enu_m"));
  e.cov_v_m2ps2 = covFromSd(vec3(j, "sd_v_enu_mps"));
  e.cov_theta_rad2 = covFromSd(vec3(j, "sd_theta_rad"));
  // The full covariances when the server sends them (the sigmas alone otherwise).
  mat3(j, "cov_p_enu_m2", &e.cov_p_m2);
  mat3(j, "cov_v_enu_m2ps2", &e.cov_v_m2ps2);
  mat3(j, "cov_theta_rad2", &e.cov_theta_rad2);
  e.gnss_quality = static_cast<int>(integer(j, "gnss_quality"));
  // integrity is null without a state: then the defaults (nominal, 0 m) stay, as
  // over DDS. A null protection level inside the object is an infinite one.
  if (const auto g = j.find("integrity"); g != j.end() && g->is_object()) {
    e.integrity.degraded = str(*g, "status") == "degraded";
    e.integrity.protection_h_m = num(*g, "protection_h_m", INFINITY);
    e.integrity.protection_v_m = num(*g, "protection_v_m", INFINITY);
  }
  if (const auto l = j.find("latency"); l != j.end() && l->is_object()) {
    EstimateLatency& t = e.latency;
    t.measurement_t_ns = integer(*l, "measurement_t_ns");
    t.solve_time_s = num(*l, "solve_time_s");
    t.iterations = static_cast<int>(integer(*l, "iterations"));
    t.window_size = static_cast<int>(integer(*l, "window_size"));
    t.tau = static_cast<int>(integer(*l, "tau"));
    t.lag_s = num(*l, "lag_s", INFINITY);
    t.refined_epochs = static_cast<int>(integer(*l, "refined_epochs"));
    t.since_last_fix_s = num(*l, "since_last_fix_s", INFINITY);
    t.fixes_rejected = static_cast<int>(integer(*l, "fixes_rejected"));
  }
  return e;
}

json parse(const std::string& body) { return json::parse(body, nullptr, false); }

}  // namespace

std::string batchBody(std::uint64_t seq, const std::vector<ImuSample>& imu, const std::vector<GnssFix>& gnss,
                      const char* key_imu, const char* key_gnss, bool end_of_stream) {
  json j;
  j["seq"] = seq;
  if (end_of_stream) j["end_of_stream"] = true;
  if (key_imu != nullptr && *key_imu != '\0') {
    json a = json::array();
    for (const ImuSample& s : imu) a.push_back({{"t_ns", s.t_ns}, {"f_b", vec(s.f_b)}, {"w_b", vec(s.w_b)}});
    j[key_imu] = std::move(a);
  }
  if (key_gnss != nullptr && *key_gnss != '\0') {
    json a = json::array();
    for (const GnssFix& f : gnss) {
      json g = {{"t_ns", f.t_ns}, {"lat_deg", f.lat_deg}, {"lon_deg", f.lon_deg}, {"h_m", f.h_m},
                {"quality", f.quality}, {"num_sats", f.num_sats}};
      json cov = json::array();
      for (int r = 0; r < 3; ++r) cov.push_back(vec(f.cov_enu_m2.row(r).transpose()));
      g["cov_enu_m2"] = std::move(cov);
      if (f.has_velocity) {
        g["v_enu_mps"] = vec(f.v_enu_mps);
        const Eigen::Vector3d var = f.cov_v_enu_m2ps2.diagonal().cwiseMax(0.0);
        g["sd_v_enu_mps"] = vec(var.cwiseSqrt());
      }
      a.push_back(std::move(g));
    }
    j[key_gnss] = std::move(a);
  }
  return dump(j);
}

Result<std::string> sessionBody(const std::string& vehicle_id, const std::string& options_json) {
  json j = {{"vehicle_id", vehicle_id}};
  if (!options_json.empty()) {
    json o = parse(options_json);
    if (!o.is_object()) return Status(StatusCode::kParseError, "session options must be a JSON object");
    j["options"] = std::move(o);
  }
  return dump(j);
}

Result<IngestReply> parseAck(const std::string& body) {
  const json j = parse(body);
  if (!j.is_object() || !j.contains("seq")) return Status(StatusCode::kParseError, "ack: not an ack object: " + body);
  IngestReply r;
  r.seq = static_cast<std::uint64_t>(integer(j, "seq"));
  r.duplicate = flag(j, "duplicate");
  r.finished = flag(j, "finished");
  if (const auto a = j.find("accepted"); a != j.end() && a->is_object()) {
    r.imu_accepted = static_cast<int>(integer(*a, "imu"));
    r.gnss_accepted = static_cast<int>(integer(*a, "gnss"));
  }
  if (const auto rej = j.find("rejected"); rej != j.end() && rej->is_array()) r.rejected = static_cast<int>(rej->size());
  if (const auto c = j.find("current"); c != j.end() && c->is_object()) {
    Result<Estimate> e = estimateFrom(*c);
    if (e.ok()) r.current = e.value();
  }
  return r;
}

Result<std::uint64_t> parseLastSeq(const std::string& body) {
  const json j = parse(body);
  const auto it = j.is_object() ? j.find("last_seq") : j.end();
  if (it == j.end() || !it->is_number_unsigned()) {
    return Status(StatusCode::kParseError, "session: no last_seq in " + body.substr(0, 200));
  }
  return it->get<std::uint64_t>();
}

Result<Estimate> parseEstimate(const std::string& body) { return estimateFrom(parse(body)); }

Result<std::vector<Estimate>> parseTrajectory(const std::string& body) {
  const json j = parse(body);
  const auto a = j.is_object() ? j.find("estimates") : j.end();
  if (a == j.end() || !a->is_array()) return Status(StatusCode::kParseError, "trajectory: no 'estimates' array");
  std::vector<Estimate> out;
  out.reserve(a->size());
  for (const json& e : *a) {
    Result<Estimate> x = estimateFrom(e);
    if (!x.ok()) return x.status();
    out.push_back(x.value());
  }
  return out;
}

Status statusFromHttp(int http_status, const std::string& message) {
  StatusCode code = StatusCode::kInternal;
  switch (http_status) {
    case 400: code = StatusCode::kInvalidArgument; break;
    case 404: code = StatusCode::kNotFound; break;
    case 409: code = StatusCode::kFailedPrecondition; break;  // conflict: exists / seq reused
    case 413: code = StatusCode::kOutOfRange; break;
    case 422: code = StatusCode::kInvalidArgument; break;
    default: break;
  }
  const bool glued = !message.empty() && message[0] == ':';
  return Status(code, "HTTP " + std::to_string(http_status) + (message.empty() || glued ? "" : " ") + message);
}

Status errorStatus(int http_status, const std::string& body) {
  std::string message;
  const json j = parse(body);
  if (j.is_object() && j.contains("error") && j["error"].is_object()) {
    const json& e = j["error"];
    message = str(e, "code") + ": " + str(e, "message");
    const std::string field = str(e, "field");
    if (!field.empty()) message += " (field '" + field + "')";
  } else if (!body.empty()) {
    message = ": " + body.substr(0, 200);  // "HTTP 500: body"
  }
  return statusFromHttp(http_status, message);
}

}  // namespace rtfgo::client_wire

// json_codec, response side: service types encoded as JSON (and trajectories
// as CSV / .pos / GeoJSON), plus batchJson for clients; the request bodies are
// parsed in json_codec_parse.cc.
#include "server/json_codec.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "io/estimate_writers.h"
#include "server/json_codec_raw.h"

namespace rtfgo::server::json_codec {
namespace {

using json = nlohmann::ordered_json;

std::string dump(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

json vec(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }
json sdOf(const Eigen::Matrix3d& c) {
  return json::array({std::sqrt(std::max(0.0, c(0, 0))), std::sqrt(std::max(0.0, c(1, 1))),
                      std::sqrt(std::max(0.0, c(2, 2)))});
}
json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }  // null = infinite
json mat(const Eigen::Matrix3d& m) {
  return json::array({vec(m.row(0).transpose()), vec(m.row(1).transpose()), vec(m.row(2).transpose())});
}

json estimateObject(const std::string& vehicle_id, const EstimateOut& o) {
  const Estimate& e = o.estimate;
  json j;
  j["vehicle_id"] = vehicle_id;
  j["kind"] = toString(e.kind);
  j["status"] = toString(e.status);
  // Without a state behind it (before the first solution the estimator says
  // initializing, or no_solution with a zero covariance) the state fields are
  // null, not zeros that read as a position at 0 N 0 E; t_ns is null until a
  // sample was processed (ingest refuses t_ns <= 0, so 0 means none).
  const bool solved = e.status != EstimateStatus::kInitializing &&
                      !(e.status == EstimateStatus::kNoSolution && e.cov_p_m2.isZero(0.0));
  const json none(nullptr);
  j["t_ns"] = e.t_ns > 0 ? json(e.t_ns) : none;
  j["state_id"] = e.state_id;
  j["lat_deg"] = solved ? json(e.lat_deg) : none;
  j["lon_deg"] = solved ? json(e.lon_deg) : none;
  j["h_m"] = solved ? json(e.h_m) : none;
  j["p_w_b_enu_m"] = solved ? vec(e.p_w_b) : none;
  j["v_w_enu_mps"] = solved ? vec(e.v_w) : none;
  j["q_w_b_xyzw"] = solved ? json::array({e.q_w_b.x(), e.q_w_b.y(), e.q_w_b.z(), e.q_w_b.w()}) : none;
  j["b_a_mps2"] = solved ? vec(e.b_a) : none;
  j["b_g_radps"] = solved ? vec(e.b_g) : none;
  j["sd_p_enu_m"] = solved ? sdOf(e.cov_p_m2) : none;
  j["sd_v_enu_mps"] = solved ? sdOf(e.cov_v_m2ps2) : none;
  j["sd_theta_rad"] = solved ? sdOf(e.cov_theta_rad2) : none;
  j["cov_p_enu_m2"] = solved ? mat(e.cov_p_m2) : none;
  j["cov_v_enu_m2ps2"] = solved ? mat(e.cov_v_m2ps2) : none;
  j["cov_theta_rad2"] = solved ? mat(e.cov_theta_rad2) : none;
  j["gnss_quality"] = e.gnss_quality;
  j["integrity"] = solved ? json{{"status", e.integrity.degraded ? "degraded" : "nominal"},
                                 {"protection_h_m", num(e.integrity.protection_h_m)},
                                 {"protection_v_m", num(e.integrity.protection_v_m)}}
                         : none;
  const EstimateLatency& l = e.latency;
  json lat;
  lat["clock_domains"] = {{"measurement", "GPS ns since 1980-01-06"}, {"service_utc", "UNIX ns, UTC"},
                          {"durations", "server monotonic clock, s"}};
  lat["measurement_t_ns"] = l.measurement_t_ns;
  lat["receive_utc_ns"] = o.times.receive_utc_ns;
  lat["produced_utc_ns"] = o.times.produced_utc_ns;
  lat["queue_s"] = o.times.queue_s;
  lat["process_s"] = o.times.process_s;
  lat["solve_time_s"] = l.solve_time_s;
  lat["iterations"] = l.iterations;
  lat["window_size"] = l.window_size;
  lat["tau"] = l.tau;
  lat["lag_s"] = num(l.lag_s);
  lat["refined_epochs"] = l.refined_epochs;
  lat["since_last_fix_s"] = num(l.since_last_fix_s);
  lat["fixes_rejected"] = l.fixes_rejected;
  j["latency"] = lat;
  return j;
}

}  // namespace

std::string batchJson(const IngestBatch& b, BatchShape shape) {
  json j;
  j["seq"] = b.seq;
  if (b.end_of_stream) j["end_of_stream"] = true;
  if (shape != BatchShape::kGnss) {
    json a = json::array();
    for (const ImuSample& s : b.imu) a.push_back({{"t_ns", s.t_ns}, {"f_b", vec(s.f_b)}, {"w_b", vec(s.w_b)}});
    j[shape == BatchShape::kImu ? "samples" : "imu"] = a;
  }
  if (shape != BatchShape::kImu) {
    json a = json::array();
    for (const GnssFix& f : b.gnss) {
      json g = {{"t_ns", f.t_ns}, {"lat_deg", f.lat_deg}, {"lon_deg", f.lon_deg}, {"h_m", f.h_m},
                {"quality", f.quality}, {"num_sats", f.num_sats}};
      json cov = json::array();
      for (int r = 0; r < 3; ++r) cov.push_back(vec(f.cov_enu_m2.row(r).transpose()));
      g["cov_enu_m2"] = cov;
      if (f.has_velocity) {
        g["v_enu_mps"] = vec(f.v_enu_mps);
        g["sd_v_enu_mps"] = sdOf(f.cov_v_enu_m2ps2);
      }
      a.push_back(g);
    }
    j[shape == BatchShape::kGnss ? "fixes" : "gnss"] = a;
  }
  if (shape == BatchShape::kMixed) rawGnssJson(b, &j);
  return dump(j);
}

std::string errorJson(const ServiceError& e) {
  json j;
  j["error"] = {{"code", errorCode(e.kind)}, {"message", e.message}, {"field", e.field}};
  return dump(j);
}

namespace {
json sessionObject(const SessionInfo& s) {
  json j;
  j["vehicle_id"] = s.vehicle_id;
  j["created_utc_ns"] = s.created_utc_ns;
  j["last_activity_utc_ns"] = s.last_activity_utc_ns;
  j["last_seq"] = s.last_seq;
  j["batches"] = s.batches;
  j["imu_accepted"] = s.imu_accepted;
  j["gnss_accepted"] = s.gnss_accepted;
  j["rejected"] = s.rejected;
  j["queued_samples"] = s.queued_samples;
  j["buffered_samples"] = s.buffered_samples;
  j["finished"] = s.finished;
  j["status"] = toString(s.status);
  j["tau"] = s.tau;
  j["lag_s"] = num(s.lag_s);
  j["max_propagation_s"] = num(s.max_propagation_s);
  j["late_tolerance_s"] = s.late_tolerance_s;
  j["idle_timeout_s"] = s.idle_timeout_s;
  if (!s.options_json.empty()) j["options"] = json::parse(s.options_json, nullptr, false);
  return j;
}
}  // namespace

std::string sessionJson(const SessionInfo& s) { return dump(sessionObject(s)); }

std::string sessionsJson(const std::vector<SessionInfo>& ss) {
  json a = json::array();
  for (const SessionInfo& s : ss) a.push_back(sessionObject(s));
  return dump(json{{"sessions", a}});
}

std::string ackJson(const IngestAck& a) {
  json j;
  j["vehicle_id"] = a.vehicle_id;
  j["seq"] = a.seq;
  j["duplicate"] = a.duplicate;
  j["accepted"] = {{"imu", a.imu_accepted}, {"gnss", a.gnss_accepted}};
  json rej = json::array();
  for (const Rejection& r : a.rejected) {
    rej.push_back({{"stream", r.stream}, {"index", r.index}, {"seq", r.seq}, {"reason", r.reason}});
  }
  j["rejected"] = rej;
  j["buffered"] = a.buffered;
  j["finished"] = a.finished;
  j["current"] = a.current ? estimateObject(a.vehicle_id, *a.current) : json(nullptr);
  json sm = json::array();
  for (const EstimateOut& e : a.smoothed) sm.push_back(estimateObject(a.vehicle_id, e));
  j["smoothed"] = sm;
  return dump(j);
}

std::string estimateJson(const std::string& vehicle_id, const EstimateOut& e) {
  return dump(estimateObject(vehicle_id, e));
}

namespace {
// The io writers take a path: write to a private temp file and read it back.
Outcome<std::string> viaTempFile(const std::vector<EstimateOut>& es, bool pos, const std::string& comment) {
  const char* dir = std::getenv("TMPDIR");
  std::string path = std::string(dir != nullptr && *dir != '\0' ? dir : "/tmp") + "/rtfgo-traj-XXXXXX";
  const int fd = mkstemp(path.data());
  if (fd < 0) return makeError(ErrorKind::kUnavailable, "cannot create a temporary file");
  close(fd);
  std::vector<Estimate> plain;
  plain.reserve(es.size());
  for (const EstimateOut& e : es) plain.push_back(e.estimate);
  const Status s = pos ? io::writeRtklibPos(path, plain, comment) : io::writeEstimatesCsv(path, plain);
  std::string text;
  if (s.ok()) {
    std::ifstream in(path);
    std::ostringstream ss;
    ss << in.rdbuf();
    text = ss.str();
  }
  std::remove(path.c_str());
  if (!s.ok()) return makeError(ErrorKind::kUnavailable, s.message());
  return text;
}
}  // namespace

Outcome<std::string> trajectoryBody(const std::string& vehicle_id, TrajectoryKind kind,
                                    const std::vector<EstimateOut>& es, TrajectoryFormat format,
                                    std::string* content_type) {
  const char* kind_name = kind == TrajectoryKind::kRealtime ? "realtime" : "smoothed";
  switch (format) {
    case TrajectoryFormat::kJson: {
      *content_type = "application/json";
      json a = json::array();
      for (const EstimateOut& e : es) a.push_back(estimateObject(vehicle_id, e));
      return dump(json{{"vehicle_id", vehicle_id}, {"kind", kind_name}, {"estimates", a}});
    }
    case TrajectoryFormat::kCsv:
      *content_type = "text/csv";
      return viaTempFile(es, false, "");
    case TrajectoryFormat::kPos:
      *content_type = "text/plain";
      return viaTempFile(es, true, "rtfgo-server " + vehicle_id + " " + kind_name);
    case TrajectoryFormat::kGeoJson: {
      *content_type = "application/geo+json";
      json coords = json::array();
      json times = json::array();
      for (const EstimateOut& e : es) {
        if (e.estimate.status == EstimateStatus::kNoSolution) continue;
        coords.push_back({e.estimate.lon_deg, e.estimate.lat_deg, e.estimate.h_m});
        times.push_back(e.estimate.t_ns);
      }
      json feature = {{"type", "Feature"},
                      {"geometry", {{"type", "LineString"}, {"coordinates", coords}}},
                      {"properties", {{"vehicle_id", vehicle_id}, {"kind", kind_name}, {"t_ns", times}}}};
      return dump(json{{"type", "FeatureCollection"}, {"features", json::array({feature})}});
    }
  }
  return makeError(ErrorKind::kBadRequest, "unknown format", "format");
}

}  // namespace rtfgo::server::json_codec

// json_codec, request side: the bodies of POST /sessions and the ingest routes
// parsed into service types (json_codec.h); the responses are encoded in
// json_codec.cc.
#include "server/json_codec.h"

#include <cmath>
#include <cstdlib>
#include <limits>
#include <nlohmann/json.hpp>

#include "server/json_codec_raw.h"
#include "server/json_fields.h"
#include "server/json_limits.h"

namespace rtfgo::server::json_codec {
namespace {

using json = nlohmann::ordered_json;
using namespace json_fields;  // NOLINT(google-build-using-namespace): the shared field readers

bool parseImu(const json& j, const std::string& at, ImuSample* s, ServiceError* err) {
  if (!j.is_object()) {
    *err = bad(at, "IMU sample must be an object");
    return false;
  }
  return getTime(j, at + ".", &s->t_ns, err) && getVector3(j, "f_b", at + ".", &s->f_b, err) &&
         getVector3(j, "w_b", at + ".", &s->w_b, err);
}

bool parseGnss(const json& j, const std::string& at, GnssFix* f, ServiceError* err) {
  if (!j.is_object()) {
    *err = bad(at, "GNSS fix must be an object");
    return false;
  }
  const std::string p = at + ".";
  if (!getTime(j, p, &f->t_ns, err) || !getNumber(j, "lat_deg", p, &f->lat_deg, err) ||
      !getNumber(j, "lon_deg", p, &f->lon_deg, err) || !getNumber(j, "h_m", p, &f->h_m, err)) {
    return false;
  }
  if (j.contains("cov_enu_m2")) {
    const json& c = j["cov_enu_m2"];
    if (!c.is_array() || c.size() != 3) {
      *err = bad(p + "cov_enu_m2", "must be 3 rows of 3 numbers");
      return false;
    }
    for (std::size_t r = 0; r < 3; ++r) {
      Eigen::Vector3d row;
      json wrap = {{"row", c[r]}};
      if (!getVector3(wrap, "row", p + "cov_enu_m2[" + std::to_string(r) + "]", &row, err)) return false;
      f->cov_enu_m2.row(static_cast<Eigen::Index>(r)) = row.transpose();
    }
  } else if (!j.contains("sd_enu_m")) {
    *err =
        bad(p + "cov_enu_m2", "missing field: a fix needs its position covariance, cov_enu_m2 (m^2) or sd_enu_m (m)");
    return false;
  } else {
    Eigen::Vector3d sd;
    if (!getVector3(j, "sd_enu_m", p, &sd, err)) return false;
    if (sd.minCoeff() <= 0.0) {
      *err = invalid(p + "sd_enu_m", "sigma <= 0");
      return false;
    }
    f->cov_enu_m2 = sd.cwiseAbs2().asDiagonal();
  }
  for (const char* key : {"quality", "num_sats"}) {
    if (const auto it = j.find(key); it != j.end()) {
      if (!it->is_number_integer() || std::llabs(it->get<std::int64_t>()) > 1000) {
        *err = bad(p + key, "must be a small integer");
        return false;
      }
      (std::string(key) == "quality" ? f->quality : f->num_sats) = static_cast<int>(it->get<std::int64_t>());
    }
  }
  if (j.contains("v_enu_mps")) {
    Eigen::Vector3d sd_v;
    if (!getVector3(j, "v_enu_mps", p, &f->v_enu_mps, err) || !getVector3(j, "sd_v_enu_mps", p, &sd_v, err)) {
      return false;
    }
    if (sd_v.minCoeff() <= 0.0) {
      *err = invalid(p + "sd_v_enu_mps", "sigma <= 0");
      return false;
    }
    f->has_velocity = true;
    f->cov_v_enu_m2ps2 = sd_v.cwiseAbs2().asDiagonal();
  }
  return true;
}

template <class T, class F>
bool parseArray(const json& obj, const char* key, const char* field, bool required, std::vector<T>* out,
                ServiceError* err, F parseOne) {
  const auto it = obj.find(key);
  if (it == obj.end()) {
    if (required) *err = bad(key, "missing field");
    return !required;
  }
  if (!it->is_array()) {
    *err = bad(key, "must be an array");
    return false;
  }
  out->resize(it->size());
  for (std::size_t i = 0; i < it->size(); ++i) {
    if (!parseOne((*it)[i], std::string(field) + "[" + std::to_string(i) + "]", &(*out)[i], err)) return false;
  }
  return true;
}

Outcome<json> parseObject(const std::string& body) {
  if (std::optional<ServiceError> e = checkJsonLimits(body)) return *e;
  json j = json::parse(body, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return bad("", "body is not valid JSON");
  if (!j.is_object()) return bad("", "body must be a JSON object");
  return j;
}

}  // namespace

Outcome<IngestBatch> parseBatch(const std::string& body, BatchShape shape) {
  try {
    Outcome<json> parsed = parseObject(body);
    if (!parsed.ok()) return parsed.error();
    const json& j = parsed.value();
    // Every key is one this route reads: a batch key of another route (the
    // shared Batch schema allows them all) would otherwise be dropped silently.
    const char* const stream_keys[2] = {shape == BatchShape::kGnss  ? "fixes"
                                        : shape == BatchShape::kImu ? "samples"
                                                                    : "imu",
                                        shape == BatchShape::kMixed ? "gnss" : ""};
    for (const auto& kv : j.items()) {
      const std::string& k = kv.key();
      const bool raw_key = k == "observations" || k == "ephemerides" || k == "ionosphere";
      if (k.empty() || k[0] == '_' || k == "seq" || k == "end_of_stream" || k == stream_keys[0] ||
          k == stream_keys[1] || (raw_key && shape == BatchShape::kMixed)) {
        continue;
      }
      const bool batch_key = k == "samples" || k == "fixes" || k == "imu" || k == "gnss" || raw_key;
      return bad(k, batch_key ? "not read by this route (/imu takes samples, /gnss fixes, /measurements imu, gnss, "
                                "observations, ephemerides and ionosphere)"
                              : "unknown field");
    }
    IngestBatch b;
    ServiceError err;
    const auto seq = j.find("seq");
    if (seq == j.end()) return bad("seq", "missing field");
    if (!seq->is_number_integer() || (seq->is_number_integer() && !seq->is_number_unsigned() &&
                                      seq->get<std::int64_t>() < 0)) {
      return bad("seq", "must be a non-negative integer");
    }
    b.seq = seq->get<std::uint64_t>();
    if (const auto eos = j.find("end_of_stream"); eos != j.end()) {
      if (!eos->is_boolean()) return bad("end_of_stream", "must be true or false");
      b.end_of_stream = eos->get<bool>();
    }
    const bool imu_ok = shape == BatchShape::kGnss ||
                        parseArray(j, shape == BatchShape::kImu ? "samples" : "imu", "imu", shape == BatchShape::kImu,
                                   &b.imu, &err, parseImu);
    if (!imu_ok) return err;
    const bool gnss_ok = shape == BatchShape::kImu ||
                         parseArray(j, shape == BatchShape::kGnss ? "fixes" : "gnss", "gnss",
                                    shape == BatchShape::kGnss, &b.gnss, &err, parseGnss);
    if (!gnss_ok) return err;
    if (shape == BatchShape::kMixed && !parseRawGnss(j, &b, &err)) return err;
    return b;
  } catch (const std::exception& e) {  // defensive: nlohmann type errors must not escape
    return bad("", std::string("malformed request: ") + e.what());
  }
}

Outcome<SessionSpec> parseSessionSpec(const std::string& body) {
  try {
    Outcome<json> parsed = parseObject(body);
    if (!parsed.ok()) return parsed.error();
    const json& j = parsed.value();
    SessionSpec s;
    const auto id = j.find("vehicle_id");
    if (id == j.end()) return bad("vehicle_id", "missing field");
    if (!id->is_string()) return bad("vehicle_id", "must be a string");
    s.vehicle_id = id->get<std::string>();
    for (const auto& kv : j.items()) {
      const std::string& k = kv.key();
      if (k == "vehicle_id" || (!k.empty() && k[0] == '_')) continue;
      if (k == "options") {
        if (!kv.value().is_object()) return bad("options", "must be an object");
        s.options_json = kv.value().dump();
      } else if (k == "late_tolerance_s" || k == "idle_timeout_s") {
        double v = 0.0;
        ServiceError err;
        if (!getNumber(j, k.c_str(), "", &v, &err)) return err;
        (k == "late_tolerance_s" ? s.late_tolerance_s : s.idle_timeout_s) = v;
      } else {
        return bad(k, "unknown field");
      }
    }
    return s;
  } catch (const std::exception& e) {
    return bad("", std::string("malformed request: ") + e.what());
  }
}

}  // namespace rtfgo::server::json_codec

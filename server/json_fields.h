// Field readers shared by the request parsers (json_codec_parse.cc,
// json_codec_raw.cc): each reads one value of a JSON object and on failure sets a
// ServiceError naming the field (400 malformed, 422 invalid value).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>

#include "rtfgo/time.h"
#include "server/service_types.h"

namespace rtfgo::server::json_codec::json_fields {

using json = nlohmann::ordered_json;

inline ServiceError bad(const std::string& field, const std::string& msg) {
  return makeError(ErrorKind::kBadRequest, msg, field);
}
inline ServiceError invalid(const std::string& field, const std::string& msg) {
  return makeError(ErrorKind::kInvalidValue, msg, field);
}

// A number, or "NaN"/"inf"/"-inf" given as a string (-> non-finite -> 422 later).
inline bool number(const json& j, double* out) {
  if (j.is_number()) {
    *out = j.get<double>();
    return true;
  }
  if (j.is_string()) {
    const std::string& s = j.get_ref<const std::string&>();
    if (s == "NaN" || s == "nan")
      *out = std::numeric_limits<double>::quiet_NaN();
    else if (s == "inf" || s == "Infinity")
      *out = std::numeric_limits<double>::infinity();
    else if (s == "-inf" || s == "-Infinity")
      *out = -std::numeric_limits<double>::infinity();
    else
      return false;
    return true;
  }
  return false;
}

// Reads obj[key] as a finite number; err set on failure.
inline bool getNumber(const json& obj, const char* key, const std::string& at, double* out, ServiceError* err,
                      bool required = true) {
  const auto it = obj.find(key);
  if (it == obj.end()) {
    if (required) *err = bad(at + key, "missing field");
    return !required;
  }
  if (!number(*it, out)) {
    *err = bad(at + key, "must be a number");
    return false;
  }
  if (!std::isfinite(*out)) {
    *err = invalid(at + key, "non-finite value");
    return false;
  }
  return true;
}

inline bool getVector3(const json& obj, const char* key, const std::string& at, Eigen::Vector3d* out,
                       ServiceError* err) {
  const auto it = obj.find(key);
  if (it == obj.end()) {
    *err = bad(at + key, "missing field");
    return false;
  }
  if (!it->is_array() || it->size() != 3) {
    *err = bad(at + key, "must be an array of 3 numbers");
    return false;
  }
  for (int k = 0; k < 3; ++k) {
    if (!number((*it)[static_cast<std::size_t>(k)], &(*out)[k])) {
      *err = bad(at + key, "must be an array of 3 numbers");
      return false;
    }
  }
  if (!out->allFinite()) {
    *err = invalid(at + key, "non-finite value");
    return false;
  }
  return true;
}

inline bool getTime(const json& obj, const std::string& at, TimeNs* t_ns, ServiceError* err) {
  if (const auto it = obj.find("t_ns"); it != obj.end()) {
    if (it->is_number_unsigned() && it->get<std::uint64_t>() > static_cast<std::uint64_t>(INT64_MAX)) {
      *err = invalid(at + "t_ns", "out of range");
      return false;
    }
    if (!it->is_number_integer()) {
      *err = bad(at + "t_ns", "must be an integer (GPS ns)");
      return false;
    }
    *t_ns = it->get<std::int64_t>();
    return true;
  }
  double t_s = 0.0;
  if (obj.find("t_s") == obj.end()) {
    *err = bad(at + "t_ns", "missing time (t_ns or t_s)");
    return false;
  }
  if (!getNumber(obj, "t_s", at, &t_s, err)) return false;
  if (!(t_s > 0.0) || t_s > 9.2e9) {
    *err = invalid(at + "t_s", "out of range (GPS seconds, > 0)");
    return false;
  }
  *t_ns = secondsToNs(t_s);
  return true;
}

}  // namespace rtfgo::server::json_codec::json_fields

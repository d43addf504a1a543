#include "rtfgo/io/config_json.h"

#include <cmath>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "io/csv_util.h"
#include "io/imu_presets.h"
#include "rtfgo/options_registry.h"

namespace rtfgo::io {

namespace {

using json = nlohmann::ordered_json;

// The writer puts the batch-refine and robust-window keys after
// gnss_noise_scale_max, not in header order: clients and tools diff the JSON a
// server hands out, so its layout is pinned (tests/data/options_written_defaults.json).
// Every other key is written in registry (= header) order.
constexpr const char* kWrittenAfterNoiseScaleMax[] = {
    "batch_refine_cauchy_scale", "batch_refine_min_scale_m", "robust_window_s",
    "robust_window_trigger",     "robust_window_hold_s",     "robust_window_min_scale_m",
};

bool writtenLate(const char* key) {
  for (const char* k : kWrittenAfterNoiseScaleMax) {
    if (std::string(k) == key) return true;
  }
  return false;
}

// "imu" for "imu.gyro_white_radps_sqrthz", "" for a top-level key.
std::string groupOf(const std::string& key) {
  const std::size_t dot = key.find('.');
  return dot == std::string::npos ? std::string() : key.substr(0, dot);
}

bool isGroup(const std::string& name) {
  for (const OptionField& f : estimatorOptionFields()) {
    if (groupOf(f.key) == name) return true;
  }
  return false;
}

Status typeError(const std::string& key, const char* expected) {
  return Status(StatusCode::kInvalidArgument, "config key '" + key + "': expected " + expected);
}

bool readReal(const json& j, bool null_is_inf, double* out) {
  if (j.is_number()) {
    *out = j.get<double>();
    return true;
  }
  if (j.is_null() && null_is_inf) {
    *out = std::numeric_limits<double>::infinity();
    return true;
  }
  if (j.is_string()) {
    const std::string& s = j.get_ref<const std::string&>();
    if (s == "inf" || s == "+inf" || s == "Infinity" || s == "+Infinity") {
      *out = std::numeric_limits<double>::infinity();
      return true;
    }
    if (s == "-inf" || s == "-Infinity") {
      *out = -std::numeric_limits<double>::infinity();
      return true;
    }
  }
  return false;
}

bool readFiniteArray3(const json& j, Eigen::Vector3d* out) {
  if (!j.is_array() || j.size() != 3) return false;
  for (int k = 0; k < 3; ++k) {
    if (!j[k].is_number()) return false;
    (*out)[k] = j[k].get<double>();
  }
  return true;
}

Status assign(const OptionField& f, const json& j, EstimatorOptions* o) {
  const std::string key = f.key;
  switch (f.kind) {
    case OptionKind::kReal: {
      const bool is_lag = (key == "lag_s");  // null = inf = batch, the spelling of "no lag"
      if (!readReal(j, is_lag, &f.realRef(*o))) {
        return typeError(key, is_lag ? "a number, \"inf\" or null" : "a number or \"inf\"");
      }
      return Status::Ok();
    }
    case OptionKind::kInt: {
      long long v = 0;
      if (j.is_number_integer() || j.is_number_unsigned()) {
        if (j.is_number_unsigned() &&
            j.get<unsigned long long>() > static_cast<unsigned long long>(std::numeric_limits<int>::max())) {
          return typeError(key, "an integer in the int range");
        }
        v = j.is_number_unsigned() ? static_cast<long long>(j.get<unsigned long long>()) : j.get<long long>();
      } else if (j.is_number_float() && std::isfinite(j.get<double>()) &&
                 j.get<double>() == std::floor(j.get<double>()) && std::fabs(j.get<double>()) < 2.2e9) {
        v = static_cast<long long>(j.get<double>());
      } else {
        return typeError(key, "an integer");
      }
      if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max()) {
        return typeError(key, "an integer in the int range");
      }
      o->*f.integer = static_cast<int>(v);
      return Status::Ok();
    }
    case OptionKind::kBool:
      if (!j.is_boolean()) return typeError(key, "true or false");
      o->*f.flag = j.get<bool>();
      return Status::Ok();
    case OptionKind::kLoss:
      if (!j.is_string() || !parseRobustLoss(j.get_ref<const std::string&>(), &(o->*f.loss))) {
        return typeError(key, "\"none\", \"huber\" or \"cauchy\"");
      }
      return Status::Ok();
    case OptionKind::kVec3:
      if (!readFiniteArray3(j, &(o->*f.vec3))) return typeError(key, "an array of 3 numbers");
      return Status::Ok();
    case OptionKind::kMat3: {
      if (!j.is_array() || j.size() != 3) return typeError(key, "3 rows of 3 numbers");
      Eigen::Matrix3d m;
      for (int r = 0; r < 3; ++r) {
        Eigen::Vector3d row;
        if (!readFiniteArray3(j[r], &row)) return typeError(key, "3 rows of 3 numbers");
        m.row(r) = row.transpose();
      }
      o->*f.mat3 = m;
      return Status::Ok();
    }
  }
  return Status(StatusCode::kInternal, "unhandled option kind");
}

// Looks the key up (registered and not a comment) and assigns the value.
Status assignKey(const std::string& key, const json& j, EstimatorOptions* o) {
  const OptionField* f = findOptionField(key);
  if (f == nullptr) return Status(StatusCode::kInvalidArgument, "unknown config key '" + key + "'");
  return assign(*f, j, o);
}

json realToJson(double v) {
  if (std::isfinite(v)) return v;
  if (std::isnan(v)) return "nan";
  return v > 0 ? "inf" : "-inf";
}

json toJson(const OptionField& f, const EstimatorOptions& o) {
  switch (f.kind) {
    case OptionKind::kReal: return realToJson(f.realValue(o));
    case OptionKind::kInt: return o.*f.integer;
    case OptionKind::kBool: return o.*f.flag;
    case OptionKind::kLoss: return robustLossName(o.*f.loss);
    case OptionKind::kVec3: {
      const Eigen::Vector3d& v = o.*f.vec3;
      return json::array({realToJson(v.x()), realToJson(v.y()), realToJson(v.z())});
    }
    case OptionKind::kMat3: {
      const Eigen::Matrix3d& m = o.*f.mat3;
      json rows = json::array();
      for (int r = 0; r < 3; ++r) {
        rows.push_back(json::array({realToJson(m(r, 0)), realToJson(m(r, 1)), realToJson(m(r, 2))}));
      }
      return rows;
    }
  }
  return nullptr;
}

// Puts the field under its group ("imu": {...}, created where its first field
// falls) or at the top level.
void emit(const OptionField& f, const EstimatorOptions& o, json* root) {
  const std::string key = f.key;
  const std::string group = groupOf(key);
  if (group.empty()) {
    (*root)[key] = toJson(f, o);
    return;
  }
  if (!root->contains(group)) (*root)[group] = json::object();
  (*root)[group][key.substr(group.size() + 1)] = toJson(f, o);
}

// Objects one key per line (2-space indent); arrays on one line: "[1.0, 0.0, 0.0]".
std::string dumpReadable(const json& j, int depth) {
  if (j.is_array()) {
    std::string s = "[";
    for (std::size_t i = 0; i < j.size(); ++i) s += (i > 0 ? ", " : "") + dumpReadable(j[i], depth);
    return s + "]";
  }
  if (!j.is_object()) return j.dump();
  const std::string pad(2 * (depth + 1), ' ');
  std::string s = "{\n";
  std::size_t i = 0;
  for (auto it = j.begin(); it != j.end(); ++it, ++i) {
    s += pad + json(it.key()).dump() + ": " + dumpReadable(it.value(), depth + 1);
    s += (i + 1 < j.size() ? ",\n" : "\n");
  }
  return s + std::string(2 * depth, ' ') + "}";
}

}  // namespace

Result<EstimatorOptions> parseEstimatorOptions(const std::string& json_text, const EstimatorOptions& base) {
  json root;
  try {
    root = json::parse(json_text);
  } catch (const json::exception& e) {  // caught here: nothing leaves the library
    return Status(StatusCode::kParseError, std::string("config is not valid JSON: ") + e.what());
  }
  if (!root.is_object()) return Status(StatusCode::kParseError, "config must be a JSON object");
  EstimatorOptions o = base;
  // The IMU grade first, so that every explicit key overrides it (io/imu_presets.h).
  if (const auto p = root.find("imu_preset"); p != root.end()) {
    if (!p->is_string()) return typeError("imu_preset", "a preset name");
    const Status st = applyImuPreset(p->get<std::string>(), &o);
    if (!st.ok()) return st;
  }
  if (const auto d = root.find("imu_datasheet"); d != root.end()) {
    if (!d->is_object()) return typeError("imu_datasheet", "an object");
    std::map<std::string, double> entries;
    for (auto it = d->begin(); it != d->end(); ++it) {
      if (!it.key().empty() && it.key()[0] == '_') continue;  // comment
      if (!it.value().is_number()) return typeError("imu_datasheet." + it.key(), "a positive number");
      entries[it.key()] = it.value().get<double>();
    }
    const Status st = applyImuDatasheet(entries, &o);
    if (!st.ok()) return st;
  }
  for (auto it = root.begin(); it != root.end(); ++it) {
    const std::string& key = it.key();
    if (!key.empty() && key[0] == '_') continue;  // comment
    if (key == "imu_preset" || key == "imu_datasheet") continue;  // applied above
    if (isGroup(key)) {
      if (!it.value().is_object()) return typeError(key, "an object");
      for (auto jt = it.value().begin(); jt != it.value().end(); ++jt) {
        if (!jt.key().empty() && jt.key()[0] == '_') continue;
        const Status st = assignKey(key + "." + jt.key(), jt.value(), &o);
        if (!st.ok()) return st;
      }
      continue;
    }
    // Dotted keys exist only nested: {"imu.gyro_white_radps_sqrthz": ...} is unknown.
    const Status st = key.find('.') == std::string::npos
                          ? assignKey(key, it.value(), &o)
                          : Status(StatusCode::kInvalidArgument, "unknown config key '" + key + "'");
    if (!st.ok()) return st;
  }
  const Status valid = o.validate();
  if (!valid.ok()) return valid;
  return o;
}

Result<EstimatorOptions> loadEstimatorOptions(const std::string& path, const EstimatorOptions& base) {
  std::string text;
  const Status st = readWholeFile(path, &text);
  if (!st.ok()) return st;
  Result<EstimatorOptions> r = parseEstimatorOptions(text, base);
  if (!r.ok()) return Status(r.status().code(), "'" + path + "': " + r.status().message());
  return r;
}

std::string estimatorOptionsToJson(const EstimatorOptions& options) {
  json root = json::object();
  for (const OptionField& f : estimatorOptionFields()) {
    if (writtenLate(f.key)) continue;
    emit(f, options, &root);
    if (std::string(f.key) == "gnss_noise_scale_max") {
      for (const char* late : kWrittenAfterNoiseScaleMax) {
        if (const OptionField* lf = findOptionField(late)) emit(*lf, options, &root);
      }
    }
  }
  // A late key whose anchor left the registry is still written (at the end).
  for (const char* late : kWrittenAfterNoiseScaleMax) {
    const OptionField* lf = findOptionField(late);
    if (lf != nullptr && !root.contains(late)) emit(*lf, options, &root);
  }
  return dumpReadable(root, 0) + "\n";
}

}  // namespace rtfgo::io

#include "io/config_json.h"

#include <cmath>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <vector>

#include "io/csv_util.h"
#include "io/imu_presets.h"

namespace rtfgo::io {

namespace {

using json = nlohmann::ordered_json;

enum class Kind { kReal, kInt, kBool, kLoss, kVec3, kMat3 };

struct Binding {
  const char* key;  // "imu.<field>" for the nested IMU noise
  Kind kind;
  void* field;
};

// Every field of EstimatorOptions, in header order (keep in sync with
// include/rtfgo/options.h; tests/config_json_test.cc checks the round trip).
std::vector<Binding> bindings(EstimatorOptions& o) {
  return {
      {"imu.gyro_white_radps_sqrthz", Kind::kReal, &o.imu.gyro_white_radps_sqrthz},
      {"imu.accel_white_mps2_sqrthz", Kind::kReal, &o.imu.accel_white_mps2_sqrthz},
      {"imu.gyro_bias_rw_radps2_sqrthz", Kind::kReal, &o.imu.gyro_bias_rw_radps2_sqrthz},
      {"imu.accel_bias_rw_mps3_sqrthz", Kind::kReal, &o.imu.accel_bias_rw_mps3_sqrthz},
      {"imu.gyro_bias_prior_radps", Kind::kReal, &o.imu.gyro_bias_prior_radps},
      {"imu.accel_bias_prior_mps2", Kind::kReal, &o.imu.accel_bias_prior_mps2},
      {"imu.bias_tau_s", Kind::kReal, &o.imu.bias_tau_s},
      {"l_b_ant_m", Kind::kVec3, &o.l_b_ant_m},
      {"l_b_out_m", Kind::kVec3, &o.l_b_out_m},
      {"R_v_b", Kind::kMat3, &o.R_v_b},
      {"earth_rotation", Kind::kBool, &o.earth_rotation},
      {"estimate_lever_arm", Kind::kBool, &o.estimate_lever_arm},
      {"lever_arm_sigma_m", Kind::kReal, &o.lever_arm_sigma_m},
      {"time_offset_s", Kind::kReal, &o.time_offset_s},
      {"estimate_time_offset", Kind::kBool, &o.estimate_time_offset},
      {"time_offset_sigma_s", Kind::kReal, &o.time_offset_sigma_s},
      {"time_offset_rw_s_sqrts", Kind::kReal, &o.time_offset_rw_s_sqrts},
      {"gnss_cov_scale", Kind::kReal, &o.gnss_cov_scale},
      {"gnss_min_sigma_m", Kind::kReal, &o.gnss_min_sigma_m},
      {"gnss_loss", Kind::kLoss, &o.gnss_loss},
      {"gnss_loss_scale", Kind::kReal, &o.gnss_loss_scale},
      {"gnss_chi2_gate", Kind::kReal, &o.gnss_chi2_gate},
      {"gnss_gate_max_consecutive", Kind::kInt, &o.gnss_gate_max_consecutive},
      {"gnss_step_gate", Kind::kReal, &o.gnss_step_gate},
      {"gnss_reanchor_step_gate", Kind::kReal, &o.gnss_reanchor_step_gate},
      {"gnss_step_sigma_h_m", Kind::kReal, &o.gnss_step_sigma_h_m},
      {"gnss_step_sigma_u_m", Kind::kReal, &o.gnss_step_sigma_u_m},
      {"gnss_noise_scale_time_s", Kind::kReal, &o.gnss_noise_scale_time_s},
      {"gnss_noise_scale_max", Kind::kReal, &o.gnss_noise_scale_max},
      {"batch_refine_cauchy_scale", Kind::kReal, &o.batch_refine_cauchy_scale},
      {"batch_refine_min_scale_m", Kind::kReal, &o.batch_refine_min_scale_m},
      {"robust_window_s", Kind::kReal, &o.robust_window_s},
      {"robust_window_trigger", Kind::kReal, &o.robust_window_trigger},
      {"robust_window_hold_s", Kind::kReal, &o.robust_window_hold_s},
      {"robust_window_min_scale_m", Kind::kReal, &o.robust_window_min_scale_m},
      {"gnss_noise_scale_correlation", Kind::kBool, &o.gnss_noise_scale_correlation},
      {"gnss_velocity", Kind::kBool, &o.gnss_velocity},
      {"gnss_velocity_cov_scale", Kind::kReal, &o.gnss_velocity_cov_scale},
      {"zupt", Kind::kBool, &o.zupt},
      {"zupt_sigma_mps", Kind::kReal, &o.zupt_sigma_mps},
      {"stationary_gyro_radps", Kind::kReal, &o.stationary_gyro_radps},
      {"stationary_accel_mps2", Kind::kReal, &o.stationary_accel_mps2},
      {"nhc", Kind::kBool, &o.nhc},
      {"nhc_sigma_mps", Kind::kReal, &o.nhc_sigma_mps},
      {"nhc_mount_calibration", Kind::kBool, &o.nhc_mount_calibration},
      {"nhc_mount_time_constant_s", Kind::kReal, &o.nhc_mount_time_constant_s},
      {"l_b_nhc_m", Kind::kVec3, &o.l_b_nhc_m},
      {"nhc_point_calibration", Kind::kBool, &o.nhc_point_calibration},
      {"lag_s", Kind::kReal, &o.lag_s},
      {"smoothing_latency", Kind::kInt, &o.smoothing_latency},
      {"max_node_interval_s", Kind::kReal, &o.max_node_interval_s},
      {"max_iterations", Kind::kInt, &o.max_iterations},
      {"chain_solver", Kind::kBool, &o.chain_solver},
      {"solver_function_tolerance", Kind::kReal, &o.solver_function_tolerance},
      {"max_solve_time_s", Kind::kReal, &o.max_solve_time_s},
      {"reintegrate_bias_threshold", Kind::kReal, &o.reintegrate_bias_threshold},
      {"max_propagation_s", Kind::kReal, &o.max_propagation_s},
      {"max_imu_gap_s", Kind::kReal, &o.max_imu_gap_s},
      {"init_min_speed_mps", Kind::kReal, &o.init_min_speed_mps},
      {"init_min_fixes", Kind::kInt, &o.init_min_fixes},
      {"init_yaw_sigma_rad", Kind::kReal, &o.init_yaw_sigma_rad},
      {"init_static_s", Kind::kReal, &o.init_static_s},
      {"nis_reset_threshold", Kind::kReal, &o.nis_reset_threshold},
      {"nis_reset_epochs", Kind::kInt, &o.nis_reset_epochs},
      {"reanchor_outage_s", Kind::kReal, &o.reanchor_outage_s},
      {"output_consider_gnss_error", Kind::kBool, &o.output_consider_gnss_error},
      {"gnss_consensus_window_s", Kind::kReal, &o.gnss_consensus_window_s},
      {"gnss_consensus_min_fixes", Kind::kInt, &o.gnss_consensus_min_fixes},
      {"gnss_consensus_min_span_s", Kind::kReal, &o.gnss_consensus_min_span_s},
  };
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

Status assign(const Binding& b, const std::string& key, const json& j) {
  switch (b.kind) {
    case Kind::kReal: {
      const bool is_lag = (key == "lag_s");
      if (!readReal(j, is_lag, static_cast<double*>(b.field))) {
        return typeError(key, is_lag ? "a number, \"inf\" or null" : "a number or \"inf\"");
      }
      return Status::Ok();
    }
    case Kind::kInt: {
      long long v = 0;
      if (j.is_number_integer() || j.is_number_unsigned()) {
        if (j.is_number_unsigned() && j.get<unsigned long long>() > static_cast<unsigned long long>(
                                                                          std::numeric_limits<int>::max())) {
          return typeError(key, "an integer in the int range");
        }
        v = j.is_number_unsigned() ? static_cast<long long>(j.get<unsigned long long>()) : j.get<long long>();
      } else if (j.is_number_float() && std::isfinite(j.get<double>()) && j.get<double>() == std::floor(j.get<double>()) &&
                 std::fabs(j.get<double>()) < 2.2e9) {
        v = static_cast<long long>(j.get<double>());
      } else {
        return typeError(key, "an integer");
      }
      if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max()) {
        return typeError(key, "an integer in the int range");
      }
      *static_cast<int*>(b.field) = static_cast<int>(v);
      return Status::Ok();
    }
    case Kind::kBool:
      if (!j.is_boolean()) return typeError(key, "true or false");
      *static_cast<bool*>(b.field) = j.get<bool>();
      return Status::Ok();
    case Kind::kLoss: {
      if (!j.is_string()) return typeError(key, "\"none\", \"huber\" or \"cauchy\"");
      const std::string& s = j.get_ref<const std::string&>();
      RobustLoss* l = static_cast<RobustLoss*>(b.field);
      if (s == "none") *l = RobustLoss::kNone;
      else if (s == "huber") *l = RobustLoss::kHuber;
      else if (s == "cauchy") *l = RobustLoss::kCauchy;
      else return typeError(key, "\"none\", \"huber\" or \"cauchy\"");
      return Status::Ok();
    }
    case Kind::kVec3:
      if (!readFiniteArray3(j, static_cast<Eigen::Vector3d*>(b.field))) return typeError(key, "an array of 3 numbers");
      return Status::Ok();
    case Kind::kMat3: {
      if (!j.is_array() || j.size() != 3) return typeError(key, "3 rows of 3 numbers");
      Eigen::Matrix3d m;
      for (int r = 0; r < 3; ++r) {
        Eigen::Vector3d row;
        if (!readFiniteArray3(j[r], &row)) return typeError(key, "3 rows of 3 numbers");
        m.row(r) = row.transpose();
      }
      *static_cast<Eigen::Matrix3d*>(b.field) = m;
      return Status::Ok();
    }
  }
  return Status(StatusCode::kInternal, "unhandled binding kind");
}

const Binding* lookup(const std::vector<Binding>& bs, const std::string& key) {
  for (const Binding& b : bs) {
    if (key == b.key) return &b;
  }
  return nullptr;
}

json realToJson(double v) {
  if (std::isfinite(v)) return v;
  if (std::isnan(v)) return "nan";
  return v > 0 ? "inf" : "-inf";
}

json toJson(const Binding& b) {
  switch (b.kind) {
    case Kind::kReal: return realToJson(*static_cast<const double*>(b.field));
    case Kind::kInt: return *static_cast<const int*>(b.field);
    case Kind::kBool: return *static_cast<const bool*>(b.field);
    case Kind::kLoss:
      switch (*static_cast<const RobustLoss*>(b.field)) {
        case RobustLoss::kNone: return "none";
        case RobustLoss::kHuber: return "huber";
        case RobustLoss::kCauchy: return "cauchy";
      }
      return "invalid";
    case Kind::kVec3: {
      const Eigen::Vector3d& v = *static_cast<const Eigen::Vector3d*>(b.field);
      return json::array({realToJson(v.x()), realToJson(v.y()), realToJson(v.z())});
    }
    case Kind::kMat3: {
      const Eigen::Matrix3d& m = *static_cast<const Eigen::Matrix3d*>(b.field);
      json rows = json::array();
      for (int r = 0; r < 3; ++r) rows.push_back(json::array({realToJson(m(r, 0)), realToJson(m(r, 1)), realToJson(m(r, 2))}));
      return rows;
    }
  }
  return nullptr;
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
  const std::vector<Binding> bs = bindings(o);
  for (auto it = root.begin(); it != root.end(); ++it) {
    const std::string& key = it.key();
    if (!key.empty() && key[0] == '_') continue;  // comment
    if (key == "imu_preset" || key == "imu_datasheet") continue;  // applied above
    if (key == "imu") {
      if (!it.value().is_object()) return typeError("imu", "an object");
      for (auto jt = it.value().begin(); jt != it.value().end(); ++jt) {
        if (!jt.key().empty() && jt.key()[0] == '_') continue;
        const std::string full = "imu." + jt.key();
        const Binding* b = lookup(bs, full);
        if (b == nullptr) return Status(StatusCode::kInvalidArgument, "unknown config key '" + full + "'");
        const Status st = assign(*b, full, jt.value());
        if (!st.ok()) return st;
      }
      continue;
    }
    const Binding* b = key.find('.') == std::string::npos ? lookup(bs, key) : nullptr;
    if (b == nullptr) return Status(StatusCode::kInvalidArgument, "unknown config key '" + key + "'");
    const Status st = assign(*b, key, it.value());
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
  EstimatorOptions copy = options;
  const std::vector<Binding> bs = bindings(copy);
  json root = json::object();
  json imu = json::object();
  for (const Binding& b : bs) {
    const std::string key = b.key;
    if (key.rfind("imu.", 0) == 0) {
      imu[key.substr(4)] = toJson(b);
      if (!root.contains("imu")) root["imu"] = json::object();  // keep "imu" first
    } else {
      root[key] = toJson(b);
    }
  }
  root["imu"] = imu;
  return dumpReadable(root, 0) + "\n";
}

}  // namespace rtfgo::io

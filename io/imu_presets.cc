#include "io/imu_presets.h"

#include <cmath>
#include <map>
#include <optional>

#include "io/imu_presets_data.h"
#include "rtfgo/io/config_json.h"

namespace rtfgo::io {

namespace {

constexpr double kDegToRad = M_PI / 180.0;
constexpr double kG0Mps2 = 9.80665;  // standard gravity: the g of "ug" and "mg" on datasheets

const std::vector<ImuPresetText>& presets() { return imuPresetTexts(); }

}  // namespace

std::vector<std::string> imuPresetNames() {
  std::vector<std::string> names;
  for (const ImuPresetText& p : presets()) names.emplace_back(p.name);
  return names;
}

const char* imuPresetText(const std::string& name) {
  for (const ImuPresetText& p : presets()) {
    if (name == p.name) return p.text;
  }
  return nullptr;
}

Status applyImuPreset(const std::string& name, EstimatorOptions* options) {
  const char* text = imuPresetText(name);
  if (text == nullptr) {
    std::string known;
    for (const std::string& n : imuPresetNames()) known += (known.empty() ? "" : ", ") + n;
    return Status(StatusCode::kInvalidArgument, "unknown imu_preset '" + name + "' (known: " + known + ")");
  }
  Result<EstimatorOptions> o = parseEstimatorOptions(text, *options);
  if (!o.ok()) return Status(o.status().code(), "imu_preset '" + name + "': " + o.status().message());
  *options = o.value();
  return Status::Ok();
}

Status applyImuDatasheet(const std::map<std::string, double>& datasheet, EstimatorOptions* options) {
  std::map<std::string, double> v;
  for (const auto& [key, value] : datasheet) {
    if (!std::isfinite(value) || value <= 0.0) {
      return Status(StatusCode::kInvalidArgument, "config key 'imu_datasheet." + key + "': expected a positive number");
    }
    v[key] = value;
  }
  auto take = [&](const char* k) -> std::optional<double> {
    const auto it = v.find(k);
    if (it == v.end()) return std::nullopt;
    const double x = it->second;
    v.erase(it);
    return x;
  };
  ImuNoise& n = options->imu;
  const std::optional<double> arw = take("gyro_arw_deg_sqrth");
  const std::optional<double> rate_density = take("gyro_noise_density_degps_sqrthz");
  const std::optional<double> vrw = take("accel_vrw_mps_sqrth");
  const std::optional<double> accel_density = take("accel_noise_density_ug_sqrthz");
  const std::optional<double> gyro_bi = take("gyro_bias_instability_degph");
  const std::optional<double> accel_bi = take("accel_bias_instability_ug");
  const std::optional<double> tau = take("bias_correlation_time_s");
  const std::optional<double> gyro_turn_on = take("gyro_turn_on_bias_degph");
  const std::optional<double> accel_turn_on = take("accel_turn_on_bias_mg");
  if (!v.empty()) {
    return Status(StatusCode::kInvalidArgument, "unknown config key 'imu_datasheet." + v.begin()->first + "'");
  }
  if (arw && rate_density) {
    return Status(StatusCode::kInvalidArgument,
                  "imu_datasheet: give gyro_arw_deg_sqrth or gyro_noise_density_degps_sqrthz, not both");
  }
  if (vrw && accel_density) {
    return Status(StatusCode::kInvalidArgument,
                  "imu_datasheet: give accel_vrw_mps_sqrth or accel_noise_density_ug_sqrthz, not both");
  }
  if ((gyro_bi || accel_bi) && !tau) {
    return Status(StatusCode::kInvalidArgument, "imu_datasheet: a bias instability needs its bias_correlation_time_s");
  }
  if (tau && !gyro_bi && !accel_bi) {
    return Status(StatusCode::kInvalidArgument,
                  "imu_datasheet: bias_correlation_time_s belongs to a bias instability (gyro_bias_instability_degph "
                  "or accel_bias_instability_ug); for a Gauss-Markov bias model set imu.bias_tau_s");
  }
  // 1 deg/sqrt(h) = (pi/180) rad / sqrt(3600 s) = (pi/180)/60 rad/s/sqrt(Hz).
  if (arw) n.gyro_white_radps_sqrthz = *arw * kDegToRad / 60.0;
  if (rate_density) n.gyro_white_radps_sqrthz = *rate_density * kDegToRad;
  if (vrw) n.accel_white_mps2_sqrthz = *vrw / 60.0;
  if (accel_density) n.accel_white_mps2_sqrthz = *accel_density * 1e-6 * kG0Mps2;
  if (gyro_bi) n.gyro_bias_rw_radps2_sqrthz = *gyro_bi * kDegToRad / 3600.0 * std::sqrt(2.0 / *tau);
  if (accel_bi) n.accel_bias_rw_mps3_sqrthz = *accel_bi * 1e-6 * kG0Mps2 * std::sqrt(2.0 / *tau);
  if (gyro_turn_on) n.gyro_bias_prior_radps = *gyro_turn_on * kDegToRad / 3600.0;
  if (accel_turn_on) n.accel_bias_prior_mps2 = *accel_turn_on * 1e-3 * kG0Mps2;
  return Status::Ok();
}

}  // namespace rtfgo::io

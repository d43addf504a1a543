// IMU grade presets and datasheet units for the estimator config.
//
// A preset is a partial estimator config (config/imu-presets/<name>.json,
// compiled into the library at build time so no install path is needed): the
// IMU noise of one grade, plus the two settings that follow from the grade (the
// Earth-fixed physics, worth metres per minute only from tactical grade up; the
// propagation cap through outages). Selected by "imu_preset": "<name>" in any
// estimator config or session options, `--imu-preset NAME` in the tools.
//
// "imu_datasheet": {...} gives the IMU noise in the units datasheets print,
// converted once here (all keys optional; each one sets one ImuNoise field):
//   gyro_arw_deg_sqrth              angle random walk, deg/sqrt(h)     -> gyro white, rad/s/sqrt(Hz): x (pi/180)/60
//   gyro_noise_density_degps_sqrthz rate noise density, deg/s/sqrt(Hz) -> gyro white: x pi/180
//   accel_vrw_mps_sqrth             velocity random walk, m/s/sqrt(h)  -> accel white, m/s^2/sqrt(Hz): /60
//   accel_noise_density_ug_sqrthz   noise density, ug/sqrt(Hz)         -> accel white: x 1e-6 g0
//   gyro_bias_instability_degph     bias instability B, deg/h  \  with bias_correlation_time_s tau (required
//   accel_bias_instability_ug       bias instability B, ug     /  with either): bias random walk = B sqrt(2/tau)
//   gyro_turn_on_bias_degph         turn-on bias sigma, deg/h          -> gyro bias prior, rad/s
//   accel_turn_on_bias_mg           turn-on bias sigma, mg             -> accel bias prior, m/s^2
// The estimator's bias is a random walk: a first-order Gauss-Markov bias of
// steady-state sigma B and correlation time tau is driven by white noise of
// density B sqrt(2/tau), so the random walk of that density has the same drift
// for t << tau (the datasheet's B is taken as the Gauss-Markov sigma, as the
// KF-GINS configs do; the Allan floor of such a process is ~0.6 B).
//
// Order: the preset first, then imu_datasheet, then every other key of the
// config (an explicit "imu" block or "max_propagation_s" overrides the preset).
#pragma once

#include <map>
#include <string>
#include <vector>

#include "rtfgo/options.h"
#include "rtfgo/status.h"

namespace rtfgo::io {

// Preset names in grade order: consumer, industrial, tactical, navigation.
std::vector<std::string> imuPresetNames();

// The preset's config text (its JSON file), or nullptr for an unknown name.
const char* imuPresetText(const std::string& name);

// Applies a preset onto *options (kInvalidArgument naming the known presets).
Status applyImuPreset(const std::string& name, EstimatorOptions* options);

// Applies the entries of an "imu_datasheet" object (key -> value, keys as
// above) onto options->imu (kInvalidArgument naming the key for an unknown key
// or a non-positive value, or a missing correlation time).
Status applyImuDatasheet(const std::map<std::string, double>& datasheet, EstimatorOptions* options);

}  // namespace rtfgo::io

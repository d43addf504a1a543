// EstimatorOptions <-> JSON (config/estimator.json; keys documented in
// config/README.md).
//
// Layout: one top-level key per EstimatorOptions field, named exactly like the
// field; the IMU noise densities nested under "imu": {...}. Vectors are
// arrays [x, y, z]; R_v_b is an array of 3 rows. Enums are strings
// ("gnss_loss": "none" | "huber" | "cauchy"). Any double may be given as the
// string "inf"/"Infinity" (or "-inf"); lag_s also accepts null = inf (batch).
// Keys starting with '_' are comments and ignored.
//
// Missing keys keep the value of `base`. Errors (nothing throws):
//  * not JSON (with the parser's position), or not an object -> kParseError;
//  * unknown key -> kInvalidArgument "unknown key 'imu.gyro_whte'";
//  * wrong type (string for a number, 2.5 for an int, 2 elements for a
//    vector, ...) -> kInvalidArgument naming the key;
//  * the result fails EstimatorOptions::validate() -> its Status.
#pragma once

#include <string>

#include "rtfgo/options.h"
#include "rtfgo/status.h"

namespace rtfgo::io {

Result<EstimatorOptions> parseEstimatorOptions(const std::string& json_text, const EstimatorOptions& base = {});

// Reads the file (kIoError if it cannot), then parseEstimatorOptions.
Result<EstimatorOptions> loadEstimatorOptions(const std::string& path, const EstimatorOptions& base = {});

// Every field, in header order, pretty-printed (2-space indent). Round-trips:
// parseEstimatorOptions(estimatorOptionsToJson(o)) == o for valid o.
std::string estimatorOptionsToJson(const EstimatorOptions& options);

}  // namespace rtfgo::io

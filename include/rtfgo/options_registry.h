// The one list of EstimatorOptions' fields: key, kind, where it lives, unit,
// allowed range and a one-line description. validate(), toString() and the
// JSON binding (rtfgo::io, io/config_json.cc) all walk this list, so a field
// entered here is range-checked, printed, read and written, and one left out
// is none of these (tests/options_test.cc lists every field to catch that).
//
// Public because rtfgo::io binds JSON through it and the core stays free of
// JSON: the kinds below are what a reader/writer of any format needs.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "rtfgo/options.h"

namespace rtfgo {

// C++ type of a field.
enum class OptionKind {
  kReal,  // double
  kInt,   // int
  kBool,  // bool
  kLoss,  // RobustLoss, written as its name
  kVec3,  // Eigen::Vector3d, a lever arm
  kMat3,  // Eigen::Matrix3d, a rotation
};

// Allowed range of a field. The real rules apply to kReal; each other kind has
// exactly one rule (its range is in the field or implied by the kind).
enum class OptionRule {
  kPositive,       // finite, > 0
  kNonNegative,    // finite, >= 0
  kFinite,         // any finite value (signed thresholds where <= 0 means off)
  kPositiveOrInf,  // > 0, +inf allowed
  kAtLeastOne,     // finite, >= 1 (a variance factor that never shrinks)
  kWithinOne,      // finite, |x| <= 1
  kDuration,       // finite, 0 <= x <= kOptionMaxDurationS (a span added to int64 ns times)
  kIntAtLeast,     // kInt: >= OptionField::min_int
  kAnyBool,        // kBool: both values valid
  kLossName,       // kLoss: one of the declared RobustLoss values
  kLeverArm,       // kVec3: finite, norm <= kOptionMaxLeverArmM
  kRotation,       // kMat3: finite, orthonormal within kOptionRotationTolerance, det > 0
};

constexpr double kOptionMaxLeverArmM = 100.0;        // |lever arm| above this is a unit error, m
constexpr double kOptionMaxDurationS = 1.0e6;        // ~11 days; far below the int64-ns range, s
constexpr double kOptionRotationTolerance = 1.0e-4;  // max |R^T R - I| entry, 1

// One field. Exactly one member pointer is set, the one of `kind` (imu_real
// for the ImuNoise fields, keyed "imu.<name>"); read it through the accessors.
struct OptionField {
  const char* key;  // as in config/estimator.json, "imu." for the nested IMU noise
  OptionKind kind;
  OptionRule rule;
  int min_int;              // kIntAtLeast's bound, else 0
  const char* unit;         // printed in brackets after the value ("" for none); may carry a note ("s (0: off)")
  const char* description;  // one line

  double EstimatorOptions::*real;
  double ImuNoise::*imu_real;
  int EstimatorOptions::*integer;
  bool EstimatorOptions::*flag;
  RobustLoss EstimatorOptions::*loss;
  Eigen::Vector3d EstimatorOptions::*vec3;
  Eigen::Matrix3d EstimatorOptions::*mat3;

  double& realRef(EstimatorOptions& o) const { return real != nullptr ? o.*real : o.imu.*imu_real; }
  double realValue(const EstimatorOptions& o) const { return real != nullptr ? o.*real : o.imu.*imu_real; }
};

// Every field, in header order (the order of toString()).
const std::vector<OptionField>& estimatorOptionFields();

// The field with this key, or nullptr.
const OptionField* findOptionField(const std::string& key);

// "none" / "huber" / "cauchy" ("invalid" for an undeclared value).
const char* robustLossName(RobustLoss loss);
// Inverse of robustLossName; false (and *out untouched) for any other text.
bool parseRobustLoss(const std::string& name, RobustLoss* out);

}  // namespace rtfgo

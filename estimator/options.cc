// EstimatorOptions::validate() and toString() (plain text; JSON lives in
// rtfgo::io, io/config_json.cc). Both walk the field registry
// (estimator/options_registry.cc), so a field cannot be printed but left
// unchecked; the rules that relate two fields follow the table walk.
#include "rtfgo/options.h"

#include <Eigen/LU>
#include <charconv>
#include <cmath>
#include <string>
#include <vector>

#include "rtfgo/options_registry.h"

namespace rtfgo {

namespace {

std::string num(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  const auto [ptr, ec] = std::to_chars(buf, buf + sizeof(buf), v);  // shortest round-trip
  return ec == std::errc() ? std::string(buf, ptr) : std::string("?");
}

std::string vec(const Eigen::Vector3d& v) { return "[" + num(v.x()) + ", " + num(v.y()) + ", " + num(v.z()) + "]"; }

// "" if x satisfies a real rule, else what it must be.
std::string realRange(double x, OptionRule rule) {
  switch (rule) {
    case OptionRule::kPositive: return std::isfinite(x) && x > 0.0 ? "" : "must be finite and > 0";
    case OptionRule::kNonNegative: return std::isfinite(x) && x >= 0.0 ? "" : "must be finite and >= 0";
    case OptionRule::kFinite: return std::isfinite(x) ? "" : "must be finite";
    case OptionRule::kPositiveOrInf: return x > 0.0 ? "" : "must be > 0 or inf";
    case OptionRule::kAtLeastOne: return std::isfinite(x) && x >= 1.0 ? "" : "must be finite and >= 1";
    case OptionRule::kWithinOne: return std::isfinite(x) && std::abs(x) <= 1.0 ? "" : "must be finite with |x| <= 1";
    case OptionRule::kDuration:
      return std::isfinite(x) && x >= 0.0 && x <= kOptionMaxDurationS
                 ? ""
                 : "must be in [0, " + num(kOptionMaxDurationS) + "]";
    default: return "has a rule that is not a real range";  // a registry row mixing kinds
  }
}

// "" if the field of o is in its registered range, else why not (without the key).
std::string rangeError(const OptionField& f, const EstimatorOptions& o) {
  switch (f.kind) {
    case OptionKind::kReal: {
      const double x = f.realValue(o);
      const std::string why = realRange(x, f.rule);
      return why.empty() ? "" : why + " (got " + num(x) + ")";
    }
    case OptionKind::kInt: {
      const int x = o.*f.integer;
      if (x >= f.min_int) return "";
      return "must be >= " + std::to_string(f.min_int) + " (got " + std::to_string(x) + ")";
    }
    case OptionKind::kBool: return "";
    case OptionKind::kLoss: {
      RobustLoss parsed = RobustLoss::kNone;
      return parseRobustLoss(robustLossName(o.*f.loss), &parsed) ? "" : "is not none/huber/cauchy";
    }
    case OptionKind::kVec3: {
      const Eigen::Vector3d& l = o.*f.vec3;
      if (l.allFinite() && l.norm() <= kOptionMaxLeverArmM) return "";
      return "must be finite with norm <= " + num(kOptionMaxLeverArmM) + " (got " + vec(l) + ")";
    }
    case OptionKind::kMat3: {
      const Eigen::Matrix3d& R = o.*f.mat3;
      if (!R.allFinite()) return "must be finite";
      const double err = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
      const double det = R.determinant();
      if (err <= kOptionRotationTolerance && det > 0.0) return "";
      return "is not a rotation (max |R^T R - I| = " + num(err) + ", det = " + num(det) + ")";
    }
  }
  return "has an unknown kind";
}

std::string valueText(const OptionField& f, const EstimatorOptions& o) {
  switch (f.kind) {
    case OptionKind::kReal: return num(f.realValue(o));
    case OptionKind::kInt: return std::to_string(o.*f.integer);
    case OptionKind::kBool: return o.*f.flag ? "true" : "false";
    case OptionKind::kLoss: return robustLossName(o.*f.loss);
    case OptionKind::kVec3: return vec(o.*f.vec3);
    case OptionKind::kMat3: {
      const Eigen::Matrix3d& R = o.*f.mat3;
      return "[" + vec(R.row(0).transpose()) + ", " + vec(R.row(1).transpose()) + ", " + vec(R.row(2).transpose()) +
             "]";
    }
  }
  return "?";
}

// "<gap>[unit]", or "" for a unitless field.
std::string unitSuffix(const OptionField& f, const char* gap) {
  return f.unit[0] == '\0' ? std::string() : gap + (std::string("[") + f.unit + "]");
}

// Rules that relate fields; each message names every field involved with its unit.
void crossFieldErrors(const EstimatorOptions& o, std::vector<std::string>* errors) {
  // The consensus needs its fixes to span min_span_s inside a window of
  // window_s; a longer span can never be met and silently disables it. "On"
  // as the estimator decides it (estimator_impl.h): a window and a fixed lag.
  const bool consensus_on = o.gnss_consensus_window_s > 0.0 && std::isfinite(o.lag_s);
  if (consensus_on && o.gnss_consensus_min_span_s > o.gnss_consensus_window_s) {
    errors->push_back("gnss_consensus_min_span_s (" + num(o.gnss_consensus_min_span_s) +
                      " s) exceeds gnss_consensus_window_s (" + num(o.gnss_consensus_window_s) +
                      " s): the consensus could never form (set the span <= the window, or the window 0 = off)");
  }
}

}  // namespace

Status EstimatorOptions::validate() const {
  std::vector<std::string> errors;
  for (const OptionField& f : estimatorOptionFields()) {
    const std::string why = rangeError(f, *this);
    if (!why.empty()) errors.push_back(std::string(f.key) + " " + why + unitSuffix(f, " "));
  }
  crossFieldErrors(*this, &errors);
  if (errors.empty()) return Status::Ok();
  std::string msg = "invalid EstimatorOptions: ";
  for (std::size_t i = 0; i < errors.size(); ++i) {
    if (i > 0) msg += "; ";
    msg += errors[i];
  }
  return Status(StatusCode::kInvalidArgument, msg);
}

std::string EstimatorOptions::toString() const {
  std::string out = "EstimatorOptions:\n";
  for (const OptionField& f : estimatorOptionFields()) {
    out += "  ";
    out += f.key;
    out += " = ";
    out += valueText(f, *this);
    out += unitSuffix(f, "  ");
    out += "\n";
  }
  return out;
}

}  // namespace rtfgo

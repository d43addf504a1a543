#include "io/dataset_noise.h"

#include <cmath>
#include <string>
#include <vector>

#include "io/json_util.h"

namespace rtfgo::io {

using json_util::endsWith;
using json_util::finiteNumber;
using json_util::json;
using json_util::member;
using json_util::startsWith;
using json_util::vector3;

namespace {

struct NoiseFields {
  bool gyro_white = false, accel_white = false, gyro_rw = false, accel_rw = false, turn_on = false, gm = false;
  bool any() const { return gyro_white || accel_white || gyro_rw || accel_rw || turn_on || gm; }
};

// Driving-noise variance density 2 sigma^2 / tau of a first-order Gauss-Markov
// bias {sigma_<unit>, tau_s}: the estimator's bias is a random walk, and the
// walk of density sqrt(rw^2 + 2 sigma^2 / tau) drifts as the Gauss-Markov plus
// random-walk bias does for t << tau. 0 when the entry is not usable.
double gaussMarkovRwVariance(const json& gm, const char* sigma_key, const std::string& where,
                             std::vector<std::string>* warn) {
  double sigma = 0.0, tau_s = 0.0;
  if (!gm.is_object() || !finiteNumber(member(gm, sigma_key), &sigma) || sigma <= 0.0 ||
      !finiteNumber(member(gm, "tau_s"), &tau_s) || tau_s <= 0.0) {
    warn->push_back(where + ": needs positive " + sigma_key + " and tau_s; ignored");
    return 0.0;
  }
  return 2.0 * sigma * sigma / tau_s;
}

double rmsOf(const Eigen::Vector3d& v) { return std::sqrt(v.squaredNorm() / 3.0); }

// Applies the noise keys of `obj` (non-recursive) onto `n`.
NoiseFields applyNoiseKeys(const json& obj, const std::string& set, ImuNoise* n, std::vector<std::string>* warn) {
  NoiseFields f;
  double gyro_gm_var = 0.0, accel_gm_var = 0.0;  // added to the random walk after every key is read
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    const std::string& key = it.key();
    const json& val = it.value();
    struct Rule {
      const char* prefix;
      const char* unit;
      double* field;
      bool* flag;
    };
    const Rule rules[] = {
        {"gyro_white_noise_density", "_radps_per_sqrtHz", &n->gyro_white_radps_sqrthz, &f.gyro_white},
        {"accel_white_noise_density", "_mps2_per_sqrtHz", &n->accel_white_mps2_sqrthz, &f.accel_white},
        {"gyro_bias_random_walk_density", "_radps2_per_sqrtHz", &n->gyro_bias_rw_radps2_sqrthz, &f.gyro_rw},
        {"accel_bias_random_walk_density", "_mps3_per_sqrtHz", &n->accel_bias_rw_mps3_sqrthz, &f.accel_rw},
    };
    for (const Rule& r : rules) {
      if (!startsWith(key, r.prefix)) continue;
      double v = 0.0;
      if (!endsWith(key, r.unit)) {
        warn->push_back(set + "." + key + ": unit not recognized (expected " + r.prefix + r.unit + "); ignored");
      } else if (!finiteNumber(&val, &v) || v <= 0.0) {
        warn->push_back(set + "." + key + ": not a positive number; ignored");
      } else {
        *r.field = v;
        *r.flag = true;
      }
    }
    Eigen::Vector3d xyz;
    if (key == "gyro_radps_per_sqrtHz_xyz" && vector3(&val, &xyz) && xyz.minCoeff() > 0.0) {
      n->gyro_white_radps_sqrthz = rmsOf(xyz);
      f.gyro_white = true;
    } else if (key == "accel_mps2_per_sqrtHz_xyz" && vector3(&val, &xyz) && xyz.minCoeff() > 0.0) {
      n->accel_white_mps2_sqrthz = rmsOf(xyz);
      f.accel_white = true;
    } else if (key == "turn_on_bias_sigma" && val.is_object()) {
      double g = 0.0, a = 0.0;
      const bool has_g = finiteNumber(member(val, "gyro_radps"), &g) && g > 0.0;
      const bool has_a = finiteNumber(member(val, "accel_mps2"), &a) && a > 0.0;
      if (has_g) n->gyro_bias_prior_radps = g;
      if (has_a) n->accel_bias_prior_mps2 = a;
      if (!has_g || !has_a) warn->push_back(set + ".turn_on_bias_sigma: gyro_radps/accel_mps2 missing or invalid");
      f.turn_on = has_g || has_a;
    } else if (key == "gyro_bias_instability_gauss_markov" || key == "accel_bias_instability_gauss_markov") {
      std::string where = set;
      where += '.';
      where += key;
      const bool gyro = key[0] == 'g';
      (gyro ? gyro_gm_var : accel_gm_var) =
          gaussMarkovRwVariance(val, gyro ? "sigma_radps" : "sigma_mps2", where, warn);
    }
  }
  if (gyro_gm_var > 0.0) {
    n->gyro_bias_rw_radps2_sqrthz = std::sqrt(std::pow(n->gyro_bias_rw_radps2_sqrthz, 2) + gyro_gm_var);
    f.gm = true;
  }
  if (accel_gm_var > 0.0) {
    n->accel_bias_rw_mps3_sqrthz = std::sqrt(std::pow(n->accel_bias_rw_mps3_sqrthz, 2) + accel_gm_var);
    f.gm = true;
  }
  return f;
}

void readNoiseSet(const std::string& name, const json& obj, const ImuNoise& base, DatasetInfo* info) {
  ImuNoise n = base;
  const NoiseFields f = applyNoiseKeys(obj, name, &n, &info->warnings);
  if (!f.any()) {
    info->warnings.push_back(name + ": no noise keys found; set ignored");
    return;
  }
  if (name == "imu_noise") {
    if (!f.gyro_white || !f.accel_white) info->warnings.push_back("imu_noise: white noise missing; default used");
    if (!f.gyro_rw || !f.accel_rw) info->warnings.push_back("imu_noise: bias random walk missing; default used");
    if (!f.turn_on) info->warnings.push_back("imu_noise: turn_on_bias_sigma missing; default used");
  }
  info->imu_noise[name] = n;
  // Nested sets (merged over this one).
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    if (!it.value().is_object() || it.key() == "turn_on_bias_sigma") continue;
    ImuNoise child = n;
    std::vector<std::string> child_warn;
    const bool any = applyNoiseKeys(it.value(), name + "." + it.key(), &child, &child_warn).any();
    info->warnings.insert(info->warnings.end(), child_warn.begin(), child_warn.end());
    if (!any) continue;
    std::string child_name = it.key();
    if (info->imu_noise.count(child_name) != 0) child_name = name + "." + it.key();
    info->imu_noise[child_name] = child;
  }
}

}  // namespace

void readImuNoiseSets(const json& root, DatasetInfo* info) {
  const json* main_set = member(root, "imu_noise");
  if (main_set != nullptr && main_set->is_object()) readNoiseSet("imu_noise", *main_set, ImuNoise{}, info);
  if (info->imu_noise.count("imu_noise") == 0) {
    info->warnings.push_back("no usable imu_noise: ImuNoise defaults used");
    info->imu_noise["imu_noise"] = ImuNoise{};
  }
  const ImuNoise base = info->imu_noise["imu_noise"];
  for (auto it = root.begin(); it != root.end(); ++it) {
    if (it.key() == "imu_noise" || !startsWith(it.key(), "imu_noise") || !it.value().is_object()) continue;
    readNoiseSet(it.key(), it.value(), base, info);
  }
}

}  // namespace rtfgo::io

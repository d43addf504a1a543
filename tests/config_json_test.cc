// JSON config: round trip of every field, strict keys and types, infinity
// spellings, partial configs over a base, validation, and that
// config/estimator.json holds every field at its in-class default.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "rtfgo/io/config_json.h"
#include "tests/support/test_files.h"

namespace rtfgo::io {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// toString() prints every field with shortest round-trip numbers
// (tests/options_test.cc), so equal strings <=> equal options.
void expectSame(const EstimatorOptions& a, const EstimatorOptions& b) { EXPECT_EQ(a.toString(), b.toString()); }

EstimatorOptions allChanged() {
  EstimatorOptions o;
  o.imu.gyro_white_radps_sqrthz = 0.010270904839480961;
  o.imu.accel_white_mps2_sqrthz = 0.011197412605492375;
  o.imu.gyro_bias_rw_radps2_sqrthz = 9.13553839948819e-05;
  o.imu.accel_bias_rw_mps3_sqrthz = 0.00011751767903346351;
  o.imu.gyro_bias_prior_radps = 0.003490658503988659;
  o.imu.accel_bias_prior_mps2 = 0.15;
  o.imu.bias_tau_s = 120.0;
  o.l_b_ant_m = Eigen::Vector3d(0.0, 0.86, -0.31);
  o.l_b_out_m = Eigen::Vector3d(0.0, 0.0, 0.14);
  o.R_v_b << -0.98866, -0.092586, 0.118231, -0.093239, 0.995644, 0.0, -0.117716, -0.011024, -0.992986;
  o.earth_rotation = true;
  o.estimate_lever_arm = true;
  o.lever_arm_sigma_m = 0.2;
  o.time_offset_s = -0.085;
  o.estimate_time_offset = !o.estimate_time_offset;
  o.time_offset_sigma_s = 0.03;
  o.time_offset_rw_s_sqrts = 0.002;
  o.gnss_cov_scale = 1.5;
  o.gnss_min_sigma_m = 0.1;
  o.gnss_loss = RobustLoss::kCauchy;
  o.gnss_loss_scale = 2.0;
  o.batch_refine_cauchy_scale = 0.8;
  o.batch_refine_min_scale_m = 0.5;
  o.robust_window_s = 90.0;
  o.robust_window_trigger = 6.0;
  o.robust_window_hold_s = 30.0;
  o.robust_window_min_scale_m = 2.0;
  o.gnss_chi2_gate = -1.0;
  o.gnss_gate_max_consecutive = 7;
  o.gnss_step_gate = 9.0;
  o.gnss_reanchor_step_gate = 30.0;
  o.gnss_step_sigma_h_m = 0.7;
  o.gnss_step_sigma_u_m = 1.3;
  o.gnss_noise_scale_time_s = 25.0;
  o.gnss_noise_scale_max = 400.0;
  o.gnss_noise_scale_correlation = false;
  o.gnss_velocity = true;
  o.gnss_velocity_cov_scale = 3.0;
  o.zupt = false;
  o.zupt_sigma_mps = 0.03;
  o.stationary_gyro_radps = 0.01;
  o.stationary_accel_mps2 = 0.2;
  o.nhc = false;
  o.nhc_sigma_mps = 0.25;
  o.nhc_mount_calibration = !o.nhc_mount_calibration;
  o.nhc_mount_time_constant_s = 45.0;
  o.l_b_nhc_m = Eigen::Vector3d(0.0, -0.6, 0.1);
  o.nhc_point_calibration = !o.nhc_point_calibration;
  o.lag_s = kInf;
  o.smoothing_latency = 2;
  o.max_node_interval_s = 0.5;
  o.max_iterations = 20;
  o.chain_solver = false;
  o.solver_function_tolerance = 1e-8;
  o.max_solve_time_s = 0.1;
  o.reintegrate_bias_threshold = 0.01;
  o.max_propagation_s = 6.0;
  o.max_imu_gap_s = 0.25;
  o.init_min_speed_mps = 1.5;
  o.init_min_fixes = 4;
  o.init_yaw_sigma_rad = 0.3;
  o.init_static_s = 1.0;
  o.nis_reset_threshold = 50.0;
  o.nis_reset_epochs = 5;
  o.reanchor_outage_s = 12.0;
  o.output_consider_gnss_error = false;
  o.gnss_consensus_window_s = 25.0;
  o.gnss_consensus_min_fixes = 5;
  o.gnss_consensus_min_span_s = 3.0;
  return o;
}

TEST(ConfigJson, RoundTripsEveryField) {
  const EstimatorOptions defaults;
  auto d = parseEstimatorOptions(estimatorOptionsToJson(defaults));
  ASSERT_TRUE(d.ok()) << d.status().toString();
  expectSame(d.value(), defaults);

  const EstimatorOptions changed = allChanged();
  ASSERT_TRUE(changed.validate().ok()) << changed.validate().message();
  const std::string text = estimatorOptionsToJson(changed);
  auto c = parseEstimatorOptions(text);
  ASSERT_TRUE(c.ok()) << c.status().toString();
  expectSame(c.value(), changed);
  // Every field differs from its default, so the round trip is not vacuous:
  // each line of toString() except the title differs.
  std::istringstream a(defaults.toString()), b(changed.toString());
  std::string la, lb;
  std::getline(a, la);
  std::getline(b, lb);
  while (std::getline(a, la) && std::getline(b, lb)) EXPECT_NE(la, lb);
  EXPECT_NE(text.find("\"lag_s\": \"inf\""), std::string::npos) << text;
  EXPECT_NE(text.find("\"gnss_loss\": \"cauchy\""), std::string::npos);
}

TEST(ConfigJson, PartialConfigKeepsBaseAndComments) {
  EstimatorOptions base;
  base.zupt_sigma_mps = 0.07;
  base.l_b_ant_m = Eigen::Vector3d(1, 2, 3);
  auto r = parseEstimatorOptions(R"({"_comment": "tuning for the drive", "imu": {"_note": "x",
      "gyro_white_radps_sqrthz": 0.002}, "smoothing_latency": 2, "gnss_loss": "none"})", base);
  ASSERT_TRUE(r.ok()) << r.status().toString();
  EXPECT_EQ(r->zupt_sigma_mps, 0.07);
  EXPECT_EQ(r->l_b_ant_m, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(r->imu.gyro_white_radps_sqrthz, 0.002);
  EXPECT_EQ(r->imu.accel_white_mps2_sqrthz, base.imu.accel_white_mps2_sqrthz);
  EXPECT_EQ(r->smoothing_latency, 2);
  EXPECT_EQ(r->gnss_loss, RobustLoss::kNone);
  auto empty = parseEstimatorOptions("{}", base);
  ASSERT_TRUE(empty.ok());
  expectSame(empty.value(), base);
}

TEST(ConfigJson, InfinitySpellings) {
  for (const char* v : {"\"inf\"", "\"Infinity\"", "\"+inf\"", "null"}) {
    auto r = parseEstimatorOptions(std::string("{\"lag_s\": ") + v + "}");
    ASSERT_TRUE(r.ok()) << v << ": " << r.status().toString();
    EXPECT_EQ(r->lag_s, kInf) << v;
  }
  auto r = parseEstimatorOptions(R"({"lag_s": 2.5, "max_iterations": 3.0, "nis_reset_threshold": "inf"})");
  ASSERT_TRUE(r.ok()) << r.status().toString();
  EXPECT_EQ(r->lag_s, 2.5);
  EXPECT_EQ(r->max_iterations, 3);
  EXPECT_EQ(r->nis_reset_threshold, kInf);
  // null means inf only for lag_s; inf where it is not allowed fails validation, naming the field.
  auto n = parseEstimatorOptions(R"({"max_propagation_s": null})");
  EXPECT_EQ(n.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(n.status().message().find("max_propagation_s"), std::string::npos);
  auto i = parseEstimatorOptions(R"({"max_propagation_s": "inf"})");
  EXPECT_EQ(i.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(i.status().message().find("max_propagation_s"), std::string::npos);
}

TEST(ConfigJson, UnknownKeysAndWrongTypesNameTheKey) {
  struct Bad {
    const char* json;
    const char* key;
  };
  const Bad bad[] = {
      {R"({"lag": 5})", "lag"},
      {R"({"imu": {"gyro_whte_radps_sqrthz": 1e-3}})", "imu.gyro_whte_radps_sqrthz"},
      {R"({"imu.gyro_white_radps_sqrthz": 1e-3})", "imu.gyro_white_radps_sqrthz"},  // no dotted keys
      {R"({"lag_s": "ten"})", "lag_s"},
      {R"({"lag_s": true})", "lag_s"},
      {R"({"max_iterations": 2.5})", "max_iterations"},
      {R"({"max_iterations": "10"})", "max_iterations"},
      {R"({"max_iterations": 1e12})", "max_iterations"},
      {R"({"zupt": 1})", "zupt"},
      {R"({"l_b_ant_m": [1, 2]})", "l_b_ant_m"},
      {R"({"l_b_ant_m": [1, 2, "3"]})", "l_b_ant_m"},
      {R"({"R_v_b": [[1,0,0],[0,1,0]]})", "R_v_b"},
      {R"({"R_v_b": [1,0,0,0,1,0,0,0,1]})", "R_v_b"},
      {R"({"gnss_loss": "tukey"})", "gnss_loss"},
      {R"({"gnss_loss": 1})", "gnss_loss"},
      {R"({"imu": 5})", "imu"},
  };
  for (const Bad& b : bad) {
    auto r = parseEstimatorOptions(b.json);
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument) << b.json;
    EXPECT_NE(r.status().message().find(std::string("'") + b.key + "'"), std::string::npos)
        << b.json << " -> " << r.status().message();
  }
}

TEST(ConfigJson, SyntaxAndValidationErrors) {
  EXPECT_EQ(parseEstimatorOptions("{\"lag_s\": 5,}").status().code(), StatusCode::kParseError);
  EXPECT_EQ(parseEstimatorOptions("").status().code(), StatusCode::kParseError);
  EXPECT_EQ(parseEstimatorOptions("[1, 2]").status().code(), StatusCode::kParseError);
  auto neg = parseEstimatorOptions(R"({"zupt_sigma_mps": -0.1})");
  EXPECT_EQ(neg.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(neg.status().message().find("zupt_sigma_mps"), std::string::npos);
  auto refl = parseEstimatorOptions(R"({"R_v_b": [[1,0,0],[0,1,0],[0,0,-1]]})");
  EXPECT_NE(refl.status().message().find("R_v_b"), std::string::npos);
  EXPECT_EQ(loadEstimatorOptions(::testing::TempDir() + "/rtfgo_cfg_missing.json").status().code(), StatusCode::kIoError);
  const std::string path = ::testing::TempDir() + "/rtfgo_cfg_bad_" + std::to_string(::getpid()) + ".json";
  std::ofstream(path) << "{\"nhc\": \"yes\"}";
  auto f = loadEstimatorOptions(path);
  std::remove(path.c_str());
  EXPECT_EQ(f.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(f.status().message().find(path), std::string::npos);  // the file is named
}

// config/estimator.json: all fields, the in-class defaults.
TEST(ConfigJson, ShippedConfigIsCompleteAndDefault) {
  const std::string path = test::sourceDir() + "/config/estimator.json";
  std::ifstream in(path);
  if (!in.good()) GTEST_SKIP() << path << " not found (set RTFGO_SOURCE_DIR)";
  auto r = loadEstimatorOptions(path);
  ASSERT_TRUE(r.ok()) << r.status().toString();
  expectSame(r.value(), EstimatorOptions{});
  // Every key the writer emits is present in the file (no field left to its default silently).
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const nlohmann::json file = nlohmann::json::parse(text, nullptr, false);
  const nlohmann::json all = nlohmann::json::parse(estimatorOptionsToJson(EstimatorOptions{}));
  ASSERT_TRUE(file.is_object());
  for (auto it = all.begin(); it != all.end(); ++it) {
    ASSERT_TRUE(file.contains(it.key())) << it.key();
    if (it.value().is_object()) {
      for (auto jt = it.value().begin(); jt != it.value().end(); ++jt) {
        EXPECT_TRUE(file[it.key()].contains(jt.key())) << it.key() << "." << jt.key();
      }
    }
  }
}

}  // namespace
}  // namespace rtfgo::io

// IMU grade presets (config/imu-presets/*.json, compiled in) and datasheet
// units in the estimator config (io/imu_presets.h).
#include "io/imu_presets.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include "rtfgo/io/config_json.h"
#include "tests/support/test_files.h"

namespace rtfgo::io {
namespace {

constexpr double kDegToRad = M_PI / 180.0;
constexpr double kG0 = 9.80665;

TEST(ImuPresets, EveryGradeIsAValidConfigAndTheGradesOrderTheNoise) {
  const std::vector<std::string> names = imuPresetNames();
  ASSERT_EQ(names, (std::vector<std::string>{"consumer", "industrial", "tactical", "navigation"}));
  EstimatorOptions previous;
  bool first = true;
  for (const std::string& name : names) {
    SCOPED_TRACE(name);
    const char* text = imuPresetText(name);
    ASSERT_NE(text, nullptr);
    EXPECT_EQ(std::string(text).find("imu_preset"), std::string::npos);  // a preset names no other preset
    EstimatorOptions o;
    ASSERT_TRUE(applyImuPreset(name, &o).ok());
    EXPECT_TRUE(o.validate().ok());
    if (!first) {  // each grade is quieter than the one before, and bridges longer outages
      EXPECT_LT(o.imu.gyro_white_radps_sqrthz, previous.imu.gyro_white_radps_sqrthz);
      EXPECT_LT(o.imu.accel_white_mps2_sqrthz, previous.imu.accel_white_mps2_sqrthz);
      EXPECT_LT(o.imu.gyro_bias_rw_radps2_sqrthz, previous.imu.gyro_bias_rw_radps2_sqrthz);
      EXPECT_LT(o.imu.gyro_bias_prior_radps, previous.imu.gyro_bias_prior_radps);
      EXPECT_GT(o.max_propagation_s, previous.max_propagation_s);
    }
    previous = o;
    first = false;
  }
}

// The consumer preset is the IMU block of the default config: "one config for
// everything" stays what it was.
TEST(ImuPresets, ConsumerIsTheDefaultConfig) {
  Result<EstimatorOptions> shipped = loadEstimatorOptions(test::sourceDir() + "/config/estimator.json");
  ASSERT_TRUE(shipped.ok()) << shipped.status().toString();
  EstimatorOptions o = shipped.value();
  ASSERT_TRUE(applyImuPreset("consumer", &o).ok());
  EXPECT_EQ(estimatorOptionsToJson(o), estimatorOptionsToJson(shipped.value()));
}

TEST(ImuPresets, TacticalInSiUnits) {
  EstimatorOptions o;
  ASSERT_TRUE(applyImuPreset("tactical", &o).ok());
  EXPECT_NEAR(o.imu.gyro_white_radps_sqrthz, 0.1 * kDegToRad / 60.0, 1e-15);  // 0.1 deg/sqrt(h)
  EXPECT_NEAR(o.imu.accel_white_mps2_sqrthz, 0.1 / 60.0, 1e-15);              // 0.1 m/s/sqrt(h)
  EXPECT_NEAR(o.imu.gyro_bias_rw_radps2_sqrthz, 0.5 * kDegToRad / 3600.0 * std::sqrt(2.0 / 300.0), 1e-18);
  EXPECT_NEAR(o.imu.accel_bias_rw_mps3_sqrthz, 25e-6 * kG0 * std::sqrt(2.0 / 300.0), 1e-15);
  EXPECT_NEAR(o.imu.gyro_bias_prior_radps, 5.0 * kDegToRad / 3600.0, 1e-15);
  EXPECT_NEAR(o.imu.accel_bias_prior_mps2, 2e-3 * kG0, 1e-15);
  EXPECT_TRUE(o.earth_rotation);
  EXPECT_EQ(o.max_propagation_s, 90.0);
}

TEST(ImuPresets, SelectedInAnyConfigAndExplicitKeysOverrideIt) {
  // The explicit keys win whatever their place in the object.
  auto o = parseEstimatorOptions(
      R"({"max_propagation_s": 5, "imu": {"gyro_white_radps_sqrthz": 1e-4}, "imu_preset": "tactical"})");
  ASSERT_TRUE(o.ok()) << o.status().toString();
  EXPECT_EQ(o->max_propagation_s, 5.0);
  EXPECT_EQ(o->imu.gyro_white_radps_sqrthz, 1e-4);
  EXPECT_NEAR(o->imu.accel_white_mps2_sqrthz, 0.1 / 60.0, 1e-15);  // the rest from the preset
  EXPECT_TRUE(o->earth_rotation);
  // The written config holds the resolved values and reads back the same.
  auto again = parseEstimatorOptions(estimatorOptionsToJson(o.value()));
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(estimatorOptionsToJson(again.value()), estimatorOptionsToJson(o.value()));

  auto bad = parseEstimatorOptions(R"({"imu_preset": "automotive"})");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("unknown imu_preset 'automotive' (known: consumer, industrial, tactical, "
                                        "navigation)"),
            std::string::npos)
      << bad.status().message();
  EXPECT_FALSE(parseEstimatorOptions(R"({"imu_preset": 3})").ok());
}

TEST(ImuDatasheet, UnitsAreConvertedOnce) {
  auto o = parseEstimatorOptions(R"({"imu_datasheet": {
      "gyro_noise_density_degps_sqrthz": 0.03, "accel_noise_density_ug_sqrthz": 80,
      "gyro_bias_instability_degph": 18, "accel_bias_instability_ug": 40, "bias_correlation_time_s": 300,
      "gyro_turn_on_bias_degph": 720, "accel_turn_on_bias_mg": 5, "_note": "MTi-10 datasheet"}})");
  ASSERT_TRUE(o.ok()) << o.status().toString();
  EXPECT_NEAR(o->imu.gyro_white_radps_sqrthz, 0.03 * kDegToRad, 1e-15);
  EXPECT_NEAR(o->imu.accel_white_mps2_sqrthz, 80e-6 * kG0, 1e-15);
  EXPECT_NEAR(o->imu.gyro_bias_rw_radps2_sqrthz, 18.0 * kDegToRad / 3600.0 * std::sqrt(2.0 / 300.0), 1e-18);
  EXPECT_NEAR(o->imu.accel_bias_rw_mps3_sqrthz, 40e-6 * kG0 * std::sqrt(2.0 / 300.0), 1e-15);
  EXPECT_NEAR(o->imu.gyro_bias_prior_radps, 0.2 * kDegToRad, 1e-15);  // 720 deg/h = 0.2 deg/s
  EXPECT_NEAR(o->imu.accel_bias_prior_mps2, 5e-3 * kG0, 1e-15);
}

TEST(ImuDatasheet, BadEntriesAreRefusedNamingTheKey) {
  const std::pair<const char*, const char*> cases[] = {
      {R"({"imu_datasheet": {"gyro_arw_deg_per_sqrth": 0.1}})", "imu_datasheet.gyro_arw_deg_per_sqrth"},
      {R"({"imu_datasheet": {"gyro_arw_deg_sqrth": -0.1}})", "imu_datasheet.gyro_arw_deg_sqrth"},
      {R"({"imu_datasheet": {"gyro_arw_deg_sqrth": "0.1"}})", "imu_datasheet.gyro_arw_deg_sqrth"},
      {R"({"imu_datasheet": {"gyro_bias_instability_degph": 1}})", "bias_correlation_time_s"},
      {R"({"imu_datasheet": {"bias_correlation_time_s": 300}})", "imu.bias_tau_s"},
      {R"({"imu_datasheet": {"gyro_arw_deg_sqrth": 0.1, "gyro_noise_density_degps_sqrthz": 0.01}})", "not both"},
      {R"({"imu_datasheet": [0.1]})", "imu_datasheet"},
  };
  for (const auto& [text, part] : cases) {
    SCOPED_TRACE(text);
    auto r = parseEstimatorOptions(text);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
    EXPECT_NE(r.status().message().find(part), std::string::npos) << r.status().message();
  }
}

// config/README.md tells how to pick each preset.
TEST(ImuPresets, DocumentedInTheConfigReadme) {
  std::ifstream in(test::sourceDir() + "/config/README.md");
  ASSERT_TRUE(in.good());
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string doc = ss.str();
  EXPECT_NE(doc.find("imu_datasheet"), std::string::npos);
  for (const std::string& name : imuPresetNames()) {
    EXPECT_NE(doc.find("`" + name + "`"), std::string::npos) << name;
  }
}

}  // namespace
}  // namespace rtfgo::io

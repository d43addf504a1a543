// The field registry of EstimatorOptions (include/rtfgo/options_registry.h)
// drives validate(), toString() and the JSON binding. Checked here for every
// registered field: a different valid value round-trips through JSON, a value
// just outside the registered range is refused naming the field and its unit,
// the range's own edge is accepted, and unknown keys are refused. Plus the
// cross-field rules, and that the keys are config/estimator.json's and
// config/README.md's table rows, in order.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <fstream>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "rtfgo/io/config_json.h"
#include "rtfgo/options_registry.h"
#include "tests/support/test_files.h"

namespace rtfgo {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

// The line "  <key> = ..." of toString(): the printed value of one field.
std::string printedLine(const EstimatorOptions& o, const OptionField& f) {
  const std::string s = o.toString();
  const std::string head = std::string("  ") + f.key + " = ";
  const std::size_t at = s.find(head);
  if (at == std::string::npos) return "";
  return s.substr(at, s.find('\n', at) - at);
}

// A valid value of f different from its default.
void setOther(const OptionField& f, EstimatorOptions& o) {
  switch (f.kind) {
    case OptionKind::kReal: {
      double& x = f.realRef(o);
      switch (f.rule) {
        case OptionRule::kPositive: x = 1.5 * x; break;
        case OptionRule::kNonNegative: x += 0.125; break;
        case OptionRule::kFinite: x += 1.25; break;
        case OptionRule::kPositiveOrInf: x = std::isfinite(x) ? kInf : 7.5; break;
        case OptionRule::kAtLeastOne: x += 1.0; break;
        case OptionRule::kWithinOne: x = x == -0.125 ? 0.25 : -0.125; break;
        case OptionRule::kDuration: x += 1.0; break;
        default: ADD_FAILURE() << f.key << ": real field with a non-real rule";
      }
      break;
    }
    case OptionKind::kInt: o.*f.integer += 1; break;
    case OptionKind::kBool: o.*f.flag = !(o.*f.flag); break;
    case OptionKind::kLoss:
      o.*f.loss = o.*f.loss == RobustLoss::kCauchy ? RobustLoss::kNone : RobustLoss::kCauchy;
      break;
    case OptionKind::kVec3: o.*f.vec3 += Eigen::Vector3d(0.125, -0.25, 0.375); break;
    case OptionKind::kMat3:
      o.*f.mat3 = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix() * (o.*f.mat3);
      break;
  }
}

// Sets f just outside its registered range; false if every value is valid.
bool setOutside(const OptionField& f, EstimatorOptions& o) {
  switch (f.kind) {
    case OptionKind::kReal: {
      double& x = f.realRef(o);
      switch (f.rule) {
        case OptionRule::kPositive: x = 0.0; return true;
        case OptionRule::kNonNegative: x = -1e-9; return true;
        case OptionRule::kFinite: x = kNan; return true;
        case OptionRule::kPositiveOrInf: x = 0.0; return true;
        case OptionRule::kAtLeastOne: x = 0.999; return true;
        case OptionRule::kWithinOne: x = 1.001; return true;
        case OptionRule::kDuration: x = kOptionMaxDurationS * 1.001; return true;
        default: return false;
      }
    }
    case OptionKind::kInt: o.*f.integer = f.min_int - 1; return true;
    case OptionKind::kBool: return false;
    case OptionKind::kLoss: o.*f.loss = static_cast<RobustLoss>(7); return true;
    case OptionKind::kVec3: o.*f.vec3 = Eigen::Vector3d(0.0, 0.0, kOptionMaxLeverArmM * 1.001); return true;
    case OptionKind::kMat3: o.*f.mat3 = Eigen::Vector3d(1, 1, -1).asDiagonal(); return true;
  }
  return false;
}

// Sets f to an edge of its range that is still valid; false if none.
bool setEdge(const OptionField& f, EstimatorOptions& o) {
  switch (f.kind) {
    case OptionKind::kReal: {
      double& x = f.realRef(o);
      switch (f.rule) {
        case OptionRule::kNonNegative: x = 0.0; return true;
        case OptionRule::kPositiveOrInf: x = kInf; return true;
        case OptionRule::kAtLeastOne: x = 1.0; return true;
        case OptionRule::kWithinOne: x = -1.0; return true;
        case OptionRule::kDuration: x = kOptionMaxDurationS; return true;
        default: return false;
      }
    }
    case OptionKind::kInt: o.*f.integer = f.min_int; return true;
    case OptionKind::kVec3: o.*f.vec3 = Eigen::Vector3d(0.0, kOptionMaxLeverArmM, 0.0); return true;
    default: return false;
  }
}

TEST(OptionsRegistry, RowsAreWellFormed) {
  std::set<std::string> keys;
  for (const OptionField& f : estimatorOptionFields()) {
    EXPECT_TRUE(keys.insert(f.key).second) << "duplicate key " << f.key;
    EXPECT_NE(std::string(f.description), "") << f.key;
    EXPECT_EQ(findOptionField(f.key), &f) << f.key;
    const bool real_rule = f.rule <= OptionRule::kDuration;
    EXPECT_EQ(f.kind == OptionKind::kReal, real_rule) << f.key;
    if (f.kind == OptionKind::kReal || f.kind == OptionKind::kInt) {
      EXPECT_NE(std::string(f.unit), "") << f.key;
    }
  }
  EXPECT_EQ(findOptionField("no_such_field"), nullptr);
}

TEST(OptionsRegistry, EveryFieldRoundTripsThroughJson) {
  const EstimatorOptions defaults;
  for (const OptionField& f : estimatorOptionFields()) {
    EstimatorOptions o;
    setOther(f, o);
    ASSERT_TRUE(o.validate().ok()) << f.key << ": " << o.validate().message();
    ASSERT_NE(printedLine(o, f), printedLine(defaults, f)) << f.key << ": the test value is the default";
    const Result<EstimatorOptions> back = io::parseEstimatorOptions(io::estimatorOptionsToJson(o));
    ASSERT_TRUE(back.ok()) << f.key << ": " << back.status().toString();
    EXPECT_EQ(back->toString(), o.toString()) << f.key;
  }
}

TEST(OptionsRegistry, ValueOutsideEachRangeIsRefusedNamingFieldAndUnit) {
  int checked = 0;
  for (const OptionField& f : estimatorOptionFields()) {
    EstimatorOptions o;
    if (!setOutside(f, o)) continue;
    ++checked;
    const Status st = o.validate();
    ASSERT_EQ(st.code(), StatusCode::kInvalidArgument) << f.key;
    EXPECT_NE(st.message().find(std::string(f.key) + " "), std::string::npos) << f.key << ": " << st.message();
    if (f.unit[0] != '\0') {
      EXPECT_NE(st.message().find(std::string("[") + f.unit + "]"), std::string::npos) << f.key << ": " << st.message();
    }
    // Through JSON too (written as today's writer writes it, then read back).
    const Result<EstimatorOptions> parsed = io::parseEstimatorOptions(io::estimatorOptionsToJson(o));
    EXPECT_EQ(parsed.status().code(), StatusCode::kInvalidArgument) << f.key;
    EXPECT_NE(parsed.status().message().find(f.key), std::string::npos) << f.key << ": " << parsed.status().message();
  }
  EXPECT_GT(checked, 50);
}

TEST(OptionsRegistry, EdgeOfEachRangeIsAccepted) {
  for (const OptionField& f : estimatorOptionFields()) {
    EstimatorOptions o;
    if (!setEdge(f, o)) continue;
    // A cross-field rule may still object (it names the field differently);
    // the field's own range must not.
    EXPECT_EQ(o.validate().message().find(std::string(f.key) + " must"), std::string::npos)
        << f.key << ": " << o.validate().message();
  }
}

TEST(OptionsRegistry, UnknownKeysAreRefused) {
  for (const OptionField& f : estimatorOptionFields()) {
    const std::string key = f.key;
    const std::size_t dot = key.find('.');
    const std::string text = dot == std::string::npos
                                 ? "{\"" + key + "x\": 1}"
                                 : "{\"" + key.substr(0, dot) + "\": {\"" + key.substr(dot + 1) + "x\": 1}}";
    const Result<EstimatorOptions> r = io::parseEstimatorOptions(text);
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument) << text;
    EXPECT_NE(r.status().message().find("unknown config key '" + key + "x'"), std::string::npos)
        << text << " -> " << r.status().message();
  }
}

TEST(OptionsRegistry, ConsensusSpanMustFitItsWindow) {
  EstimatorOptions o;
  o.gnss_consensus_window_s = 10.0;
  o.gnss_consensus_min_span_s = 12.0;
  const Status st = o.validate();
  ASSERT_EQ(st.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(st.message().find("gnss_consensus_min_span_s (12 s)"), std::string::npos) << st.message();
  EXPECT_NE(st.message().find("gnss_consensus_window_s (10 s)"), std::string::npos) << st.message();
  EXPECT_EQ(
      io::parseEstimatorOptions(R"({"gnss_consensus_window_s": 10, "gnss_consensus_min_span_s": 12})").status().code(),
      StatusCode::kInvalidArgument);
  o.gnss_consensus_min_span_s = 10.0;  // equal: a span the window can hold
  EXPECT_TRUE(o.validate().ok()) << o.validate().message();
  o.gnss_consensus_min_span_s = 12.0;
  o.gnss_consensus_window_s = 0.0;  // consensus off: the span is not used
  EXPECT_TRUE(o.validate().ok()) << o.validate().message();
  o.gnss_consensus_window_s = 10.0;
  o.lag_s = kInf;  // batch: no consensus (estimator_impl.h), the span is not used
  EXPECT_TRUE(o.validate().ok()) << o.validate().message();
}

// The keys are those of config/estimator.json, in the file's order.
TEST(OptionsRegistry, KeysAreTheShippedConfigsInOrder) {
  const std::string path = test::sourceDir() + "/config/estimator.json";
  std::ifstream in(path);
  if (!in.good()) GTEST_SKIP() << path << " not found (set RTFGO_SOURCE_DIR)";
  const nlohmann::ordered_json file = nlohmann::ordered_json::parse(in, nullptr, false);
  ASSERT_TRUE(file.is_object());
  std::vector<std::string> file_keys;
  for (auto it = file.begin(); it != file.end(); ++it) {
    if (!it.value().is_object()) {
      file_keys.push_back(it.key());
      continue;
    }
    for (auto jt = it.value().begin(); jt != it.value().end(); ++jt) file_keys.push_back(it.key() + "." + jt.key());
  }
  std::vector<std::string> registry_keys;
  for (const OptionField& f : estimatorOptionFields()) registry_keys.push_back(f.key);
  EXPECT_EQ(file_keys, registry_keys);
}

// config/README.md documents every field: its key table ("## Every key") has
// one row per registry key, in registry order, and no row for a key the
// registry does not know.
TEST(OptionsRegistry, ConfigReadmeDocumentsEveryField) {
  const std::string path = test::sourceDir() + "/config/README.md";
  std::ifstream in(path);
  if (!in.good()) GTEST_SKIP() << path << " not found (set RTFGO_SOURCE_DIR)";
  std::vector<std::string> documented;
  std::string line;
  // Only the key table, under "## Every key": the sections before it (IMU
  // grade presets, datasheet units) have tables of their own.
  bool in_key_section = false;
  bool saw_key_section = false;
  while (std::getline(in, line)) {
    if (line.rfind("## ", 0) == 0) {
      in_key_section = line == "## Every key";
      saw_key_section = saw_key_section || in_key_section;
      continue;
    }
    if (!in_key_section) continue;
    // A field row: "| `key` | default | unit | valid | meaning |".
    if (line.rfind("| `", 0) != 0) continue;
    const std::size_t end = line.find('`', 3);
    if (end != std::string::npos) documented.push_back(line.substr(3, end - 3));
  }
  ASSERT_TRUE(saw_key_section) << path << " has no \"## Every key\" heading";
  std::vector<std::string> registry_keys;
  for (const OptionField& f : estimatorOptionFields()) registry_keys.push_back(f.key);
  for (const std::string& key : registry_keys) {
    EXPECT_NE(std::find(documented.begin(), documented.end(), key), documented.end())
        << key << " has no row in config/README.md";
  }
  for (const std::string& key : documented) {
    EXPECT_NE(findOptionField(key), nullptr) << "config/README.md documents '" << key << "', which is no field";
  }
  EXPECT_EQ(documented, registry_keys) << "config/README.md's rows are not in registry (header) order";
}

// The JSON written for the defaults, byte for byte as before the registry
// (clients and tools diff it; tests/data/options_written_defaults.json).
TEST(OptionsRegistry, WrittenJsonIsUnchanged) {
  const std::string path = test::sourceDir() + "/tests/data/options_written_defaults.json";
  std::ifstream in(path);
  if (!in.good()) GTEST_SKIP() << path << " not found (set RTFGO_SOURCE_DIR)";
  const std::string expected((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(io::estimatorOptionsToJson(EstimatorOptions{}), expected);
}

}  // namespace
}  // namespace rtfgo

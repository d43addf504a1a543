// The tools' JSON metrics (tools/common/metrics_json.h): A(theta) in ascending
// numeric theta, fractional thresholds kept.
#include <gtest/gtest.h>

#include "tools/common/metrics_json.h"

namespace rtfgo::tools {
namespace {

TEST(MetricsJson, AvailabilityAtThetaInNumericOrder) {
  eval::SegmentMetrics m;
  m.segment = "all";
  m.thresholds_m = {1, 2, 5, 10, 15, 20, 30, 50, 0.5};
  m.availability_at_pct = {10, 20, 50, 80, 85, 90, 95, 99, 5};
  const nlohmann::json j = metricsJson({m});
  const nlohmann::json& a = j[0]["A_pct"];
  ASSERT_EQ(a.size(), 9u);
  const double want_theta[] = {0.5, 1, 2, 5, 10, 15, 20, 30, 50};
  const double want_pct[] = {5, 10, 20, 50, 80, 85, 90, 95, 99};
  for (std::size_t k = 0; k < 9; ++k) {
    EXPECT_EQ(a[k]["theta_m"].get<double>(), want_theta[k]) << a.dump();
    EXPECT_EQ(a[k]["pct"].get<double>(), want_pct[k]) << a.dump();
  }
  // The serialized text keeps that order (an array, not an object's sorted keys).
  const std::string text = a.dump();
  EXPECT_LT(text.find("\"theta_m\":2.0"), text.find("\"theta_m\":10.0")) << text;
}

}  // namespace
}  // namespace rtfgo::tools

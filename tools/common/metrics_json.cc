#include "tools/common/metrics_json.h"

#include <algorithm>
#include <cmath>

namespace rtfgo::tools {

nlohmann::json metricsJson(const std::vector<eval::SegmentMetrics>& metrics) {
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  nlohmann::json segments = nlohmann::json::array();
  for (const eval::SegmentMetrics& m : metrics) {
    nlohmann::json s;
    s["segment"] = m.segment;
    s["truth_epochs"] = m.truth_epochs;
    s["availability_pct"] = m.availability_pct;
    s["rmse_3d_m"] = num(m.rmse_3d_m);
    s["rmse_h_m"] = num(m.rmse_h_m);
    s["rmse_v_m"] = num(m.rmse_v_m);
    s["median_3d_m"] = num(m.median_3d_m);
    s["p95_3d_m"] = num(m.p95_3d_m);
    s["max_3d_m"] = num(m.max_3d_m);
    // A(theta) as [{"theta_m", "pct"}] in ascending theta: JSON object keys would
    // sort as strings ("1", "10", "15", "2") and drop a fractional theta.
    nlohmann::json at = nlohmann::json::array();
    for (std::size_t k = 0; k < m.thresholds_m.size() && k < m.availability_at_pct.size(); ++k) {
      at.push_back({{"theta_m", m.thresholds_m[k]}, {"pct", m.availability_at_pct[k]}});
    }
    std::sort(at.begin(), at.end(), [](const nlohmann::json& a, const nlohmann::json& b) {
      return a["theta_m"].get<double>() < b["theta_m"].get<double>();
    });
    s["A_pct"] = at;
    s["integrity_epochs"] = m.integrity_epochs;
    s["misleading_pct"] = num(m.misleading_pct);
    s["hazardous_pct"] = num(m.hazardous_pct);
    s["median_error_to_sd"] = num(m.median_error_to_sd);
    segments.push_back(s);
  }
  return segments;
}

}  // namespace rtfgo::tools

// JSON form of the per-segment accuracy metrics, shared by the command-line tools
// (rtfgo-replay --json, rtfgo-stream --json). Non-finite figures become null.
#pragma once

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "eval/types.h"

namespace rtfgo::tools {

inline nlohmann::json metricsJson(const std::vector<eval::SegmentMetrics>& metrics) {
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
    nlohmann::json at;
    for (std::size_t k = 0; k < m.thresholds_m.size(); ++k) {
      at[std::to_string(static_cast<int>(m.thresholds_m[k]))] = m.availability_at_pct[k];
    }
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

// JSON form of the per-segment accuracy metrics, shared by the command-line tools
// (rtfgo-replay --json, rtfgo-stream --json). Non-finite figures become null;
// A_pct lists A(theta) as {"theta_m", "pct"} objects in ascending theta.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "eval/types.h"

namespace rtfgo::tools {

// One object per segment: the figures of eval::SegmentMetrics by name.
nlohmann::json metricsJson(const std::vector<eval::SegmentMetrics>& metrics);

}  // namespace rtfgo::tools

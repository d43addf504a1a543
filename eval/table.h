// Markdown rendering of segment metrics in the BASELINES.md layout
// (shared/data/BASELINES.md): RMSE / median / p95 / max with 2 decimals,
// percentages with 1, '-' for no value, A(theta) as "a / b / ...".
#pragma once

#include <string>
#include <vector>

#include "eval/types.h"

namespace rtfgo::eval {

// The header cells after the leading columns, e.g.
// "truth epochs | avail % | 3D RMSE m | ... | A(1/2/5/10/15/20/30/50 m) %" (each header names its unit).
std::string formatMetricsHeaderCells(const std::vector<double>& thresholds_m);

// The value cells of one segment after the leading columns, e.g.
// "549 | 42.6 | 14.74 | 13.00 | 6.95 | 5.94 | 20.81 | 76.87 | 0.0 / 0.5 / ...";
// callers prepend their own columns (dataset, estimate, segment).
std::string formatMetricsCells(const SegmentMetrics& m);

// "## <title>" (if not empty), a blank line, then a table
// "| segment | truth epochs | ... |" with one row per segment. The A(theta)
// header uses the first segment's thresholds.
std::string formatMetricsTable(const std::vector<SegmentMetrics>& metrics, const std::string& title);

// The integrity of the claimed covariance per segment (misleading / hazardous
// rates, median error-to-sigma ratio; SegmentMetrics), "" when no segment has
// epochs with a stated sigma.
std::string formatIntegrityTable(const std::vector<SegmentMetrics>& metrics);

}  // namespace rtfgo::eval

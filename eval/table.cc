#include "eval/table.h"

#include <cmath>
#include <cstdio>

namespace rtfgo::eval {
namespace {

std::string fixed(double v, int decimals) {
  if (!std::isfinite(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

std::string shortNumber(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

}  // namespace

std::string formatMetricsHeaderCells(const std::vector<double>& thresholds_m) {
  std::string a;
  for (std::size_t k = 0; k < thresholds_m.size(); ++k) {
    if (k > 0) a += "/";
    a += shortNumber(thresholds_m[k]);
  }
  return "truth epochs | avail % | 3D RMSE m | H RMSE m | V RMSE m | median 3D m | p95 3D m | max 3D m | A(" + a +
         " m) %";
}

std::string formatMetricsCells(const SegmentMetrics& m) {
  std::string s = std::to_string(m.truth_epochs) + " | " + fixed(m.availability_pct, 1);
  for (const double v : {m.rmse_3d_m, m.rmse_h_m, m.rmse_v_m, m.median_3d_m, m.p95_3d_m, m.max_3d_m}) {
    s += " | " + fixed(v, 2);
  }
  s += " | ";
  for (std::size_t k = 0; k < m.availability_at_pct.size(); ++k) {
    if (k > 0) s += " / ";
    s += fixed(m.availability_at_pct[k], 1);
  }
  return s;
}

std::string formatMetricsTable(const std::vector<SegmentMetrics>& metrics, const std::string& title) {
  std::string out;
  if (!title.empty()) out += "## " + title + "\n\n";
  const std::vector<double> thresholds = metrics.empty() ? std::vector<double>{} : metrics.front().thresholds_m;
  out += "| segment | " + formatMetricsHeaderCells(thresholds) + " |\n";
  out += "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const SegmentMetrics& m : metrics) {
    out += "| " + m.segment + " | " + formatMetricsCells(m) + " |\n";
  }
  return out;
}

std::string formatIntegrityTable(const std::vector<SegmentMetrics>& metrics) {
  bool any = false;
  for (const SegmentMetrics& m : metrics) any = any || m.integrity_epochs > 0;
  if (!any) return "";
  std::string out =
      "| segment | epochs with sd | misleading % (NEES > 11.34) | hazardous % (3D > 10 m, sd < 3.33 m) | "
      "median 3D error / 3D sd |\n|---|---|---|---|---|\n";
  for (const SegmentMetrics& m : metrics) {
    out += "| " + m.segment + " | " + std::to_string(m.integrity_epochs) + " | " + fixed(m.misleading_pct, 1) + " | " +
           fixed(m.hazardous_pct, 1) + " | " + fixed(m.median_error_to_sd, 2) + " |\n";
  }
  return out;
}

}  // namespace rtfgo::eval

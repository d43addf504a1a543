#include "eval/metrics.h"

#include <algorithm>
#include <cmath>

#include "eval/trajectory.h"

namespace rtfgo::eval {
namespace {

constexpr double kMisleadingNees = 11.34;  // chi2(3 dof) at 0.99
constexpr double kHazardError_m = 10.0;     // an error this large under a sigma a third of it

}  // namespace

double percentileLinear(std::vector<double> values, double pct) {
  if (values.empty()) return NAN;
  std::sort(values.begin(), values.end());
  const double q = std::clamp(pct, 0.0, 100.0) / 100.0;
  // numpy.percentile(method="linear"): virtual index q (n - 1), interpolate
  // between its floor and ceil order statistics.
  const double pos = q * static_cast<double>(values.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  const double frac = pos - static_cast<double>(lo);
  return values[lo] + frac * (values[hi] - values[lo]);
}

bool inSegment(TimeNs t_ns, const SegmentSpec& segment, TimeNs tol_ns) {
  if (segment.windows.empty()) return true;
  for (const Window& w : segment.windows) {
    if (t_ns >= w.start_ns - tol_ns && t_ns <= w.end_ns + tol_ns) return true;
  }
  return false;
}

SegmentMetrics summarize(const std::string& segment, const std::vector<EpochError>& epochs,
                         const std::vector<double>& thresholds_m) {
  SegmentMetrics m;
  m.segment = segment;
  m.thresholds_m = thresholds_m;
  m.availability_at_pct.assign(thresholds_m.size(), 0.0);
  m.truth_epochs = static_cast<int>(epochs.size());

  std::vector<double> err_3d;
  double sum_3d2 = 0.0, sum_h2 = 0.0, sum_v2 = 0.0;
  std::vector<int> within(thresholds_m.size(), 0);
  std::vector<double> error_to_sd;
  int misleading = 0, hazardous = 0;
  for (const EpochError& e : epochs) {
    if (!e.solved) continue;
    if (e.sd_enu_m.allFinite() && (e.sd_enu_m.array() > 0.0).all()) {
      const double nees = e.err_enu_m.cwiseQuotient(e.sd_enu_m).squaredNorm();
      const double sd_3d = e.sd_enu_m.norm();
      if (nees > kMisleadingNees) ++misleading;
      if (e.err_enu_m.norm() > kHazardError_m && sd_3d < kHazardError_m / 3.0) ++hazardous;
      error_to_sd.push_back(e.err_enu_m.norm() / sd_3d);
    }
    const double h2 = e.err_enu_m.head<2>().squaredNorm();
    const double v2 = e.err_enu_m.z() * e.err_enu_m.z();
    const double e3 = std::sqrt(h2 + v2);
    err_3d.push_back(e3);
    sum_3d2 += h2 + v2;
    sum_h2 += h2;
    sum_v2 += v2;
    for (std::size_t k = 0; k < thresholds_m.size(); ++k) {
      if (e3 <= thresholds_m[k]) ++within[k];
    }
  }
  m.solved_epochs = static_cast<int>(err_3d.size());
  if (m.truth_epochs > 0) {
    const double n_all = static_cast<double>(m.truth_epochs);
    m.availability_pct = 100.0 * m.solved_epochs / n_all;
    for (std::size_t k = 0; k < thresholds_m.size(); ++k) {
      m.availability_at_pct[k] = 100.0 * within[k] / n_all;
    }
  }
  m.integrity_epochs = static_cast<int>(error_to_sd.size());
  if (!error_to_sd.empty()) {
    const double n = static_cast<double>(error_to_sd.size());
    m.misleading_pct = 100.0 * misleading / n;
    m.hazardous_pct = 100.0 * hazardous / n;
    m.median_error_to_sd = percentileLinear(error_to_sd, 50.0);
  }
  if (!err_3d.empty()) {
    const double n = static_cast<double>(err_3d.size());
    m.rmse_3d_m = std::sqrt(sum_3d2 / n);
    m.rmse_h_m = std::sqrt(sum_h2 / n);
    m.rmse_v_m = std::sqrt(sum_v2 / n);
    m.median_3d_m = percentileLinear(err_3d, 50.0);
    m.p95_3d_m = percentileLinear(err_3d, 95.0);
    m.max_3d_m = *std::max_element(err_3d.begin(), err_3d.end());
  }
  return m;
}

std::vector<SegmentMetrics> evaluate(const std::vector<TruthPoint>& truth,
                                     const std::vector<EstimatePoint>& est,
                                     const std::vector<SegmentSpec>& segments,
                                     const MetricsOptions& options) {
  const std::vector<EpochError> all = epochErrors(truth, est, options);
  const std::vector<SegmentSpec> specs = segments.empty() ? std::vector<SegmentSpec>{{"whole", {}}} : segments;
  const TimeNs tol_ns = secondsToNs(std::max(0.0, options.window_tol_s));
  std::vector<SegmentMetrics> out;
  out.reserve(specs.size());
  for (const SegmentSpec& seg : specs) {
    std::vector<EpochError> kept;
    for (const EpochError& e : all) {
      if (inSegment(e.t_ns, seg, tol_ns)) kept.push_back(e);
    }
    out.push_back(summarize(seg.name, kept, options.thresholds_m));
  }
  return out;
}

}  // namespace rtfgo::eval

#include "eval/trajectory.h"

#include <algorithm>
#include <cassert>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <system_error>

#include "estimator/geodesy.h"

namespace rtfgo::eval {
namespace {

// floor(a / b) for b > 0 (C++ division truncates towards zero).
TimeNs floorDiv(TimeNs a, TimeNs b) {
  const TimeNs q = a / b;
  return (a % b != 0 && a < 0) ? q - 1 : q;
}

TimeNs absDiff(TimeNs a, TimeNs b) { return a > b ? a - b : b - a; }

struct EnuSample {
  TimeNs t_ns;
  Eigen::Vector3d p_enu_m;
  Eigen::Vector3d sd_enu_m;
};

template <class P>
std::vector<P> sortedByTime(const std::vector<P>& in) {
  std::vector<P> out = in;
  std::stable_sort(out.begin(), out.end(), [](const P& a, const P& b) { return a.t_ns < b.t_ns; });
  return out;
}

template <class P>
bool isSorted(const std::vector<P>& v) {
  return std::is_sorted(v.begin(), v.end(), [](const P& a, const P& b) { return a.t_ns < b.t_ns; });
}

}  // namespace

std::vector<std::size_t> selectTruth1Hz(const std::vector<TruthPoint>& truth) {
  std::vector<std::size_t> out;
  TimeNs current_k = 0;
  TimeNs best_d = 0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    // Round half up to the whole second: k = floor((t + 0.5 s) / 1 s).
    const TimeNs k = floorDiv(truth[i].t_ns + kNsPerS / 2, kNsPerS);
    const TimeNs d = absDiff(truth[i].t_ns, k * kNsPerS);
    if (out.empty() || k != current_k) {
      out.push_back(i);
      current_k = k;
      best_d = d;
    } else if (d < best_d) {  // strictly nearer: a tie keeps the earlier row
      out.back() = i;
      best_d = d;
    }
  }
  return out;
}

double toFloatSeconds(TimeNs t_ns) {
  // Print the exact decimal value "[-]sss.nnnnnnnnn" and let from_chars
  // (locale-free, correctly rounded) pick the nearest double.
  const bool negative = t_ns < 0;
  const std::uint64_t mag = negative ? std::uint64_t(0) - static_cast<std::uint64_t>(t_ns)
                                     : static_cast<std::uint64_t>(t_ns);
  const std::uint64_t ns_per_s = static_cast<std::uint64_t>(kNsPerS);
  char buf[48];
  char* p = buf;
  if (negative) *p++ = '-';
  p = std::to_chars(p, buf + sizeof(buf), mag / ns_per_s).ptr;
  *p++ = '.';
  std::uint64_t frac = mag % ns_per_s;
  for (int digit = 8; digit >= 0; --digit) {
    p[digit] = static_cast<char>('0' + frac % 10);
    frac /= 10;
  }
  p += 9;
  double value = 0.0;
  const std::from_chars_result res = std::from_chars(buf, p, value);
  assert(res.ec == std::errc());
  (void)res;
  return value;
}

bool snapsToSample(TimeNs t_est_ns, TimeNs t_truth_ns, const MetricsOptions& options) {
  if (t_est_ns == t_truth_ns) return true;
  if (!(options.snap_tol_s >= 0.0)) return false;
  if (options.snap_in_float_seconds) {
    return std::abs(toFloatSeconds(t_est_ns) - toFloatSeconds(t_truth_ns)) <= options.snap_tol_s;
  }
  return absDiff(t_est_ns, t_truth_ns) <= secondsToNs(options.snap_tol_s);
}

std::vector<EpochError> epochErrors(const std::vector<TruthPoint>& truth_in,
                                    const std::vector<EstimatePoint>& est_in,
                                    const MetricsOptions& options) {
  std::vector<EpochError> out;
  if (truth_in.empty()) return out;
  const std::vector<TruthPoint> truth = isSorted(truth_in) ? truth_in : sortedByTime(truth_in);
  const std::vector<EstimatePoint> est = isSorted(est_in) ? est_in : sortedByTime(est_in);

  // One ENU frame for everything: at the first truth point.
  const LocalFrame frame(truth.front().lat_deg, truth.front().lon_deg, truth.front().h_m);

  std::vector<EnuSample> samples;
  samples.reserve(est.size());
  for (const EstimatePoint& e : est) {
    if (!std::isfinite(e.lat_deg) || !std::isfinite(e.lon_deg) || !std::isfinite(e.h_m)) continue;
    samples.push_back({e.t_ns, frame.toEnu(e.lat_deg, e.lon_deg, e.h_m), e.sd_enu_m});
  }

  std::vector<std::size_t> rows;
  if (options.truth_1hz) {
    rows = selectTruth1Hz(truth);
  } else {
    rows.resize(truth.size());
    for (std::size_t i = 0; i < truth.size(); ++i) rows[i] = i;
  }

  const TimeNs max_gap_ns = secondsToNs(options.max_gap_s);
  out.reserve(rows.size());
  for (const std::size_t r : rows) {
    const TruthPoint& tp = truth[r];
    EpochError ee;
    ee.t_ns = tp.t_ns;
    // First sample at or after the truth epoch; candidates are it and the one before.
    const auto it = std::lower_bound(samples.begin(), samples.end(), tp.t_ns,
                                     [](const EnuSample& s, TimeNs t) { return s.t_ns < t; });
    const std::size_t i = static_cast<std::size_t>(it - samples.begin());
    const bool has_after = i < samples.size();
    const bool has_before = i > 0;
    std::size_t nearest = i;
    if (has_before && (!has_after || absDiff(samples[i - 1].t_ns, tp.t_ns) <= absDiff(samples[i].t_ns, tp.t_ns))) {
      nearest = i - 1;
    }
    Eigen::Vector3d p_est;
    if ((has_before || has_after) && snapsToSample(samples[nearest].t_ns, tp.t_ns, options)) {
      p_est = samples[nearest].p_enu_m;
      ee.sd_enu_m = samples[nearest].sd_enu_m;
      ee.solved = true;
    } else if (has_before && has_after && samples[i].t_ns - samples[i - 1].t_ns <= max_gap_ns) {
      // Linear interpolation in ENU between the bracketing samples.
      const EnuSample& a = samples[i - 1];
      const EnuSample& b = samples[i];
      const double w = static_cast<double>(tp.t_ns - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
      p_est = a.p_enu_m + w * (b.p_enu_m - a.p_enu_m);
      ee.sd_enu_m = a.sd_enu_m + w * (b.sd_enu_m - a.sd_enu_m);
      ee.solved = true;
    }
    if (ee.solved) ee.err_enu_m = p_est - frame.toEnu(tp.lat_deg, tp.lon_deg, tp.h_m);
    out.push_back(ee);
  }
  return out;
}

}  // namespace rtfgo::eval

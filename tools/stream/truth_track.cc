#include "tools/stream/truth_track.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace rtfgo::stream {

TruthTrack::TruthTrack(std::vector<eval::TruthPoint> truth, double max_gap_s)
    : points_(std::move(truth)), max_gap_ns_(secondsToNs(max_gap_s)) {
  std::stable_sort(points_.begin(), points_.end(), [](const auto& a, const auto& b) { return a.t_ns < b.t_ns; });
  if (points_.empty()) return;
  frame_ = LocalFrame(points_.front().lat_deg, points_.front().lon_deg, points_.front().h_m);
  p_enu_m_.reserve(points_.size());
  for (const eval::TruthPoint& p : points_) p_enu_m_.push_back(frame_.toEnu(p.lat_deg, p.lon_deg, p.h_m));
}

std::optional<Eigen::Vector3d> TruthTrack::enuAt(TimeNs t_ns) const {
  if (points_.empty() || t_ns < points_.front().t_ns || t_ns > points_.back().t_ns) return std::nullopt;
  // First point at or after t.
  const auto it = std::lower_bound(points_.begin(), points_.end(), t_ns,
                                   [](const eval::TruthPoint& p, TimeNs t) { return p.t_ns < t; });
  const std::size_t hi = static_cast<std::size_t>(it - points_.begin());
  if (points_[hi].t_ns == t_ns) return p_enu_m_[hi];
  const std::size_t lo = hi - 1;  // hi > 0: t > front
  const TimeNs span = points_[hi].t_ns - points_[lo].t_ns;
  if (span > max_gap_ns_) return std::nullopt;
  const double a = static_cast<double>(t_ns - points_[lo].t_ns) / static_cast<double>(span);
  return ((1.0 - a) * p_enu_m_[lo] + a * p_enu_m_[hi]).eval();
}

double TruthTrack::error3dM(TimeNs t_ns, double lat_deg, double lon_deg, double h_m) const {
  const std::optional<Eigen::Vector3d> truth = enuAt(t_ns);
  if (!truth) return std::numeric_limits<double>::quiet_NaN();
  return (frame_.toEnu(lat_deg, lon_deg, h_m) - *truth).norm();
}

}  // namespace rtfgo::stream

// A truth track for rtfgo-stream's live figures and plots: the truth positions
// in one local ENU frame (origin = first truth point, the evaluator's frame,
// eval/trajectory.h) and the truth linearly interpolated at any time between
// two samples at most max_gap_s apart (no extrapolation).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "estimator/geodesy.h"
#include "eval/types.h"

namespace rtfgo::stream {

class TruthTrack {
 public:
  TruthTrack() = default;
  // `truth` in any order (sorted here); empty = no truth.
  explicit TruthTrack(std::vector<eval::TruthPoint> truth, double max_gap_s = 1.5);

  bool empty() const { return points_.empty(); }
  const std::vector<eval::TruthPoint>& points() const { return points_; }
  // The ENU frame at the first truth point (invalid when empty).
  const LocalFrame& frame() const { return frame_; }
  // Truth position (ENU, m) of every point, in time order.
  const std::vector<Eigen::Vector3d>& enu() const { return p_enu_m_; }

  // Truth at t_ns (ENU, m), nullopt outside the track or across a gap.
  std::optional<Eigen::Vector3d> enuAt(TimeNs t_ns) const;
  // 3D distance (m) of a WGS84 position at t_ns from the truth at t_ns; NaN
  // when there is no truth at that time.
  double error3dM(TimeNs t_ns, double lat_deg, double lon_deg, double h_m) const;

 private:
  std::vector<eval::TruthPoint> points_;
  std::vector<Eigen::Vector3d> p_enu_m_;
  LocalFrame frame_;
  TimeNs max_gap_ns_ = 0;
};

}  // namespace rtfgo::stream

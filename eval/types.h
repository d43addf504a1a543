// Value types of the accuracy evaluator (rtfgo::eval): truth and estimate
// tracks as plain geodetic samples, segments, options and results.
//
// The method is the one of shared/data/BASELINES.md (see eval/trajectory.h for
// the per-epoch matching, eval/metrics.h for the statistics). These structs
// deliberately do not depend on rtfgo::io: callers convert whatever they read.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <string>
#include <vector>

#include "rtfgo/time.h"

namespace rtfgo::eval {

// A reference (truth) position at the truth point, WGS84.
struct TruthPoint {
  TimeNs t_ns = 0;
  double lat_deg = 0.0;
  double lon_deg = 0.0;
  double h_m = 0.0;  // ellipsoidal height, m
};

// An estimated position of the same point, WGS84. Pass valid samples only
// ("no solution" samples are left out), time-sorted.
struct EstimatePoint {
  TimeNs t_ns = 0;
  double lat_deg = 0.0;
  double lon_deg = 0.0;
  double h_m = 0.0;  // ellipsoidal height, m
  // The claimed 1-sigma of the position along east, north, up, m; NaN = not stated
  // (the epoch then takes no part in the integrity figures).
  Eigen::Vector3d sd_enu_m = Eigen::Vector3d::Constant(NAN);
};

// A time window [start_ns, end_ns], both ends inclusive.
struct Window {
  TimeNs start_ns = 0;
  TimeNs end_ns = 0;
};

// A named set of windows; an empty set means the whole truth span.
struct SegmentSpec {
  std::string name;
  std::vector<Window> windows;
};

struct MetricsOptions {
  // Interpolate the estimate only between samples at most this far apart, s
  // (inclusive); otherwise the truth epoch has no solution.
  double max_gap_s = 1.5;
  // Score one truth epoch per whole GPS second (the evaluator's --truth-1hz):
  // for every whole second k, the truth row nearest to k among the rows that
  // round to k (t in [k - 0.5 s, k + 0.5 s)); see selectTruth1Hz().
  bool truth_1hz = true;
  // A(theta) thresholds on the 3D error, m.
  std::vector<double> thresholds_m{1, 2, 5, 10, 15, 20, 30, 50};

  // Beyond the brief, needed to reproduce BASELINES.md exactly:
  // A truth epoch within snap_tol_s of its nearest estimate sample takes that
  // sample as is (no interpolation, no gap test), s. Inclusive.
  double snap_tol_s = 1e-3;
  // Decide the snap test like the reference evaluator did: |t_est - t_truth|
  // computed in float64 GPS seconds (each time rounded to the nearest double
  // first). At ~1.4e9 s a 1 ms difference then becomes 0.99993 ms or
  // 1.00017 ms, i.e. about half of the exactly-1-ms pairs snap. false = exact
  // integer-ns comparison.
  bool snap_in_float_seconds = true;
  // Window ends are widened by this much, s: window bounds come from float
  // seconds in dataset.json, which resolve only ~0.24 us at 1.4e9 s, so a
  // truth row stamped exactly on a bound must not fall out by rounding.
  double window_tol_s = 1e-6;
};

// The scores of one segment (BASELINES.md columns). Statistics over the
// epochs with a solution (NaN when none); percentages over ALL truth epochs.
struct SegmentMetrics {
  std::string segment;
  int truth_epochs = 0;
  int solved_epochs = 0;
  double availability_pct = 0.0;
  double rmse_3d_m = NAN;
  double rmse_h_m = NAN;  // horizontal (east, north)
  double rmse_v_m = NAN;  // vertical (up)
  double median_3d_m = NAN;
  double p95_3d_m = NAN;
  double max_3d_m = NAN;
  std::vector<double> thresholds_m;         // theta, m
  std::vector<double> availability_at_pct;  // A(theta): % of ALL truth epochs solved with 3D error <= theta
  // Integrity of the claimed covariance, over the solved epochs with a stated sigma
  // (integrity_epochs of them; NaN when none). NEES = sum over E/N/U of (error / sd)^2.
  int integrity_epochs = 0;
  double misleading_pct = NAN;      // NEES > chi2(3, 0.99) = 11.34 (a consistent estimate: 1 %)
  double hazardous_pct = NAN;       // 3D error > 10 m while the 3D sd < 10 m / 3
  double median_error_to_sd = NAN;  // median of 3D error / 3D sd (consistent, equal sigmas: 0.89)
};

// The error of one scored truth epoch: estimate - truth in the ENU frame at
// the first truth point, m (zero when not solved).
struct EpochError {
  TimeNs t_ns = 0;
  bool solved = false;
  Eigen::Vector3d err_enu_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d sd_enu_m = Eigen::Vector3d::Constant(NAN);  // claimed sigma at the epoch (NaN: not stated)
};

}  // namespace rtfgo::eval

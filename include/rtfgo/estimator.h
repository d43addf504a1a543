// rtfgo::Estimator - the RTFGO fixed-lag smoother behind one vehicle.
//
// Feed IMU samples and GNSS fixes in time order (a fix is processed once the
// IMU stream has reached its time); read the current (real-time, IMU-propagated)
// estimate, the smoothed estimates (each released after `smoothing_latency`
// further GNSS epochs) and the final states. Bad data is rejected with a Status
// and changes nothing; nothing throws or aborts. Not thread-safe: one owner.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "rtfgo/options.h"
#include "rtfgo/satellite_measurement.h"
#include "rtfgo/status.h"
#include "rtfgo/types.h"

namespace rtfgo {

// What one smoother update did (like ceres::Solver::Summary).
struct UpdateSummary {
  TimeNs t_ns = 0;                    // node time
  std::int64_t state_id = -1;         // id of the node added
  bool from_gnss = false;             // node of a GNSS epoch (else an outage node)
  bool fix_accepted = false;          // the fix passed the gate and was added
  std::string rejection_reason;       // why a fix was not used ("" if accepted)
  double nis = 0.0;                   // normalized innovation squared of the fix, 1
  double gnss_noise_scale = 1.0;      // the receiver-covariance scale the fix was weighted with, 1
  int iterations = 0;                 // solver iterations
  double initial_cost = 0.0, final_cost = 0.0;  // Ceres costs, 1
  std::string termination;            // Ceres termination type
  bool solver_usable = true;
  int window_size = 0;                // nodes in the window after marginalization
  bool robust_window = false;         // re-solved with the Cauchy loss, window held long (options.robust_window_s)
  int refine_iterations = 0;          // ... its solver iterations
  bool refine_applied = false;        // ... it converged (false: the Huber solution was kept)
  std::vector<std::int64_t> marginalized_ids;
  double build_time_s = 0.0;          // adding factors, s
  double solve_time_s = 0.0;          // window solve (and the robust window's test and Cauchy re-solve), s
  double marginalization_time_s = 0.0;// Schur complement + removal, s
  double total_time_s = 0.0;          // whole update, s
  bool reset = false;                 // the session was re-initialized
  std::string reset_reason;
  EstimateStatus status = EstimateStatus::kInitializing;
  int satellites_used = 0;      // tightly coupled: satellites whose pseudorange or range rate was added
  int satellites_excluded = 0;  // ... excluded by the per-satellite χ² screen
};

class Estimator {
 public:
  // Validates the options; returns an error Status instead of an estimator if invalid.
  static Result<std::unique_ptr<Estimator>> create(const EstimatorOptions& options);
  ~Estimator();
  Estimator(const Estimator&) = delete;
  Estimator& operator=(const Estimator&) = delete;

  // One IMU sample. Rejected (nothing changes) if non-finite, not after the previous
  // sample, or implausible. Returns the updates this made possible (fixes waiting for IMU,
  // outage nodes).
  Result<std::vector<UpdateSummary>> addImu(const ImuSample& sample);
  // One GNSS fix. Rejected if non-finite, covariance not positive definite, or not after
  // the previous fix. Processed as soon as the IMU stream reaches its time.
  Result<std::vector<UpdateSummary>> addGnss(const GnssFix& fix);
  // One epoch of satellite measurements (tightly coupled; satellite_measurement.h):
  // each satellite's pseudorange (and range rate) is a factor of the epoch's node.
  // Until the session is initialized, single-epoch positions of these epochs start it
  // as fixes would. Rejected if not after the previous epoch, or if a satellite is
  // non-finite, repeated or has σ <= 0. Processed once the IMU stream reaches its time.
  Result<std::vector<UpdateSummary>> addSatellites(const gnss::SatelliteEpoch& epoch);

  // Current estimate at t_ns (<= newest IMU time + 0.1 s): the latest optimized state
  // IMU-propagated; kNoSolution more than max_propagation_s after the last accepted fix.
  Estimate current(TimeNs t_ns) const;
  // Current estimate at the newest IMU time.
  Estimate current() const;

  // Smoothed estimates released since the last call (each after tau further GNSS epochs,
  // or when it leaves the window).
  std::vector<Estimate> takeSmoothed();
  // Ends the session's stream: every state in the window becomes final and is released
  // as smoothed if not yet; returns nothing new afterwards.
  void finish();
  // Every state that has left the window (or was finalized by finish()), in time order.
  const std::vector<Estimate>& finalStates() const;

  // World-frame origin (valid after the first accepted fix).
  bool hasOrigin() const;
  void origin(double* lat_deg, double* lon_deg, double* h_m) const;
  const EstimatorOptions& options() const;
  // Counters for observability.
  struct Counters {
    std::int64_t imu_accepted = 0, imu_rejected = 0, gnss_accepted = 0, gnss_rejected_input = 0,
                 gnss_gated = 0, nodes = 0, resets = 0;
    // Batch refinements (options.batch_refine_cauchy_scale, lag inf) that ended a window,
    // and their solver iterations; a refinement that failed keeps the Huber solution.
    std::int64_t refinements = 0, refinements_failed = 0, refine_iterations = 0;
    // Fixed-lag updates re-solved in the robust window (options.robust_window_s).
    std::int64_t robust_window_updates = 0;
  };
  Counters counters() const;
  // The antenna lever arm in use, body frame, m: the online estimate with
  // options.estimate_lever_arm, else options.l_b_ant_m.
  Eigen::Vector3d antennaLeverArm() const;
  // The IMU-to-GNSS time offset in use (IMU stamp minus GNSS time of the same
  // instant), s: the online estimate with options.estimate_time_offset, else
  // options.time_offset_s.
  double timeOffset() const;
  // Correction the online mount calibration (options.nhc_mount_calibration) applied to
  // options.R_v_b: rotation vector in the vehicle frame, rad (y = pitch, z = yaw).
  Eigen::Vector3d mountCorrection() const;
  // IMU -> non-holonomic point the NHC uses, body frame, m: options.l_b_nhc_m with its
  // forward offset refined online when options.nhc_point_calibration is on.
  Eigen::Vector3d nhcPoint() const;

 private:
  explicit Estimator(const EstimatorOptions& options);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rtfgo

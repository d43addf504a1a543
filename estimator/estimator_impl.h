// Estimator::Impl, the session state behind the public Estimator (private to
// estimator/). Its member functions live by concept in
//   estimator.cc         the public API and the processing loop
//   estimator_fix.cc     per-fix handling: screening, re-anchor, reset, mount calibration
//   estimator_nodes.cc   nodes (GNSS epoch, outage) and the IMU propagation from the newest one
//   estimator_output.cc  output building (current, smoothed, final estimates)
// with the stateless pieces in gnss_measurement.h and zupt_decision.h.
#pragma once

#include <cmath>

#include <chrono>
#include <deque>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "estimator/fix_consensus.h"
#include "estimator/fix_screen.h"
#include "estimator/geodesy.h"
#include "estimator/gnss_noise_scale.h"
#include "estimator/imu_buffer.h"
#include "estimator/initializer.h"
#include "estimator/mount_calibration.h"
#include "estimator/satellite_noise_scale.h"
#include "estimator/smoother.h"
#include "rtfgo/estimator.h"

namespace rtfgo {

// The consensus re-anchor is the fixed lag's way back to fixes it no longer follows;
// a batch (lag inf) keeps every fix and arbitrates in its whole-trajectory
// refinement, and restarting its window would cut the trajectory in two.
inline ConsensusOptions consensusOptions(const EstimatorOptions& o) {
  return ConsensusOptions{std::isfinite(o.lag_s) ? o.gnss_consensus_window_s : 0.0, o.gnss_consensus_min_fixes,
                          o.gnss_consensus_min_span_s};
}

struct Estimator::Impl {
  explicit Impl(const EstimatorOptions& o)
      : options(o), screen(o), consensus(consensusOptions(o)),
        noise_scale(o), pr_noise_scale(o), rr_noise_scale(o), mount(o.R_v_b, o.nhc_mount_time_constant_s, o.l_b_nhc_m, o.nhc_mount_calibration, o.nhc_point_calibration) {}

  EstimatorOptions options;
  FixScreen screen;  // absolute chi^2 gate + fix-to-fix step test (fix_screen.h)
  FixConsensus consensus;  // recent fixes against the state's trajectory (fix_consensus.h)
  GnssNoiseScale noise_scale;  // online receiver-covariance scale (gnss_noise_scale.h); kept across resets
  SatelliteNoiseScale pr_noise_scale, rr_noise_scale;  // the same for pseudoranges and range rates
  MountCalibration mount;  // online R_v_b refinement for the NHC (mount_calibration.h)
  std::optional<std::pair<TimeNs, Eigen::Vector3d>> last_accepted_z;  // previous accepted fix (antenna, world)
  // The newest accepted fix's covariance as weighted (m²): the receiver error that
  // persists from fix to fix, added to the output covariance (output_consider_gnss_error).
  std::optional<Eigen::Matrix3d> receiver_cov_w_m2;
  // Times of the fixes that disagreed with the state (chi^2 gate on the configured
  // covariance): an estimate at t is degraded when one lies in [t - hold, t]. Kept
  // across resets (the receiver disagreed, whatever the state did next); bounded.
  std::deque<TimeNs> disputed_fix_t_ns;
  static constexpr std::size_t kMaxDisputedFixes = 4096;
  bool degradedAt(TimeNs t_ns) const;
  LocalFrame frame;
  Eigen::Vector3d g_w = Eigen::Vector3d(0, 0, -9.80665);
  ImuBuffer imu;
  std::unique_ptr<Initializer> init;
  std::unique_ptr<FixedLagSmoother> smoother;
  std::deque<GnssFix> pending;
  TimeNs last_fix_t_ns = std::numeric_limits<TimeNs>::min();     // newest fix received
  TimeNs last_accepted_fix_t_ns = std::numeric_limits<TimeNs>::min();
  bool newest_node_fused = false;
  int consecutive_high_nis = 0;
  int fixes_since_start = 0;  // accepted fixes since the last (re)initialization
  std::deque<InitFix> recent_fixes;  // last fixes received (accepted or not), for re-anchoring
  std::shared_ptr<Preintegration> prop;  // newest node -> newest IMU sample
  Counters counters;
  UpdateSummary last_summary;
  double newest_state_cost = 0.0;  // the newest node's own cost after the last update (EstimateLatency::state_cost)
  std::optional<Estimate> finished_at;  // the current estimate when finish() ended the stream
  std::vector<Estimate> smoothed_out;
  std::vector<Estimate> finals;

  // estimator.cc
  void process(std::vector<UpdateSummary>* out);

  // estimator_satellites.cc
  void processSatellites(const gnss::SatelliteEpoch& epoch, std::vector<UpdateSummary>* out);
  std::deque<gnss::SatelliteEpoch> pending_satellites;
  TimeNs last_satellite_t_ns = std::numeric_limits<TimeNs>::min();  // newest satellite epoch received
  int disputed_satellite_epochs = 0;  // consecutive epochs whose satellites mostly failed the screen
  // Output velocity covariance factor of the tightly coupled path: the learnt range-rate
  // noise scale at the newest accepted epoch; 1 after a fix.
  double satellite_vel_cov_scale = 1.0;

  // estimator_fix.cc
  void processFix(const GnssFix& fix, std::vector<UpdateSummary>* out);
  GnssMeasurement applyFix(const GnssFix& fix, std::vector<UpdateSummary>* out);
  void reanchor(const GnssFix& fix, const GnssMeasurement& m, const std::string& why, bool velocity_from_fixes,
                UpdateSummary* summary);
  void reanchorAtConsensus(const GnssFix& fix, const GnssMeasurement& m, const Consensus& c, UpdateSummary* summary);
  // x_pred: the IMU prediction x was made from (the consensus offsets move by x − x_pred).
  void restartWindow(const NavState& x, const NavState& x_pred, Matrix15d P0,
                     const std::optional<GnssMeasurement>& m, const std::string& why,
                     std::chrono::steady_clock::time_point t0, UpdateSummary* summary);
  void reset(const std::string& why, UpdateSummary* summary);
  void calibrateMount(TimeNs t_ns, const Eigen::Vector3d& z_w);

  // estimator_nodes.cc
  void addNode(TimeNs t_ns, const std::optional<GnssMeasurement>& gnss, bool is_gnss_epoch, UpdateSummary* summary,
               std::shared_ptr<Preintegration> pre = nullptr,
               std::shared_ptr<const SatelliteRows> satellites = nullptr);
  void addOutageNodes(TimeNs until_ns, std::vector<UpdateSummary>* out);
  bool silentTooLong(TimeNs t_ns) const;
  Eigen::Vector3d earthRateBody() const;
  double timeOffset() const { return smoother ? smoother->timeOffset() : options.time_offset_s; }
  Eigen::Vector3d antennaAtFix(const NavState& x, const Eigen::Vector3d& w_b) const;
  void resetPropagation();
  std::shared_ptr<Preintegration> preintegrate(TimeNs t1_ns) const;

  // estimator_output.cc
  Estimate toEstimate(const NavState& x, const Matrix15d& P, EstimateStatus status, EstimateKind kind) const;
  void collectOutputs(TimeNs unbridged_after_ns = std::numeric_limits<TimeNs>::min());
  void releaseWindow();
};

}  // namespace rtfgo

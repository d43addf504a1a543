// One vehicle's session: its smoother, the reorder window that merges slightly
// late data in time order, the idempotency cache of acknowledged sequence
// numbers and the stored realtime/smoothed trajectories (bounded).
//
// Not thread-safe by design: a Session is only ever touched by one thread at a
// time - the worker its vehicle is sharded to, or a request thread the pool
// hands it to for a cheap batch (WorkerPool::runInline, under the shard's
// mutex) - so the hot path has no locks.
#pragma once

#include <cstdint>
#include <deque>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "gnss/nav_data.h"
#include "gnss/satellite_epoch_builder.h"
#include "rtfgo/estimator.h"
#include "server/service_types.h"
#include "server/trajectory_budget.h"

namespace rtfgo::server {

struct SessionSettings {
  double late_tolerance_s = 0.1;          // reorder window, s
  double idle_timeout_s = 300.0;          // s
  std::size_t max_trajectory_points = 36000;
  std::size_t idempotency_window = 256;
  std::uint64_t max_seq_jump = 256;       // largest seq step past the highest seq (409 beyond)
  double max_time_jump_s = 600.0;         // largest step of a sample past the newest before it, s (422 beyond)
  std::shared_ptr<TrajectoryBudget> budget;  // server-wide cap on stored estimates (none: per-session cap only)
};

class Session {
 public:
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;
  static Outcome<std::unique_ptr<Session>> create(const std::string& vehicle_id, const EstimatorOptions& options,
                                                  const SessionSettings& settings, std::int64_t now_utc_ns);

  // Applies a validated batch (service_ingest.cc validates shape and values). Retries
  // (same seq, same digest) return the stored ack marked duplicate; a reused seq
  // with other content, one idempotency_window or more behind the highest seq
  // seen, or more than max_seq_jump past it, is a 409; a sample more than
  // max_time_jump_s after the newest sample before it is a 422 - each refused before
  // anything is applied. Gaps and lower unseen seqs (late batches) are applied.
  // start_mono_ns: when the worker began; updates gets each smoother update's
  // (solve time, total time), s.
  Outcome<IngestAck> ingest(const IngestBatch& batch, std::int64_t start_mono_ns,
                            std::vector<std::pair<double, double>>* updates);
  // True if ingest(batch) would apply it (not a retry, not refused, not
  // finished): the batches the service stores before applying them.
  bool wouldApply(const IngestBatch& batch) const;
  // Current estimate at the newest processed IMU time, or at t_ns (<= that + 0.1 s).
  Outcome<EstimateOut> estimate(std::optional<TimeNs> t_ns) const;
  // Stored estimates with from_ns <= t <= to_ns, time order.
  std::vector<EstimateOut> trajectory(TrajectoryKind kind, TimeNs from_ns, TimeNs to_ns) const;
  // Flushes the reorder window into the smoother and finishes it (delete / idle / end of stream).
  void finish(std::int64_t now_utc_ns);

  SessionInfo info() const;
  const std::string& vehicleId() const { return vehicle_id_; }
  const SessionSettings& settings() const { return settings_; }
  const EstimatorOptions& options() const { return est_->options(); }
  bool finished() const { return finished_; }
  // Fixes held in the reorder window (released by later IMU: a smoother update).
  std::size_t heldFixes() const { return pending_gnss_.size() + pending_obs_.size(); }
  static constexpr std::size_t kMaxEphemerides = 4096;  // per session: older records are dropped beyond

 private:
  struct Pending {
    TimeNs t_ns;
    std::uint64_t seq;
    std::size_t index;
  };
  Session(std::string vehicle_id, std::unique_ptr<Estimator> estimator, const SessionSettings& settings,
          std::int64_t now_utc_ns);
  // Moves data up to the merge horizon (everything if flush_all) into the smoother.
  void release(bool flush_all, std::vector<Rejection>* rejected, std::vector<std::pair<double, double>>* updates);
  void record(const ServiceTimes& times, IngestAck* ack);
  void remember(const IngestAck& ack, std::uint64_t digest);
  std::optional<ServiceError> checkSeqAndTimes(const IngestBatch& batch) const;

  std::string vehicle_id_;
  std::unique_ptr<Estimator> est_;
  SessionSettings settings_;
  std::int64_t created_utc_ns_ = 0, last_activity_utc_ns_ = 0;
  bool finished_ = false;

  // Reorder window (sorted by time; samples kept beside their origin).
  std::map<TimeNs, std::pair<ImuSample, Pending>> pending_imu_;
  std::map<TimeNs, std::pair<GnssFix, Pending>> pending_gnss_;
  std::map<TimeNs, std::pair<gnss::ObservationEpoch, Pending>> pending_obs_;  // raw epochs (tightly coupled)
  TimeNs released_obs_ns_ = std::numeric_limits<TimeNs>::min();
  TimeNs newest_obs_ns_ = std::numeric_limits<TimeNs>::min();
  // Broadcast navigation received so far (bounded, addNavigation()) and the builder of
  // each raw epoch's satellites at the current estimate (satellite_epoch_builder.h).
  void addNavigation(const gnss::NavData& nav);
  gnss::NavData nav_;
  std::unique_ptr<gnss::SatelliteEpochBuilder> epoch_builder_;
  TimeNs released_imu_ns_ = std::numeric_limits<TimeNs>::min();
  TimeNs released_gnss_ns_ = std::numeric_limits<TimeNs>::min();
  TimeNs newest_imu_ns_ = std::numeric_limits<TimeNs>::min();
  TimeNs newest_gnss_ns_ = std::numeric_limits<TimeNs>::min();

  // Idempotency: seq -> (digest, ack) for seqs within idempotency_window of last_seq_ (the highest).
  std::map<std::uint64_t, std::pair<std::uint64_t, IngestAck>> acks_;
  std::uint64_t last_seq_ = 0;

  std::deque<EstimateOut> realtime_, smoothed_;
  std::uint64_t batches_ = 0, imu_accepted_ = 0, gnss_accepted_ = 0, rejected_ = 0;
  std::uint64_t trajectory_dropped_ = 0;
};

}  // namespace rtfgo::server

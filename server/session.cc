#include "server/session.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <sstream>

#include "gnss/geodetic.h"
#include "server/clock.h"

namespace rtfgo::server {

Outcome<std::unique_ptr<Session>> Session::create(const std::string& vehicle_id, const EstimatorOptions& options,
                                                  const SessionSettings& settings, std::int64_t now_utc_ns) {
  Result<std::unique_ptr<Estimator>> est = Estimator::create(options);
  if (!est.ok()) return makeError(ErrorKind::kInvalidValue, est.status().message(), "options");
  return std::unique_ptr<Session>(new Session(vehicle_id, std::move(est.value()), settings, now_utc_ns));
}

Session::Session(std::string vehicle_id, std::unique_ptr<Estimator> estimator, const SessionSettings& settings,
                 std::int64_t now_utc_ns)
    : vehicle_id_(std::move(vehicle_id)),
      est_(std::move(estimator)),
      settings_(settings),
      created_utc_ns_(now_utc_ns),
      last_activity_utc_ns_(now_utc_ns),
      epoch_builder_(std::make_unique<gnss::SatelliteEpochBuilder>(nav_, gnss::SppOptions{})) {
  if (settings_.budget) settings_.budget->sessionOpened();
}

Session::~Session() {
  if (!settings_.budget) return;
  settings_.budget->removed(realtime_.size() + smoothed_.size());
  settings_.budget->sessionClosed();
}

namespace {
std::string lateReason(TimeNs t_ns, TimeNs horizon_ns, double tol_s) {
  std::ostringstream ss;
  ss << "late: " << nsToSeconds(horizon_ns - t_ns) << " s older than data already processed (late_tolerance_s "
     << tol_s << ")";
  return ss.str();
}
}  // namespace

std::optional<ServiceError> Session::checkSeqAndTimes(const IngestBatch& batch) const {
  const std::uint64_t window = settings_.idempotency_window;
  // A lower, unseen seq is a late batch (merged if its data is within the
  // tolerance); one older than the idempotency window cannot be checked: 409.
  // (Differences only, never sums: seqs go up to 2^64-1.)
  if (last_seq_ >= window && batch.seq <= last_seq_ - window) {
    return makeError(ErrorKind::kConflict,
                     "sequence number " + std::to_string(batch.seq) + " is older than the idempotency window (" +
                         std::to_string(window) + " behind " + std::to_string(last_seq_) + ")",
                     "seq");
  }
  // A seq far ahead is refused, not applied: applied, it would make every
  // normal seq after it "older than the idempotency window" for good.
  if (batch.seq > last_seq_ && batch.seq - last_seq_ > settings_.max_seq_jump) {
    return makeError(ErrorKind::kConflict,
                     "sequence number " + std::to_string(batch.seq) + " jumps more than max_seq_jump (" +
                         std::to_string(settings_.max_seq_jump) + ") past the highest one (" +
                         std::to_string(last_seq_) + ")",
                     "seq");
  }
  // A sample far ahead of the newest before it (the session's newest, then the
  // batch's own earlier samples; first batch: its earliest sample) would hold
  // the reorder window's horizon there: refused. A long batch of samples
  // close to each other is fine.
  TimeNs start_ns = std::max({newest_imu_ns_, newest_gnss_ns_, newest_obs_ns_});
  if (start_ns == std::numeric_limits<TimeNs>::min()) {
    start_ns = std::numeric_limits<TimeNs>::max();
    if (!batch.imu.empty()) start_ns = std::min(start_ns, batch.imu.front().t_ns);
    if (!batch.gnss.empty()) start_ns = std::min(start_ns, batch.gnss.front().t_ns);
    if (!batch.observations.empty()) start_ns = std::min(start_ns, batch.observations.front().t_ns);
  }
  const TimeNs max_jump_ns = secondsToNs(settings_.max_time_jump_s);
  auto jump = [&](const auto& samples, const char* stream) -> std::optional<ServiceError> {
    TimeNs before_ns = start_ns;
    for (std::size_t i = 0; i < samples.size(); ++i) {
      const TimeNs t_ns = samples[i].t_ns;  // in (0, 4e18] (validated): no overflow below
      if (t_ns > before_ns && t_ns - before_ns > max_jump_ns) {
        std::ostringstream ss;
        ss << "time " << nsToSeconds(t_ns - before_ns) << " s after the newest sample before it (max_time_jump_s "
           << settings_.max_time_jump_s << ")";
        return makeError(ErrorKind::kInvalidValue, ss.str(), std::string(stream) + "[" + std::to_string(i) + "].t_ns");
      }
      before_ns = std::max(before_ns, t_ns);
    }
    return std::nullopt;
  };
  if (std::optional<ServiceError> e = jump(batch.imu, "imu")) return e;
  if (std::optional<ServiceError> e = jump(batch.gnss, "gnss")) return e;
  if (std::optional<ServiceError> e = jump(batch.observations, "observations")) return e;
  return std::nullopt;
}

Outcome<IngestAck> Session::ingest(const IngestBatch& batch, std::int64_t start_mono_ns,
                                   std::vector<std::pair<double, double>>* updates) {
  last_activity_utc_ns_ = utcNowNs();
  // Idempotency: a retried batch is acknowledged, not applied twice.
  if (const auto it = acks_.find(batch.seq); it != acks_.end()) {
    if (it->second.first != batch.digest) {
      return makeError(ErrorKind::kConflict,
                       "sequence number " + std::to_string(batch.seq) + " was used for a different batch", "seq");
    }
    IngestAck dup = it->second.second;
    dup.duplicate = true;
    return dup;
  }
  if (std::optional<ServiceError> e = checkSeqAndTimes(batch)) return *e;
  if (finished_) return makeError(ErrorKind::kConflict, "session has finished (end_of_stream)", "");

  IngestAck ack;
  ack.vehicle_id = vehicle_id_;
  ack.seq = batch.seq;
  const double tol_s = settings_.late_tolerance_s;
  for (std::size_t i = 0; i < batch.imu.size(); ++i) {
    const ImuSample& s = batch.imu[i];
    if (s.t_ns <= released_imu_ns_) {
      ack.rejected.push_back({"imu", i, batch.seq, lateReason(s.t_ns, released_imu_ns_, tol_s)});
    } else if (!pending_imu_.emplace(s.t_ns, std::make_pair(s, Pending{s.t_ns, batch.seq, i})).second) {
      ack.rejected.push_back({"imu", i, batch.seq, "duplicate IMU timestamp"});
    } else {
      ++ack.imu_accepted;
      newest_imu_ns_ = std::max(newest_imu_ns_, s.t_ns);
    }
  }
  for (std::size_t i = 0; i < batch.gnss.size(); ++i) {
    const GnssFix& f = batch.gnss[i];
    if (f.t_ns <= released_gnss_ns_) {
      ack.rejected.push_back({"gnss", i, batch.seq, lateReason(f.t_ns, released_gnss_ns_, tol_s)});
    } else if (!pending_gnss_.emplace(f.t_ns, std::make_pair(f, Pending{f.t_ns, batch.seq, i})).second) {
      ack.rejected.push_back({"gnss", i, batch.seq, "duplicate GNSS timestamp"});
    } else {
      ++ack.gnss_accepted;
      newest_gnss_ns_ = std::max(newest_gnss_ns_, f.t_ns);
    }
  }
  addNavigation(batch.navigation);
  for (std::size_t i = 0; i < batch.observations.size(); ++i) {
    const gnss::ObservationEpoch& o = batch.observations[i];
    if (o.t_ns <= released_obs_ns_) {
      ack.rejected.push_back({"observations", i, batch.seq, lateReason(o.t_ns, released_obs_ns_, tol_s)});
    } else if (!pending_obs_.emplace(o.t_ns, std::make_pair(o, Pending{o.t_ns, batch.seq, i})).second) {
      ack.rejected.push_back({"observations", i, batch.seq, "duplicate observation epoch timestamp"});
    } else {
      ++ack.gnss_accepted;
      newest_obs_ns_ = std::max(newest_obs_ns_, o.t_ns);
    }
  }
  release(batch.end_of_stream, &ack.rejected, updates);
  if (batch.end_of_stream) {
    est_->finish();
    finished_ = true;
  }
  ServiceTimes times;
  times.receive_utc_ns = batch.receive_utc_ns;
  times.queue_s = nsToS(start_mono_ns - batch.receive_mono_ns);
  times.process_s = nsToS(monoNowNs() - start_mono_ns);
  times.produced_utc_ns = utcNowNs();
  record(times, &ack);
  ack.buffered = pending_imu_.size() + pending_gnss_.size() + pending_obs_.size();
  ack.finished = finished_;
  ++batches_;
  imu_accepted_ += ack.imu_accepted;
  gnss_accepted_ += ack.gnss_accepted;
  rejected_ += ack.rejected.size();
  last_seq_ = std::max(last_seq_, batch.seq);
  remember(ack, batch.digest);
  return ack;
}

bool Session::wouldApply(const IngestBatch& batch) const {
  return acks_.find(batch.seq) == acks_.end() && !checkSeqAndTimes(batch) && !finished_;
}

void Session::release(bool flush_all, std::vector<Rejection>* rejected,
                      std::vector<std::pair<double, double>>* updates) {
  // Merge horizon: data older than the newest sample minus the tolerance is final.
  const TimeNs tol_ns = secondsToNs(settings_.late_tolerance_s);
  const TimeNs max_ns = std::numeric_limits<TimeNs>::max();
  const TimeNs imu_horizon = flush_all ? max_ns
                             : newest_imu_ns_ == std::numeric_limits<TimeNs>::min() ? newest_imu_ns_
                                                                                      : newest_imu_ns_ - tol_ns;
  // Fixes are paced by the IMU horizon (each goes in right after the IMU sample
  // reaching its time, as in rtfgo-replay; feeding a fix ahead of the IMU gives a
  // slightly different solve). A bounded backlog (no IMU arriving) is released.
  constexpr std::size_t kMaxHeldFixes = 64;
  TimeNs gnss_horizon = flush_all ? max_ns : imu_horizon;
  if (!flush_all && pending_gnss_.size() > kMaxHeldFixes) {
    gnss_horizon = std::max(gnss_horizon, std::next(pending_gnss_.begin(), static_cast<std::ptrdiff_t>(
                                                                              pending_gnss_.size() - kMaxHeldFixes))
                                              ->first);
  }
  auto note = [&](const Result<std::vector<UpdateSummary>>& r, const char* stream, const Pending& p) {
    if (!r.ok()) {
      rejected->push_back({stream, p.index, p.seq, r.status().message()});
      return;
    }
    for (const UpdateSummary& u : r.value()) {
      if (updates != nullptr) updates->emplace_back(u.solve_time_s, u.total_time_s);
    }
  };
  if (!flush_all && pending_obs_.size() > kMaxHeldFixes) {
    gnss_horizon = std::max(
        gnss_horizon,
        std::next(pending_obs_.begin(), static_cast<std::ptrdiff_t>(pending_obs_.size() - kMaxHeldFixes))->first);
  }
  // A raw epoch's satellites are built at the current estimate (or, without one, at the
  // epoch's single-point solution) just before it goes in.
  auto feedObservation = [&]() {
    auto node = pending_obs_.extract(pending_obs_.begin());
    released_obs_ns_ = node.key();
    const gnss::ObservationEpoch& obs = node.mapped().first;
    const Estimate now = est_->current(obs.t_ns);
    std::optional<Eigen::Vector3d> p_e;
    if (now.status == EstimateStatus::kFused || now.status == EstimateStatus::kPropagating) {
      p_e = gnss::geodeticToEcef({now.lat_deg * M_PI / 180.0, now.lon_deg * M_PI / 180.0, now.h_m});
    }
    note(est_->addSatellites(epoch_builder_->build(obs, p_e)), "observations", node.mapped().second);
  };
  auto feedGnssUpTo = [&](TimeNs t_ns) {
    for (;;) {
      const bool fix = !pending_gnss_.empty() && pending_gnss_.begin()->first <= t_ns &&
                       pending_gnss_.begin()->first <= gnss_horizon;
      const bool obs =
          !pending_obs_.empty() && pending_obs_.begin()->first <= t_ns && pending_obs_.begin()->first <= gnss_horizon;
      if (!fix && !obs) break;
      if (fix && (!obs || pending_gnss_.begin()->first <= pending_obs_.begin()->first)) {
        auto node = pending_gnss_.extract(pending_gnss_.begin());
        released_gnss_ns_ = node.key();
        note(est_->addGnss(node.mapped().first), "gnss", node.mapped().second);
      } else {
        feedObservation();
      }
    }
  };
  // Same interleaving as rtfgo-replay: each IMU sample, then the fixes up to its time.
  while (!pending_imu_.empty() && pending_imu_.begin()->first <= imu_horizon) {
    auto node = pending_imu_.extract(pending_imu_.begin());
    released_imu_ns_ = node.key();
    note(est_->addImu(node.mapped().first), "imu", node.mapped().second);
    feedGnssUpTo(node.key());
  }
  feedGnssUpTo(gnss_horizon);
}

// Navigation records join the session's own, a record of the same satellite and toe
// replacing the one held (a retransmission); beyond kMaxEphemerides the oldest go.
void Session::addNavigation(const gnss::NavData& nav) {
  for (const gnss::KeplerEphemeris& k : nav.ephemerides) {
    auto same = std::find_if(nav_.ephemerides.begin(), nav_.ephemerides.end(),
                             [&](const gnss::KeplerEphemeris& e) { return e.sat == k.sat && e.toe_ns == k.toe_ns; });
    if (same != nav_.ephemerides.end()) {
      *same = k;
    } else {
      nav_.ephemerides.push_back(k);
    }
  }
  if (nav_.ephemerides.size() > kMaxEphemerides) {
    // Keep the records nearest the newest data (a far-future toe is not kept forever).
    const TimeNs now = std::max({newest_obs_ns_, newest_imu_ns_, nav_.ephemerides.back().toc_ns});
    auto age = [now](const gnss::KeplerEphemeris& e) { return e.toe_ns > now ? e.toe_ns - now : now - e.toe_ns; };
    std::sort(nav_.ephemerides.begin(), nav_.ephemerides.end(),
              [&](const gnss::KeplerEphemeris& a, const gnss::KeplerEphemeris& b) { return age(a) < age(b); });
    nav_.ephemerides.resize(kMaxEphemerides);
  }
  if (nav.gps_iono.valid) nav_.gps_iono = nav.gps_iono;
  if (nav.bds_iono.valid) nav_.bds_iono = nav.bds_iono;
}

void Session::record(const ServiceTimes& times, IngestAck* ack) {
  TrajectoryBudget* budget = settings_.budget.get();
  auto drop = [&](std::deque<EstimateOut>* q) {
    q->pop_front();
    ++trajectory_dropped_;
    if (budget) budget->removed(1);
  };
  auto push = [&](std::deque<EstimateOut>* q, EstimateOut e) {
    q->push_back(std::move(e));
    if (budget) budget->added(1);
    while (q->size() > settings_.max_trajectory_points) drop(q);
    // Server-wide budget exceeded: keep this session to its fair share, oldest
    // points of the longer trajectory first.
    if (budget && budget->over()) {
      const std::size_t share = budget->fairShare();
      while (realtime_.size() + smoothed_.size() > share) drop(realtime_.size() >= smoothed_.size() ? &realtime_ : &smoothed_);
    }
  };
  if (released_imu_ns_ != std::numeric_limits<TimeNs>::min()) {
    EstimateOut cur{est_->current(), times};
    if (cur.estimate.status != EstimateStatus::kInitializing &&
        (realtime_.empty() || cur.estimate.t_ns > realtime_.back().estimate.t_ns)) {
      push(&realtime_, cur);
    }
    ack->current = cur;
  }
  for (Estimate& e : est_->takeSmoothed()) {
    EstimateOut out{std::move(e), times};
    push(&smoothed_, out);
    ack->smoothed.push_back(std::move(out));
  }
}

void Session::remember(const IngestAck& ack, std::uint64_t digest) {
  IngestAck stored = ack;
  stored.smoothed.clear();  // estimates are in the trajectory; keep the cache small
  acks_.emplace(ack.seq, std::make_pair(digest, std::move(stored)));
  while (!acks_.empty() && last_seq_ >= settings_.idempotency_window &&
         acks_.begin()->first <= last_seq_ - settings_.idempotency_window) {
    acks_.erase(acks_.begin());
  }
}

Outcome<EstimateOut> Session::estimate(std::optional<TimeNs> t_ns) const {
  if (released_imu_ns_ == std::numeric_limits<TimeNs>::min()) {
    EstimateOut out;
    out.estimate.status = EstimateStatus::kInitializing;
    out.times.produced_utc_ns = utcNowNs();
    return out;
  }
  if (t_ns && *t_ns > released_imu_ns_ + kNsPerS / 10) {
    return makeError(ErrorKind::kInvalidValue, "t is more than 0.1 s after the newest processed IMU sample", "t");
  }
  const std::int64_t start = monoNowNs();
  EstimateOut out{t_ns ? est_->current(*t_ns) : est_->current(), {}};
  out.times.receive_utc_ns = utcNowNs();
  out.times.process_s = nsToS(monoNowNs() - start);
  out.times.produced_utc_ns = utcNowNs();
  return out;
}

std::vector<EstimateOut> Session::trajectory(TrajectoryKind kind, TimeNs from_ns, TimeNs to_ns) const {
  const std::deque<EstimateOut>& q = kind == TrajectoryKind::kRealtime ? realtime_ : smoothed_;
  std::vector<EstimateOut> out;
  for (const EstimateOut& e : q) {
    if (e.estimate.t_ns >= from_ns && e.estimate.t_ns <= to_ns) out.push_back(e);
  }
  return out;
}

void Session::finish(std::int64_t now_utc_ns) {
  if (finished_) return;
  std::vector<Rejection> ignored;
  release(/*flush_all=*/true, &ignored, nullptr);
  est_->finish();
  finished_ = true;
  ServiceTimes times;
  times.produced_utc_ns = now_utc_ns;
  IngestAck sink;
  record(times, &sink);
}

SessionInfo Session::info() const {
  SessionInfo i;
  i.vehicle_id = vehicle_id_;
  i.created_utc_ns = created_utc_ns_;
  i.last_activity_utc_ns = last_activity_utc_ns_;
  i.last_seq = last_seq_;
  i.batches = batches_;
  i.imu_accepted = imu_accepted_;
  i.gnss_accepted = gnss_accepted_;
  i.rejected = rejected_;
  i.buffered_samples = pending_imu_.size() + pending_gnss_.size();
  i.finished = finished_;
  const EstimatorOptions& o = est_->options();
  i.lag_s = o.lag_s;
  i.tau = o.smoothing_latency;
  i.max_propagation_s = o.max_propagation_s;
  i.late_tolerance_s = settings_.late_tolerance_s;
  i.idle_timeout_s = settings_.idle_timeout_s;
  i.status = est_->current().status;
  return i;
}

}  // namespace rtfgo::server

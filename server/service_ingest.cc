// Service (service.h), ingest path: a batch is validated (shape and values),
// digested for retry detection, counted against the session's queue and run
// on the session's worker (or inline when cheap); session lifecycle and the
// queries are service.cc.
#include "server/service.h"

#include <cmath>
#include <future>

#include "server/batch_codec.h"
#include "server/clock.h"

namespace rtfgo::server {

namespace {

// The estimator's own plausibility limits (estimator/sample_checks.cc): a
// sample it would refuse is refused at ingest, in the batch's own answer,
// rather than accepted into the reorder window and rejected a batch later.
constexpr double kMaxSpecificForce_mps2 = 1000.0;
constexpr double kMaxRate_radps = 100.0;
// GPS time 0 is 1980-01-06; 4e18 ns is in the year 2106. Outside: not a time.
constexpr TimeNs kMaxGpsTimeNs = 4000000000000000000LL;

std::optional<ServiceError> badTime(TimeNs t_ns, const std::string& at) {
  if (t_ns <= 0 || t_ns > kMaxGpsTimeNs) {
    return makeError(ErrorKind::kInvalidValue, "time not in (0, 4e18] GPS ns (1980-2106)", at + ".t_ns");
  }
  return std::nullopt;
}

bool spd(const Eigen::Matrix3d& c) {
  if (!c.allFinite() || c.diagonal().minCoeff() <= 0.0) return false;
  if ((c - c.transpose()).norm() > 1e-9 * std::max(1.0, c.norm())) return false;
  return Eigen::LLT<Eigen::Matrix3d>(c).info() == Eigen::Success;
}

}  // namespace

std::optional<ServiceError> Service::validateBatch(const IngestBatch& b) const {
  if (b.seq == 0) return makeError(ErrorKind::kInvalidValue, "seq must be >= 1", "seq");
  std::size_t satellites = 0;
  for (const gnss::ObservationEpoch& o : b.observations) satellites += o.sats.size();
  if (b.imu.size() + b.gnss.size() + b.observations.size() + satellites + b.navigation.ephemerides.size() >
      config_.max_batch_samples) {
    return makeError(ErrorKind::kPayloadTooLarge,
                     "batch has more than max_batch_samples (" + std::to_string(config_.max_batch_samples) + ")");
  }
  for (std::size_t i = 0; i < b.imu.size(); ++i) {
    const std::string at = "imu[" + std::to_string(i) + "]";
    if (!b.imu[i].f_b.allFinite()) return makeError(ErrorKind::kInvalidValue, "non-finite value", at + ".f_b");
    if (!b.imu[i].w_b.allFinite()) return makeError(ErrorKind::kInvalidValue, "non-finite value", at + ".w_b");
    if (b.imu[i].f_b.norm() > kMaxSpecificForce_mps2) {
      return makeError(ErrorKind::kInvalidValue, "specific force beyond the physical range (|f| > 1000 m/s^2)",
                       at + ".f_b");
    }
    if (b.imu[i].w_b.norm() > kMaxRate_radps) {
      return makeError(ErrorKind::kInvalidValue, "angular rate beyond the physical range (|w| > 100 rad/s)",
                       at + ".w_b");
    }
    if (std::optional<ServiceError> e = badTime(b.imu[i].t_ns, at)) return e;
    if (i > 0 && b.imu[i].t_ns <= b.imu[i - 1].t_ns) {
      return makeError(ErrorKind::kInvalidValue, "time going backwards (or repeated) inside the batch", at + ".t_ns");
    }
  }
  for (std::size_t i = 0; i < b.gnss.size(); ++i) {
    const GnssFix& g = b.gnss[i];
    const std::string at = "gnss[" + std::to_string(i) + "]";
    if (std::optional<ServiceError> e = badTime(g.t_ns, at)) return e;
    if (!std::isfinite(g.lat_deg) || std::abs(g.lat_deg) > 90.0) {
      return makeError(ErrorKind::kInvalidValue, "latitude not in [-90, 90] deg", at + ".lat_deg");
    }
    if (!std::isfinite(g.lon_deg) || std::abs(g.lon_deg) > 360.0) {
      return makeError(ErrorKind::kInvalidValue, "longitude not in [-360, 360] deg", at + ".lon_deg");
    }
    if (!std::isfinite(g.h_m) || std::abs(g.h_m) > 1e5) {
      return makeError(ErrorKind::kInvalidValue, "height not finite or beyond 1e5 m", at + ".h_m");
    }
    if (!spd(g.cov_enu_m2)) {
      return makeError(ErrorKind::kInvalidValue, "covariance not symmetric positive definite (sigma <= 0?)",
                       at + ".sd_enu_m");
    }
    if (g.has_velocity && (!g.v_enu_mps.allFinite() || !spd(g.cov_v_enu_m2ps2))) {
      return makeError(ErrorKind::kInvalidValue, "velocity non-finite or sigma <= 0", at + ".v_enu_mps");
    }
    if (i > 0 && g.t_ns <= b.gnss[i - 1].t_ns) {
      return makeError(ErrorKind::kInvalidValue, "time going backwards (or repeated) inside the batch",
                       at + ".t_ns");
    }
  }
  // Observation values are checked by the parser (json_codec_raw.cc); their times here.
  for (std::size_t i = 0; i < b.observations.size(); ++i) {
    const std::string at = "observations[" + std::to_string(i) + "]";
    if (std::optional<ServiceError> e = badTime(b.observations[i].t_ns, at)) return e;
    if (i > 0 && b.observations[i].t_ns <= b.observations[i - 1].t_ns) {
      return makeError(ErrorKind::kInvalidValue, "time going backwards (or repeated) inside the batch", at + ".t_ns");
    }
  }
  return std::nullopt;
}

void Service::ingestImpl(const std::string& vehicle_id, IngestBatch batch, IngestCallback done, bool allow_inline) {
  if (batch.receive_mono_ns == 0) batch.receive_mono_ns = monoNowNs();
  if (batch.receive_utc_ns == 0) batch.receive_utc_ns = utcNowNs();
  auto fail = [&](ServiceError e) {
    metrics_.countError(e.kind);
    metrics_.batches_rejected.fetch_add(1);
    done(Outcome<IngestAck>(std::move(e)));
  };
  if (!ready_) return fail(makeError(ErrorKind::kUnavailable, "server is shutting down"));
  if (std::optional<ServiceError> e = validateBatch(batch)) return fail(*e);
  ServiceError err;
  std::shared_ptr<Slot> slot = lookup(vehicle_id, /*create_if_allowed=*/true, &err);
  if (!slot) return fail(err);
  const std::size_t n = batch.imu.size() + batch.gnss.size() + batch.observations.size();
  if (slot->queued_samples.fetch_add(n) + n > config_.max_queued_samples) {
    slot->queued_samples.fetch_sub(n);
    return fail(makeError(ErrorKind::kTooManyRequests, "session queue full (max_queued_samples " +
                                                           std::to_string(config_.max_queued_samples) + ")"));
  }
  slot->last_activity_mono_ns = monoNowNs();
  batch.digest = batchDigest(batch);
  auto shared_batch = std::make_shared<IngestBatch>(std::move(batch));
  auto apply = [this, slot, shared_batch, done, n](bool* answered) {
    const std::int64_t start = monoNowNs();
    slot->queued_samples.fetch_sub(n);
    if (slot->closed && slot->session->finished()) {  // queued behind a delete / idle close
      metrics_.countError(ErrorKind::kNotFound);
      *answered = true;
      done(Outcome<IngestAck>(makeError(ErrorKind::kNotFound, "session was closed", "vehicle_id")));
      return;
    }
    // Stored before it is applied (and so before its ack): a batch the store
    // could not take is refused whole (503, retried by clients), never
    // acknowledged and then lost in a restart.
    if (store_ && slot->store_key > 0 && slot->session->wouldApply(*shared_batch)) {
      const StoredBatch stored{shared_batch->seq, shared_batch->receive_utc_ns, encodeBatch(*shared_batch)};
      if (Status w = store_->appendBatch(slot->store_key, stored); !w.ok()) {
        log(LogLevel::kError, "store_write_failed", slot->session->vehicleId(), {{"message", w.message()}});
        if (w.code() == StatusCode::kFailedPrecondition && store_->shared()) dropTakenOver(slot);
        metrics_.countError(ErrorKind::kUnavailable);
        metrics_.batches_rejected.fetch_add(1);
        *answered = true;
        done(Outcome<IngestAck>(makeError(ErrorKind::kUnavailable, "session store write failed: " + w.message())));
        return;
      }
    }
    std::vector<std::pair<double, double>> updates;
    Outcome<IngestAck> ack = slot->session->ingest(*shared_batch, start, &updates);
    slot->held_fixes.store(slot->session->heldFixes());
    for (const auto& [solve_s, total_s] : updates) {
      metrics_.solve_time.observe(solve_s);
      metrics_.update_time.observe(total_s);
    }
    metrics_.queue_time.observe(nsToS(start - shared_batch->receive_mono_ns));
    metrics_.ingest_latency.observe(nsToS(monoNowNs() - shared_batch->receive_mono_ns));
    if (!ack.ok()) {
      metrics_.countError(ack.error().kind);
      metrics_.batches_rejected.fetch_add(1);
    } else if (ack->duplicate) {
      metrics_.batches_duplicate.fetch_add(1);
    } else {
      metrics_.batches_applied.fetch_add(1);
      metrics_.imu_in.fetch_add(ack->imu_accepted);
      metrics_.gnss_in.fetch_add(ack->gnss_accepted);
      for (const Rejection& r : ack->rejected) {
        (r.stream == "imu" ? metrics_.imu_rejected : metrics_.gnss_rejected).fetch_add(1);
      }
      if (!ack->rejected.empty()) {
        log(LogLevel::kDebug, "samples_rejected", ack->vehicle_id,
            {{"seq", ack->seq}, {"count", ack->rejected.size()}, {"first_reason", ack->rejected.front().reason}});
      }
    }
    *answered = true;
    done(ack);
  };
  // A throwing ingest (a bug, or out of memory) is answered 500; the caller
  // would otherwise wait for an answer that never comes.
  auto task = [this, apply, done] {
    bool answered = false;
    try {
      apply(&answered);
    } catch (...) {
      if (!answered) {
        metrics_.countError(ErrorKind::kInternal);
        done(Outcome<IngestAck>(makeError(ErrorKind::kInternal, "internal error while ingesting")));
      }
    }
  };
  // A batch that will run the smoother (it carries a fix, ends the stream, or
  // the session holds fixes its IMU may release) is expensive; the rest is
  // answered with the propagated estimate and goes first (worker_pool.h).
  const bool solves = !shared_batch->gnss.empty() || !shared_batch->observations.empty() ||
                      shared_batch->end_of_stream || slot->held_fixes.load() > 0;
  if (allow_inline && !solves && pool_.runInline(slot->shard, slot.get(), task)) return;
  if (!pool_.submit(slot->shard, slot.get(), std::move(task), solves ? TaskCost::kExpensive : TaskCost::kCheap)) {
    slot->queued_samples.fetch_sub(n);
    fail(makeError(ErrorKind::kUnavailable, "worker queue full or server stopping"));
  }
}

Outcome<IngestAck> Service::ingest(const std::string& vehicle_id, IngestBatch batch) {
  auto promise = std::make_shared<std::promise<Outcome<IngestAck>>>();
  std::future<Outcome<IngestAck>> fut = promise->get_future();
  ingestImpl(vehicle_id, std::move(batch), [promise](const Outcome<IngestAck>& a) { promise->set_value(a); },
             /*allow_inline=*/true);
  return fut.get();
}

}  // namespace rtfgo::server

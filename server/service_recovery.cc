// Service (service.h), durability: what the session store keeps of a session,
// the replay of stored sessions at start, and the retention of ended
// sessions' trajectories. The writes on the hot path (every accepted batch,
// before its ack) are in service_ingest.cc.
#include <map>
#include <nlohmann/json.hpp>
#include <utility>
#include <vector>

#include "server/batch_codec.h"
#include "server/clock.h"
#include "server/service.h"

namespace rtfgo::server {

std::string Service::storedSpecJson(const SessionInfo& info) {
  nlohmann::json j;
  j["options"] = nlohmann::json::parse(info.options_json, nullptr, false);
  j["late_tolerance_s"] = info.late_tolerance_s;
  j["idle_timeout_s"] = info.idle_timeout_s;
  return j.dump();
}

Result<SessionSpec> Service::parseStoredSpec(const std::string& vehicle_id, const std::string& spec_json) {
  const nlohmann::json j = nlohmann::json::parse(spec_json, nullptr, false);
  if (!j.is_object() || !j.contains("options") || !j["options"].is_object() ||
      !j.value("late_tolerance_s", nlohmann::json()).is_number() ||
      !j.value("idle_timeout_s", nlohmann::json()).is_number()) {
    return Status(StatusCode::kParseError, "stored session spec is malformed");
  }
  SessionSpec spec;
  spec.vehicle_id = vehicle_id;
  spec.options_json = j["options"].dump();
  spec.late_tolerance_s = j["late_tolerance_s"].get<double>();
  spec.idle_timeout_s = j["idle_timeout_s"].get<double>();
  return spec;
}

namespace {

// Older open rows of a vehicle that has a newer one: row -> the newer row. A
// vehicle has one open session, but a markEnded or eraseSession that failed
// leaves its row open, and the vehicle's next session adds another: the
// newest (rows are in creation order) is the one its data went to last.
std::map<std::size_t, std::size_t> supersededOpenRows(const std::vector<StoredSession>& rows) {
  std::map<std::size_t, std::size_t> superseded;
  std::map<std::string, std::size_t> open_of;  // vehicle -> its newest open row so far
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (rows[i].ended_utc_ns) continue;
    const auto [it, inserted] = open_of.emplace(rows[i].vehicle_id, i);
    if (!inserted) {
      superseded[it->second] = i;
      it->second = i;
    }
  }
  return superseded;
}

}  // namespace

Outcome<std::shared_ptr<Slot>> Service::replayStored(const StoredSession& stored, std::size_t* batches) {
  Result<SessionSpec> spec = parseStoredSpec(stored.vehicle_id, stored.spec_json);
  if (!spec.ok()) return makeError(ErrorKind::kInternal, spec.status().message());
  EstimatorOptions options;
  Outcome<std::shared_ptr<Slot>> built = buildSlot(spec.value(), stored.created_utc_ns, &options);
  if (!built.ok()) return built.error();
  std::shared_ptr<Slot> slot = built.value();
  slot->store_key = stored.key;
  // The original order through the same code: the same smoother, reorder
  // window, last seq and idempotency cache as before the restart.
  for (const StoredBatch& sb : stored.batches) {
    Result<IngestBatch> b = decodeBatch(sb.payload);
    if (!b.ok()) {
      return makeError(ErrorKind::kInternal, "batch seq " + std::to_string(sb.seq) + ": " + b.status().message());
    }
    b->seq = sb.seq;
    b->digest = batchDigest(b.value());
    b->receive_utc_ns = sb.receive_utc_ns;
    b->receive_mono_ns = monoNowNs();
    (void)slot->session->ingest(b.value(), b->receive_mono_ns, nullptr);
    ++*batches;
  }
  slot->held_fixes.store(slot->session->heldFixes());
  return slot;
}

Status Service::recover() {
  if (!store_) return Status::Ok();
  const std::int64_t start_mono_ns = monoNowNs();
  const std::int64_t now_utc_ns = utcNowNs();
  const std::int64_t cutoff_utc_ns = now_utc_ns - static_cast<std::int64_t>(config_.retention_s * 1e9);
  Result<std::size_t> pruned = store_->pruneEndedBefore(cutoff_utc_ns);
  if (!pruned.ok()) return pruned.status();
  Result<std::vector<StoredSession>> all = store_->loadAll();
  if (!all.ok()) return all.status();
  const std::vector<StoredSession>& rows = all.value();
  // A shared store's open sessions are claimed one by one on their first
  // request (claim()), by whichever server the vehicle is routed to.
  const bool shared = store_->shared();
  const std::map<std::size_t, std::size_t> superseded =
      shared ? std::map<std::size_t, std::size_t>() : supersededOpenRows(rows);
  for (const auto& [older, newer] : superseded) {
    // Ended when the newer one was created: from then on the vehicle's data went there.
    const std::int64_t ended_utc_ns = rows[newer].created_utc_ns;
    log(LogLevel::kWarn, "session_superseded", rows[older].vehicle_id,
        {{"store_key", rows[older].key}, {"by_store_key", rows[newer].key}});
    if (Status s = store_->markEnded(rows[older].key, ended_utc_ns); !s.ok()) {
      // The next start resolves the two rows the same way.
      log(LogLevel::kError, "store_write_failed", rows[older].vehicle_id, {{"message", s.message()}});
    }
  }
  std::size_t open = 0, ended = 0, skipped = 0, batches = 0;
  for (std::size_t row = 0; row < rows.size(); ++row) {
    if (superseded.count(row) != 0) continue;
    const StoredSession& stored = rows[row];
    auto skip = [&](const std::string& why) {
      ++skipped;
      log(LogLevel::kError, "session_not_recovered", stored.vehicle_id, {{"store_key", stored.key}, {"message", why}});
    };
    if (stored.ended_utc_ns) {
      // Only its trajectories are wanted, maybe never: replayed when first asked for.
      auto r = std::make_shared<Retained>();
      r->ended_utc_ns = *stored.ended_utc_ns;
      r->store_key = stored.key;
      keepRetained(stored.vehicle_id, std::move(r));
      ++ended;
      continue;
    }
    if (shared) continue;
    Outcome<std::shared_ptr<Slot>> rebuilt = replayStored(stored, &batches);
    if (!rebuilt.ok()) {
      skip(rebuilt.error().message);
      continue;
    }
    std::shared_ptr<Slot> slot = rebuilt.value();
    slot->shard = pool_.assignShard();
    Outcome<std::shared_ptr<Slot>> ins = sessions_.insert(stored.vehicle_id, slot);
    if (!ins.ok()) {
      pool_.releaseShard(slot->shard);
      skip(ins.error().message);
      continue;
    }
    ++open;
  }
  log(LogLevel::kInfo, "sessions_recovered", "",
      {{"open", open},
       {"ended", ended},
       {"superseded", superseded.size()},
       {"skipped", skipped},
       {"batches", batches},
       {"pruned", pruned.value()},
       {"seconds", nsToS(monoNowNs() - start_mono_ns)}});
  return Status::Ok();
}

std::optional<ServiceError> Service::rebuildRetained(const std::string& vehicle_id, Retained& r) {
  if (!store_) return makeError(ErrorKind::kInternal, "ended session '" + vehicle_id + "' has no trajectory");
  Result<StoredSession> stored = store_->loadSession(r.store_key);
  if (!stored.ok()) {
    if (stored.status().code() == StatusCode::kNotFound) {  // pruned meanwhile
      return makeError(ErrorKind::kNotFound, "no session '" + vehicle_id + "'", "vehicle_id");
    }
    log(LogLevel::kError, "store_read_failed", vehicle_id, {{"message", stored.status().message()}});
    return makeError(ErrorKind::kUnavailable, "session store read failed: " + stored.status().message());
  }
  const std::int64_t start_mono_ns = monoNowNs();
  std::size_t batches = 0;
  Outcome<std::shared_ptr<Slot>> rebuilt = replayStored(stored.value(), &batches);
  if (!rebuilt.ok()) {
    log(LogLevel::kError, "session_not_recovered", vehicle_id,
        {{"store_key", r.store_key}, {"message", rebuilt.error().message}});
    return makeError(ErrorKind::kInternal,
                     "ended session '" + vehicle_id + "' cannot be rebuilt from the store: " + rebuilt.error().message);
  }
  Session& session = *rebuilt.value()->session;
  session.finish(r.ended_utc_ns);
  const TimeNs lo = std::numeric_limits<TimeNs>::min(), hi = std::numeric_limits<TimeNs>::max();
  r.realtime = session.trajectory(TrajectoryKind::kRealtime, lo, hi);
  r.smoothed = session.trajectory(TrajectoryKind::kSmoothed, lo, hi);
  r.built = true;
  log(LogLevel::kInfo, "ended_session_rebuilt", vehicle_id,
      {{"store_key", r.store_key}, {"batches", batches}, {"seconds", nsToS(monoNowNs() - start_mono_ns)}});
  return std::nullopt;
}

void Service::keepRetained(const std::string& vehicle_id, std::shared_ptr<Retained> r) {
  if (!(config_.retention_s > 0.0)) return;
  std::lock_guard<std::mutex> lock(retained_mu_);
  retained_[vehicle_id] = std::move(r);
  while (retained_.size() > config_.max_sessions) {
    auto oldest = retained_.begin();
    for (auto it = retained_.begin(); it != retained_.end(); ++it) {
      if (it->second->ended_utc_ns < oldest->second->ended_utc_ns) oldest = it;
    }
    retained_.erase(oldest);
  }
}

void Service::retire(Slot& slot, std::int64_t ended_utc_ns) {
  auto r = std::make_shared<Retained>();
  const TimeNs lo = std::numeric_limits<TimeNs>::min(), hi = std::numeric_limits<TimeNs>::max();
  r->realtime = slot.session->trajectory(TrajectoryKind::kRealtime, lo, hi);
  r->smoothed = slot.session->trajectory(TrajectoryKind::kSmoothed, lo, hi);
  r->built = true;
  r->ended_utc_ns = ended_utc_ns;
  r->store_key = slot.store_key;
  const std::string& id = slot.session->vehicleId();
  keepRetained(id, std::move(r));
  if (store_ && slot.store_key > 0) {
    // Not fatal: the session then comes back open after a restart and is
    // closed again by the idle reaper.
    if (Status s = store_->markEnded(slot.store_key, ended_utc_ns); !s.ok()) {
      log(LogLevel::kError, "store_write_failed", id, {{"message", s.message()}});
    }
  }
}

void Service::pruneRetained(std::int64_t now_utc_ns) {
  const std::int64_t cutoff_utc_ns = now_utc_ns - static_cast<std::int64_t>(config_.retention_s * 1e9);
  {
    std::lock_guard<std::mutex> lock(retained_mu_);
    for (auto it = retained_.begin(); it != retained_.end();) {
      it = it->second->ended_utc_ns < cutoff_utc_ns ? retained_.erase(it) : std::next(it);
    }
  }
  if (!store_) return;
  Result<std::size_t> n = store_->pruneEndedBefore(cutoff_utc_ns);
  if (!n.ok()) {
    log(LogLevel::kError, "store_prune_failed", "", {{"message", n.status().message()}});
  } else if (n.value() > 0) {
    log(LogLevel::kInfo, "sessions_pruned", "", {{"count", n.value()}});
  }
}

}  // namespace rtfgo::server

// Service (service.h): the error kinds' HTTP status and codes, the session
// lifecycle (create / get / list / delete, the idle reaper, shutdown), the
// queries run on a session's worker, metrics. The ingest path (batch
// validation, retry digest, queueing) is service_ingest.cc.
#include "server/service.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <future>
#include <limits>

#include "rtfgo/io/config_json.h"
#include "server/clock.h"

namespace rtfgo::server {

int httpStatus(ErrorKind kind) {
  switch (kind) {
    case ErrorKind::kBadRequest: return 400;
    case ErrorKind::kUnauthorized: return 401;
    case ErrorKind::kNotFound: return 404;
    case ErrorKind::kMethodNotAllowed: return 405;
    case ErrorKind::kLengthRequired: return 411;
    case ErrorKind::kUnsupportedMediaType: return 415;
    case ErrorKind::kConflict: return 409;
    case ErrorKind::kPayloadTooLarge: return 413;
    case ErrorKind::kInvalidValue: return 422;
    case ErrorKind::kTooManyRequests: return 429;
    case ErrorKind::kUnavailable: return 503;
    case ErrorKind::kInternal: return 500;
  }
  return 500;
}

const char* errorCode(ErrorKind kind) {
  switch (kind) {
    case ErrorKind::kBadRequest: return "bad_request";
    case ErrorKind::kUnauthorized: return "unauthorized";
    case ErrorKind::kNotFound: return "not_found";
    case ErrorKind::kMethodNotAllowed: return "method_not_allowed";
    case ErrorKind::kLengthRequired: return "length_required";
    case ErrorKind::kUnsupportedMediaType: return "unsupported_media_type";
    case ErrorKind::kConflict: return "conflict";
    case ErrorKind::kPayloadTooLarge: return "payload_too_large";
    case ErrorKind::kInvalidValue: return "invalid_value";
    case ErrorKind::kTooManyRequests: return "too_many_requests";
    case ErrorKind::kUnavailable: return "unavailable";
    case ErrorKind::kInternal: return "internal";
  }
  return "internal";
}

namespace {

// 0 = two per core: on a machine shared with other jobs the workers then get a
// larger share of the CPU when they have work (measured with rtfgo-load --dds,
// 1000 sessions: docs/RESULTS.md, Server load). A session still runs on one worker.
int workerCount(int configured) {
  if (configured > 0) return configured;
  const unsigned n = std::thread::hardware_concurrency();
  return n == 0 ? 2 : 2 * static_cast<int>(n);
}

}  // namespace

Service::Service(const ServerConfig& config, Logger* logger, std::unique_ptr<SessionStore> store)
    : config_(config),
      logger_(logger),
      sessions_(config.max_sessions),
      pool_(workerCount(config.workers), config.max_queued_tasks),
      store_(std::move(store)),
      trajectory_budget_(std::make_shared<TrajectoryBudget>(config.max_trajectory_points_total)) {
  reaper_ = std::thread([this] { reaperLoop(); });
}

Service::~Service() { shutdown(); }

void Service::log(LogLevel l, const std::string& event, const std::string& vehicle_id,
                  std::initializer_list<std::pair<const char*, nlohmann::json>> fields) {
  if (logger_ != nullptr) logger_->log(l, event, vehicle_id, fields);
}

bool Service::validVehicleId(const std::string& id) {
  if (id.empty() || id.size() > 64) return false;
  for (char c : id) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' ||
                    c == '_' || c == '.';
    if (!ok) return false;
  }
  return true;
}

Outcome<std::shared_ptr<Slot>> Service::buildSlot(const SessionSpec& spec, std::int64_t created_utc_ns,
                                                  EstimatorOptions* options_out) {
  if (!validVehicleId(spec.vehicle_id)) {
    return makeError(ErrorKind::kInvalidValue, "vehicle_id must be 1-64 characters of [A-Za-z0-9._-]",
                     "vehicle_id");
  }
  EstimatorOptions options = config_.estimator;
  if (spec.options_json) {
    Result<EstimatorOptions> o = io::parseEstimatorOptions(*spec.options_json, config_.estimator);
    if (!o.ok()) {
      const ErrorKind k = o.status().code() == StatusCode::kParseError ? ErrorKind::kBadRequest
                                                                      : ErrorKind::kInvalidValue;
      return makeError(k, o.status().message(), "options");
    }
    options = o.value();
  }
  if (!(options.lag_s <= config_.max_lag_s)) {
    return makeError(ErrorKind::kInvalidValue, "lag_s exceeds the server's max_lag_s", "options.lag_s");
  }
  if (!(options.robust_window_s <= config_.max_lag_s)) {
    return makeError(ErrorKind::kInvalidValue, "robust_window_s exceeds the server's max_lag_s",
                     "options.robust_window_s");
  }
  SessionSettings settings;
  settings.late_tolerance_s = spec.late_tolerance_s.value_or(config_.late_tolerance_s);
  settings.idle_timeout_s = spec.idle_timeout_s.value_or(config_.idle_timeout_s);
  settings.max_trajectory_points = config_.max_trajectory_points;
  settings.budget = trajectory_budget_;
  settings.idempotency_window = config_.idempotency_window;
  settings.max_seq_jump = std::min<std::uint64_t>(config_.max_seq_jump, config_.idempotency_window);
  settings.max_time_jump_s = config_.max_time_jump_s;
  if (!(settings.late_tolerance_s >= 0.0 && settings.late_tolerance_s <= 10.0)) {
    return makeError(ErrorKind::kInvalidValue, "late_tolerance_s must be in [0, 10] s", "late_tolerance_s");
  }
  if (!(settings.idle_timeout_s > 0.0 && settings.idle_timeout_s <= 1e6)) {
    return makeError(ErrorKind::kInvalidValue, "idle_timeout_s must be in (0, 1e6] s", "idle_timeout_s");
  }
  Outcome<std::unique_ptr<Session>> s = Session::create(spec.vehicle_id, options, settings, created_utc_ns);
  if (!s.ok()) return s.error();
  auto slot = std::make_shared<Slot>();
  slot->session = std::move(s.value());
  slot->idle_timeout_s = settings.idle_timeout_s;
  slot->last_activity_mono_ns = monoNowNs();
  *options_out = options;
  return slot;
}

Outcome<SessionInfo> Service::createSession(const SessionSpec& spec) {
  if (!ready_) return makeError(ErrorKind::kUnavailable, "server is shutting down");
  if (store_ && store_->shared() && Service::validVehicleId(spec.vehicle_id)) {
    // The vehicle's open session may be in the store, another server's
    // before: it continues here, as after a restart of a single server.
    ServiceError e;
    if (claim(spec.vehicle_id, &e)) {
      return makeError(ErrorKind::kConflict, "session '" + spec.vehicle_id + "' exists", "vehicle_id");
    }
    if (e.kind != ErrorKind::kNotFound) return e;
  }
  EstimatorOptions options;
  const std::int64_t now_utc_ns = utcNowNs();
  Outcome<std::shared_ptr<Slot>> built = buildSlot(spec, now_utc_ns, &options);
  if (!built.ok()) return built.error();
  std::shared_ptr<Slot> slot = built.value();
  // One create at a time from the check to the insert: a create that loses a
  // race is refused before it writes a row, so no second open row of the
  // vehicle is left for recovery to take for the newest if the erase of the
  // loser's row failed.
  std::lock_guard<std::mutex> create_lock(create_mu_);
  if (sessions_.find(spec.vehicle_id)) {
    return makeError(ErrorKind::kConflict, "session '" + spec.vehicle_id + "' exists", "vehicle_id");
  }
  SessionInfo info = slot->session->info();  // not yet shared: safe to read here
  info.options_json = io::estimatorOptionsToJson(options);
  if (store_) {
    Result<std::int64_t> key = store_->createSession(spec.vehicle_id, storedSpecJson(info), now_utc_ns);
    if (!key.ok()) {
      log(LogLevel::kError, "store_write_failed", spec.vehicle_id, {{"message", key.status().message()}});
      return makeError(ErrorKind::kUnavailable, "session store write failed: " + key.status().message());
    }
    slot->store_key = key.value();
  }
  slot->shard = pool_.assignShard();
  Outcome<std::shared_ptr<Slot>> ins = sessions_.insert(spec.vehicle_id, slot);
  if (!ins.ok()) {
    pool_.releaseShard(slot->shard);
    if (store_) {
      // Left open, the row comes back as an empty session after a restart, closed by the idle reaper.
      if (Status e = store_->eraseSession(slot->store_key); !e.ok()) {
        log(LogLevel::kError, "store_write_failed", spec.vehicle_id, {{"message", e.message()}});
      }
    }
    return ins.error();
  }
  metrics_.sessions_created.fetch_add(1);
  log(LogLevel::kInfo, "session_created", spec.vehicle_id,
      {{"worker", slot->shard}, {"lag_s", options.lag_s}, {"tau", options.smoothing_latency},
       {"late_tolerance_s", info.late_tolerance_s}});
  return info;
}

template <class R>
Outcome<R> Service::runOn(const std::shared_ptr<Slot>& slot, std::function<Outcome<R>(Session&)> fn, bool force,
                          TaskCost cost) {
  auto promise = std::make_shared<std::promise<Outcome<R>>>();
  std::future<Outcome<R>> fut = promise->get_future();
  // A throwing operation (a bug, or out of memory) answers 500 instead of
  // leaving the caller waiting for a promise nobody sets.
  auto task = [slot, fn, promise] {
    try {
      promise->set_value(fn(*slot->session));
    } catch (...) {
      promise->set_value(makeError(ErrorKind::kInternal, "internal error in a session operation"));
    }
  };
  const bool queued = pool_.submit(slot->shard, slot.get(), std::move(task), cost, force);
  if (!queued) return makeError(ErrorKind::kUnavailable, "worker queue full or server stopping");
  return fut.get();
}

std::optional<std::string> Service::notReadyReason() const {
  if (!ready_) return std::string("shutting down");
  if (store_) return store_->notReadyReason();
  return std::nullopt;
}

std::shared_ptr<Slot> Service::claim(const std::string& vehicle_id, ServiceError* err) {
  // One claim at a time, and none during a create's check-to-insert: a
  // vehicle gets one slot however many of its requests arrive at once.
  std::lock_guard<std::mutex> lock(create_mu_);
  if (std::shared_ptr<Slot> s = sessions_.find(vehicle_id)) return s;  // claimed meanwhile
  const std::int64_t start_mono_ns = monoNowNs();
  Result<StoredSession> stored = store_->claimOpenSession(vehicle_id);
  if (!stored.ok()) {
    if (stored.status().code() == StatusCode::kNotFound) {
      *err = makeError(ErrorKind::kNotFound, "no session '" + vehicle_id + "'", "vehicle_id");
    } else {
      // Owned by a live server (a routing change, or its lease not yet
      // expired after a crash) or the store is down: retried by the client.
      log(LogLevel::kInfo, "session_not_claimed", vehicle_id, {{"message", stored.status().message()}});
      *err = makeError(ErrorKind::kUnavailable, stored.status().message());
    }
    return nullptr;
  }
  std::size_t batches = 0;
  Outcome<std::shared_ptr<Slot>> rebuilt = replayStored(stored.value(), &batches);
  if (!rebuilt.ok()) {
    log(LogLevel::kError, "session_not_recovered", vehicle_id,
        {{"store_key", stored->key}, {"message", rebuilt.error().message}});
    *err = makeError(ErrorKind::kInternal,
                     "session '" + vehicle_id + "' cannot be rebuilt from the store: " + rebuilt.error().message);
    return nullptr;
  }
  std::shared_ptr<Slot> slot = rebuilt.value();
  slot->shard = pool_.assignShard();
  Outcome<std::shared_ptr<Slot>> ins = sessions_.insert(vehicle_id, slot);
  if (!ins.ok()) {
    pool_.releaseShard(slot->shard);
    *err = ins.error();
    return nullptr;
  }
  metrics_.sessions_claimed.fetch_add(1);
  log(LogLevel::kInfo, "session_claimed", vehicle_id,
      {{"store_key", stored->key}, {"batches", batches}, {"seconds", nsToS(monoNowNs() - start_mono_ns)}});
  return slot;
}

void Service::dropTakenOver(const std::shared_ptr<Slot>& slot) {
  const std::string& id = slot->session->vehicleId();
  if (sessions_.removeIf(id, slot)) {
    pool_.releaseShard(slot->shard);
    log(LogLevel::kWarn, "session_taken_over", id, {{"store_key", slot->store_key}});
  }
}

void Service::handOverWanted() {
  Result<std::vector<std::int64_t>> wanted = store_->wantedElsewhere();
  if (!wanted.ok()) {
    log(LogLevel::kWarn, "store_read_failed", "", {{"message", wanted.status().message()}});
    return;
  }
  if (wanted->empty()) return;
  for (const std::string& id : sessions_.ids()) {
    std::shared_ptr<Slot> slot = sessions_.find(id);
    if (!slot || std::find(wanted->begin(), wanted->end(), slot->store_key) == wanted->end()) continue;
    pool_.submit(
        slot->shard, slot.get(),
        [this, slot, id] {
          // Out of the map first: a request arriving now claims it again
          // (after the release, or as still ours), never finds a stale slot.
          if (!sessions_.removeIf(id, slot)) return;
          pool_.releaseShard(slot->shard);
          const Status s = store_->releaseSession(slot->store_key);
          log(s.ok() ? LogLevel::kInfo : LogLevel::kWarn, "session_handed_over", id,
              {{"store_key", slot->store_key}, {"message", s.ok() ? std::string() : s.message()}});
        },
        TaskCost::kCheap, /*force=*/true);
  }
}

std::shared_ptr<Slot> Service::lookup(const std::string& vehicle_id, bool create_if_allowed, ServiceError* err) {
  std::shared_ptr<Slot> slot = sessions_.find(vehicle_id);
  if (slot) return slot;
  if (store_ && store_->shared()) {
    slot = claim(vehicle_id, err);
    if (slot || err->kind != ErrorKind::kNotFound) return slot;
  }
  if (create_if_allowed && config_.create_on_first_data) {
    SessionSpec spec;
    spec.vehicle_id = vehicle_id;
    Outcome<SessionInfo> c = createSession(spec);
    slot = sessions_.find(vehicle_id);  // created now, or concurrently by another request
    if (slot) return slot;
    *err = c.error();
    return nullptr;
  }
  *err = makeError(ErrorKind::kNotFound, "no session '" + vehicle_id + "'", "vehicle_id");
  return nullptr;
}

Outcome<SessionInfo> Service::getSession(const std::string& vehicle_id) {
  ServiceError err;
  std::shared_ptr<Slot> slot = lookup(vehicle_id, false, &err);
  if (!slot) return err;
  Outcome<SessionInfo> r = runOn<SessionInfo>(
      slot,
      [](Session& s) -> Outcome<SessionInfo> {
        SessionInfo i = s.info();
        i.options_json = io::estimatorOptionsToJson(s.options());
        return i;
      },
      /*force=*/true);
  if (r.ok()) r->queued_samples = slot->queued_samples.load();
  return r;
}

std::vector<SessionInfo> Service::listSessions() {
  std::vector<SessionInfo> out;
  for (const std::string& id : sessions_.ids()) {
    Outcome<SessionInfo> i = getSession(id);
    if (i.ok()) out.push_back(i.value());
  }
  return out;
}

Outcome<SessionInfo> Service::deleteSession(const std::string& vehicle_id) {
  ServiceError err;
  std::shared_ptr<Slot> slot = lookup(vehicle_id, false, &err);
  if (!slot) return err;
  // The session leaves the map only once its finish task has run: a delete the
  // worker queue cannot take (503) leaves it in place, unfinished, to be
  // deleted again. Batches queued behind the finish answer 404 (closed).
  Outcome<SessionInfo> r = runOn<SessionInfo>(
      slot,
      [this, slot](Session& s) -> Outcome<SessionInfo> {
        if (slot->closed.load()) return makeError(ErrorKind::kNotFound, "session was closed", "vehicle_id");
        const std::int64_t now_utc_ns = utcNowNs();
        s.finish(now_utc_ns);
        slot->closed.store(true);
        retire(*slot, now_utc_ns);
        return s.info();
      },
      /*force=*/false, TaskCost::kExpensive);
  if (!r.ok()) return r;
  if (sessions_.removeIf(vehicle_id, slot)) {
    pool_.releaseShard(slot->shard);
    metrics_.sessions_deleted.fetch_add(1);
    log(LogLevel::kInfo, "session_deleted", vehicle_id);
  }
  return r;
}

Outcome<EstimateOut> Service::estimate(const std::string& vehicle_id, std::optional<TimeNs> t_ns) {
  ServiceError err;
  std::shared_ptr<Slot> slot = lookup(vehicle_id, false, &err);
  if (!slot) return err;
  return runOn<EstimateOut>(slot, [t_ns](Session& s) { return s.estimate(t_ns); }, /*force=*/false);
}

Outcome<std::vector<EstimateOut>> Service::trajectory(const std::string& vehicle_id, TrajectoryKind kind,
                                                      TimeNs from_ns, TimeNs to_ns) {
  if (from_ns > to_ns) return makeError(ErrorKind::kInvalidValue, "from is after to", "from");
  ServiceError err;
  std::shared_ptr<Slot> slot = lookup(vehicle_id, false, &err);
  if (!slot) {
    std::shared_ptr<Retained> r;
    {
      std::lock_guard<std::mutex> lock(retained_mu_);
      if (const auto it = retained_.find(vehicle_id); it != retained_.end()) r = it->second;
    }
    if (!r) return err;
    std::lock_guard<std::mutex> lock(r->mu);
    if (!r->built) {
      if (std::optional<ServiceError> e = rebuildRetained(vehicle_id, *r)) return *e;
    }
    std::vector<EstimateOut> out;
    for (const EstimateOut& e : kind == TrajectoryKind::kRealtime ? r->realtime : r->smoothed) {
      if (e.estimate.t_ns >= from_ns && e.estimate.t_ns <= to_ns) out.push_back(e);
    }
    return out;
  }
  return runOn<std::vector<EstimateOut>>(
      slot,
      [=](Session& s) -> Outcome<std::vector<EstimateOut>> { return s.trajectory(kind, from_ns, to_ns); },
      /*force=*/false);
}

std::string Service::metricsText() const {
  Metrics::Gauges g;
  g.sessions = sessions_.size();
  g.queued_samples = sessions_.queuedSamples();
  g.trajectory_points = trajectory_budget_->total();
  g.trajectory_points_cap = trajectory_budget_->cap();
  for (int w = 0; w < pool_.size(); ++w) g.worker_queue_depth.push_back(pool_.queued(w));
  g.ready = ready_;
  std::string text = metrics_.prometheus(g);
  if (store_) {
    const SessionStore::Counters c = store_->counters();
    text += "# TYPE rtfgo_store_batches_written_total counter\nrtfgo_store_batches_written_total " +
            std::to_string(c.batches_written) + "\n";
    text += "# TYPE rtfgo_store_bytes_written_total counter\nrtfgo_store_bytes_written_total " +
            std::to_string(c.bytes_written) + "\n";
    text += "# TYPE rtfgo_store_commits_total counter\nrtfgo_store_commits_total " + std::to_string(c.commits) + "\n";
  }
  return text;
}

void Service::closeSlot(const std::shared_ptr<Slot>& slot, const char* why) {
  pool_.submit(
      slot->shard, slot.get(), [slot] { slot->session->finish(utcNowNs()); }, TaskCost::kExpensive,
          /*force=*/true);
  pool_.releaseShard(slot->shard);
  log(LogLevel::kInfo, why, slot->session ? slot->session->vehicleId() : std::string());
}

void Service::reaperLoop() {
  std::int64_t last_prune_mono_ns = monoNowNs(), last_handover_mono_ns = monoNowNs();
  std::unique_lock<std::mutex> lock(reaper_mu_);
  while (!stopping_) {
    reaper_cv_.wait_for(lock, std::chrono::milliseconds(250));
    if (stopping_) break;
    for (const std::string& id : sessions_.idle(monoNowNs())) {
      std::shared_ptr<Slot> slot = sessions_.remove(id);
      if (!slot) continue;
      metrics_.sessions_idle_closed.fetch_add(1);
      log(LogLevel::kInfo, "session_idle_closed", id);
      pool_.submit(
          slot->shard, slot.get(),
          [this, slot] {
            const std::int64_t now_utc_ns = utcNowNs();
            slot->session->finish(now_utc_ns);
            retire(*slot, now_utc_ns);
          },
          TaskCost::kExpensive, /*force=*/true);
      pool_.releaseShard(slot->shard);
    }
    const std::int64_t now_mono_ns = monoNowNs();
    // A vehicle routed to another server now (a shard back after a crash)
    // waits for this, retrying: once a second keeps that short.
    if (store_ && store_->shared() && now_mono_ns - last_handover_mono_ns >= 1000000000LL) {
      last_handover_mono_ns = now_mono_ns;
      lock.unlock();
      handOverWanted();
      lock.lock();
    }
    // Retention is in hours or days: a check every few seconds is plenty.
    if (now_mono_ns - last_prune_mono_ns >= 5 * 1000000000LL) {
      last_prune_mono_ns = now_mono_ns;
      lock.unlock();
      pruneRetained(utcNowNs());
      lock.lock();
    }
  }
}

void Service::shutdown() {
  if (!ready_.exchange(false) && !reaper_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(reaper_mu_);
    stopping_ = true;
  }
  reaper_cv_.notify_all();
  if (reaper_.joinable()) reaper_.join();
  // In-flight and queued batches still run (pool drains); then every session is finished.
  for (const std::string& id : sessions_.ids()) {
    std::shared_ptr<Slot> slot = sessions_.remove(id);
    if (slot) closeSlot(slot, "session_closed_at_shutdown");
  }
  pool_.stop();
  log(LogLevel::kInfo, "service_stopped", "");
}

}  // namespace rtfgo::server

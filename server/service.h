// rtfgo::server::Service - the transport-independent service API. HTTP and DDS
// adapters call only this. It owns the SessionManager, the sharded worker pool,
// the metrics and the idle reaper; every session operation is a task on the
// session's shard (one thread at a time per session, in submission order;
// cheap synchronous ingests may run on the caller's thread, see worker_pool.h).
//
// Overload: a session with more than max_queued_samples waiting -> 429; a full
// worker queue, the session limit or shutting down -> 503.
#pragma once

#include <atomic>
#include <condition_variable>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "server/log.h"
#include "server/trajectory_budget.h"
#include "server/metrics.h"
#include "server/server_config.h"
#include "server/service_types.h"
#include "server/session_manager.h"
#include "server/session_store.h"
#include "server/worker_pool.h"

namespace rtfgo::server {

class Service {
 public:
  // Config must be valid (ServerConfig::validate()); logger may be nullptr
  // (silent). store: where sessions and accepted batches are kept (nullptr =
  // memory only); call recover() before serving.
  Service(const ServerConfig& config, Logger* logger, std::unique_ptr<SessionStore> store = nullptr);
  ~Service();  // shutdown()
  Service(const Service&) = delete;
  Service& operator=(const Service&) = delete;

  // Rebuilds the stored open sessions by replaying their batches in arrival
  // order (they resume with their last seq and idempotency cache); ended ones
  // within retention_s are replayed the first time their trajectory is asked
  // for, so start-up time does not grow with them; prunes the rest. Errors:
  // the store cannot be read. A session that cannot be rebuilt is logged and
  // skipped.
  Status recover();

  Outcome<SessionInfo> createSession(const SessionSpec& spec);
  Outcome<SessionInfo> getSession(const std::string& vehicle_id);
  std::vector<SessionInfo> listSessions();
  // Flushes and finishes the smoother, then removes the session (its
  // trajectories stay queryable for retention_s).
  Outcome<SessionInfo> deleteSession(const std::string& vehicle_id);

  using IngestCallback = std::function<void(const Outcome<IngestAck>&)>;
  // Validates, then queues on the session's worker; `done` runs on that worker
  // (or inline for errors found before queueing). Stamps receive times if unset.
  void ingestAsync(const std::string& vehicle_id, IngestBatch batch, IngestCallback done) {
    ingestImpl(vehicle_id, std::move(batch), std::move(done), /*allow_inline=*/false);
  }
  // Waits. A batch that will not run the smoother, for a session with nothing
  // queued, runs on the calling thread (WorkerPool::runInline).
  Outcome<IngestAck> ingest(const std::string& vehicle_id, IngestBatch batch);

  Outcome<EstimateOut> estimate(const std::string& vehicle_id, std::optional<TimeNs> t_ns);
  // An open session's, else a deleted / idle-closed one's within retention_s
  // (one recovered from the store is replayed on the calling thread by the
  // first query that asks for it).
  Outcome<std::vector<EstimateOut>> trajectory(const std::string& vehicle_id, TrajectoryKind kind,
                                               TimeNs from_ns, TimeNs to_ns);

  // Checks a batch's shape and values (413 too many samples, 422 NaN / time
  // going backwards / sigma <= 0 / seq 0). Public for the adapters' fuzz tests.
  std::optional<ServiceError> validateBatch(const IngestBatch& batch) const;
  static bool validVehicleId(const std::string& id);

  bool ready() const { return !notReadyReason(); }
  // Why /readyz answers 503: shutting down, or the store's ownership lease is
  // lost or overdue (SessionStore::notReadyReason); none when ready.
  std::optional<std::string> notReadyReason() const;
  std::string metricsText() const;
  Metrics& metrics() { return metrics_; }
  const ServerConfig& config() const { return config_; }
  // What the session store wrote since open; none without a store.
  std::optional<SessionStore::Counters> storeCounters() const {
    if (!store_) return std::nullopt;
    return store_->counters();
  }
  Logger* logger() { return logger_; }
  // Stops accepting (503), finishes every session, drains the workers. Idempotent.
  void shutdown();

 private:
  void ingestImpl(const std::string& vehicle_id, IngestBatch batch, IngestCallback done, bool allow_inline);
  std::shared_ptr<Slot> lookup(const std::string& vehicle_id, bool create_if_allowed, ServiceError* err);
  // Shared store: the vehicle's open session claimed from the store and
  // replayed into a new slot here; nullptr with *err (404: none open, 503: a
  // live server owns it or the store failed).
  std::shared_ptr<Slot> claim(const std::string& vehicle_id, ServiceError* err);
  // On the slot's worker, after the store refused a write because another
  // server claimed the session: it leaves this server (nothing is ended).
  void dropTakenOver(const std::shared_ptr<Slot>& slot);
  // Shared store: hands the sessions other servers asked for over to them
  // (each on its worker, after its queued batches), from the reaper.
  void handOverWanted();
  // Runs fn(session) on the slot's worker and waits; 503 if the queue is full.
  template <class R>
  Outcome<R> runOn(const std::shared_ptr<Slot>& slot, std::function<Outcome<R>(Session&)> fn, bool force,
                   TaskCost cost = TaskCost::kCheap);
  void closeSlot(const std::shared_ptr<Slot>& slot, const char* why);
  // Session options and settings validated, the session built (not yet shared).
  Outcome<std::shared_ptr<Slot>> buildSlot(const SessionSpec& spec, std::int64_t created_utc_ns,
                                           EstimatorOptions* options);
  // On the slot's worker, after its session finished: keeps its trajectories
  // for retention_s and marks it ended in the store.
  void retire(Slot& slot, std::int64_t ended_utc_ns);
  void pruneRetained(std::int64_t now_utc_ns);
  // What the store keeps of a session's creation: its effective options and
  // settings (a replay must not depend on the server's defaults at restart).
  static std::string storedSpecJson(const SessionInfo& info);
  static Result<SessionSpec> parseStoredSpec(const std::string& vehicle_id, const std::string& spec_json);
  // An ended session's trajectories, kept for retention_s.
  struct Retained {
    std::int64_t ended_utc_ns = 0;
    std::int64_t store_key = 0;  // the stored session they are rebuilt from when first asked for
    std::mutex mu;               // guards what follows: one rebuild, however many queries wait
    bool built = false;
    std::vector<EstimateOut> realtime, smoothed;
  };
  // Keeps an ended session's trajectories (if retention_s > 0), the newest of a
  // vehicle; bounded like the open sessions, the oldest ended go first.
  void keepRetained(const std::string& vehicle_id, std::shared_ptr<Retained> r);
  // Builds r's trajectories from the store (r.mu held); an error for the query.
  std::optional<ServiceError> rebuildRetained(const std::string& vehicle_id, Retained& r);
  // A stored session replayed, batch by batch in arrival order, into a new slot
  // (not yet shared); adds the batches replayed to *batches.
  Outcome<std::shared_ptr<Slot>> replayStored(const StoredSession& stored, std::size_t* batches);
  void reaperLoop();
  void log(LogLevel l, const std::string& event, const std::string& vehicle_id,
           std::initializer_list<std::pair<const char*, nlohmann::json>> fields = {});

  ServerConfig config_;
  Logger* logger_;
  Metrics metrics_;
  SessionManager sessions_;
  WorkerPool pool_;
  std::unique_ptr<SessionStore> store_;  // nullptr = memory only
  std::shared_ptr<TrajectoryBudget> trajectory_budget_;  // shared with the sessions (they may outlive their map entry)
  std::mutex create_mu_;  // createSession: one at a time from its existence check to its insert
  std::atomic<bool> ready_{true};
  std::mutex reaper_mu_;
  std::condition_variable reaper_cv_;
  bool stopping_ = false;
  std::mutex retained_mu_;
  std::map<std::string, std::shared_ptr<Retained>> retained_;  // ended sessions by vehicle id
  std::thread reaper_;
};

}  // namespace rtfgo::server

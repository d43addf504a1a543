// PostgresStore: the SessionStore in a PostgreSQL database through libpq's C
// API, for servers that share one durable store (issue 16). Selected by
// `rtfgo-server --store postgres://...`; SqliteStore stays the embedded default.
//
// Schema: versioned (table schema_version), migrations an ordered list in
// postgres_store.cc applied on open in one transaction under an advisory
// lock (two servers starting at once do not both migrate); re-opening an
// up-to-date database changes nothing, a database of a newer schema than this
// server knows is refused (FailedPrecondition) rather than misread.
//
// Writes: batches are group-committed like SqliteStore's - appendBatch calls
// that arrive while a commit is under way go into the next transaction
// together, one COMMIT (one WAL flush, synchronous_commit as the database is
// configured) for all of them. The other calls run one transaction each on a
// connection of the pool (server/postgres_pool.h), so a load or a prune does
// not wait behind the batch log.
//
// Failures: every libpq result is checked; a lost connection (database down
// or restarted) gives a non-Ok Status (the service answers 503 with
// Retry-After), never an exception or an exit, and the next call connects
// again by itself. A statement is retried on a new connection only when its
// BEGIN failed on a connection that had sat idle (nothing of ours ran); a
// COMMIT whose answer is lost is reported as a failure although it may have
// been applied: the client then retries the batch and the replay's
// idempotency check (same seq, same digest) applies it once.
//
// Ownership: several servers share one database, each owning its own open
// sessions (a shard behind a hashing load balancer, deploy/nginx/rtfgo.conf).
// Two levels, both fenced:
// - the server's lease (table leases, one row per owner id: expiry on the
//   database's clock, a token incremented at every acquisition). open()
//   acquires it, a thread renews it every lease_ttl_s / 3, the destructor
//   releases it. A server started again under its id takes the row over at
//   once and so fences off the old process, if it still runs;
// - each open session's owner (sessions.owner, sessions.owner_token): the
//   server and lease token that created or last claimed it. A session whose
//   owner's lease expired, was released or re-acquired (a restart) is free:
//   claimOpenSession() makes it this server's under its row lock. A claim
//   that finds the owner alive marks the session wanted (sessions.wanted_by):
//   the vehicle is routed to the claimant now (a shard back after a crash),
//   and the owner hands it over (wantedElsewhere, releaseSession) once its
//   queued writes are done, so the claimant's retry takes it.
// Every write transaction locks this server's lease row and the rows of the
// sessions it writes (FOR SHARE) and checks that they still carry this
// server's token: a server that
// was paused or cut off past its lease and whose sessions were claimed
// meanwhile cannot write to them afterwards, however late its statements
// arrive - the claim's row lock waits for the write transactions holding the
// row, and those that come later find the new owner and are refused
// (FailedPrecondition, "owned by"). Reads do not check ownership.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "server/postgres_pool.h"
#include "server/session_store.h"

namespace rtfgo::server {

class PostgresStore final : public SessionStore {
 public:
  // The schema version this server writes (the last migration's number).
  static int schemaVersion();

  // Connects once (an error names the database), applies the migrations,
  // acquires the lease (FailedPrecondition naming the holder if it stays held).
  static Result<std::unique_ptr<PostgresStore>> open(const PostgresStoreOptions& options);
  ~PostgresStore() override;
  PostgresStore(const PostgresStore&) = delete;
  PostgresStore& operator=(const PostgresStore&) = delete;

  Result<std::int64_t> createSession(const std::string& vehicle_id, const std::string& spec_json,
                                     std::int64_t created_utc_ns) override;
  Status appendBatch(std::int64_t key, const StoredBatch& batch) override;
  Status markEnded(std::int64_t key, std::int64_t ended_utc_ns) override;
  Status eraseSession(std::int64_t key) override;
  Result<std::vector<StoredSession>> loadAll() override;
  Result<StoredSession> loadSession(std::int64_t key) override;
  Result<std::size_t> pruneEndedBefore(std::int64_t cutoff_utc_ns) override;
  Counters counters() const override;
  bool shared() const override { return true; }
  Result<StoredSession> claimOpenSession(const std::string& vehicle_id) override;
  std::optional<std::string> notReadyReason() const override;
  Result<std::vector<std::int64_t>> wantedElsewhere() override;
  Status releaseSession(std::int64_t key) override;

  // "host=... port=... dbname=... user=..." (no password), for the logs.
  const std::string& where() const { return pool_->where(); }
  std::size_t connectsMade() const { return pool_->connectsMade(); }
  const std::string& ownerId() const { return owner_id_; }
  // This store's fencing token (1 for the first owner, +1 at every takeover).
  std::int64_t leaseToken() const { return token_; }
  // False once a write or a renewal found this server's lease taken over
  // (another process under its owner id): every write is refused from then
  // on (a new store must be opened to own sessions again).
  bool leaseHeld() const { return !lost_; }

 private:
  struct PendingAppend {
    std::int64_t key;
    const StoredBatch* batch;
    bool done = false;
    Status status;
    Status refused;  // set by commitGroup: not Ok when its session is no longer this server's
  };
  PostgresStore(std::unique_ptr<PgPool> pool, const PostgresStoreOptions& options);
  Status migrate();
  Status acquireLease(double wait_s);
  Status tryAcquireLease(bool* acquired);
  Status renewLease();
  void renewLoop();
  // In a write transaction: locks the lease row, refuses when the token moved on.
  Status checkLease(pg_conn* c);
  // In a write transaction: locks the rows of `keys` and returns those this
  // server owns under its token (a session claimed by another is left out).
  Result<std::vector<std::int64_t>> ownedKeys(pg_conn* c, const std::vector<std::int64_t>& keys);
  // transaction() refused once the lease is lost; checkLease() first, then
  // session `key` checked as owned (none when 0: a create or a prune).
  Status writeTransaction(const char* what, std::int64_t key, const std::function<Status(pg_conn*)>& body);
  // BEGIN; body(conn); COMMIT on a pooled connection; ROLLBACK when body fails.
  Status transaction(const char* what, const std::function<Status(pg_conn*)>& body, bool repeatable_read = false);
  Status commitGroup(const std::vector<PendingAppend*>& group);

  std::unique_ptr<PgPool> pool_;
  std::string owner_id_;
  std::int64_t lease_ttl_ms_;
  std::atomic<std::int64_t> token_{0};
  std::atomic<bool> lost_{false};
  std::atomic<std::int64_t> renewed_mono_ns_{0};  // steady clock of the last acquisition or renewal
  std::thread renewer_;
  std::mutex renew_mu_;
  std::condition_variable renew_cv_;
  bool stopping_ = false;
  mutable std::mutex counters_mu_;
  Counters counters_;
  // Group commit (as in SqliteStore): appends waiting for the next
  // transaction, and whether a caller is committing one now.
  std::mutex queue_mu_;
  std::condition_variable queue_cv_;
  std::vector<PendingAppend*> queue_;
  bool committing_ = false;
};

}  // namespace rtfgo::server

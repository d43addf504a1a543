// SessionStore: where the service keeps what it acknowledged, so a restart
// (crash, kill -9, power loss within the fsync policy) loses nothing it
// answered for. The service writes a session when it creates it and every
// accepted batch BEFORE its acknowledgement is sent; on start it reads the
// open sessions back and replays their batches, in their original order,
// through the deterministic estimator (server/service_recovery.cc). An ended
// session's batches are read and replayed only when its trajectory is first
// asked for: start-up time does not grow with the ended sessions retained.
//
// Only the inputs are stored, not the estimates: the replay rebuilds the
// smoother, the reorder window, the idempotency cache and both trajectories
// exactly, and one representation cannot disagree with another.
//
// One backend per file: server/sqlite_store.h (embedded, one file per data
// dir); a server-grade one (PostgreSQL) implements the same interface.
// Implementations are thread-safe (workers of every shard append at once) and
// report failures as Status, never by throwing or exiting.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "rtfgo/status.h"

namespace rtfgo::server {

// One accepted batch as stored: arrival order is the order of the rows.
struct StoredBatch {
  std::uint64_t seq = 0;
  std::int64_t receive_utc_ns = 0;
  std::string payload;  // server/batch_codec.h
};

struct StoredSession {
  std::int64_t key = 0;               // the store's id of this session (a vehicle id may recur)
  std::string vehicle_id;
  std::string spec_json;              // effective options and settings (server/service_recovery.cc)
  std::int64_t created_utc_ns = 0;
  std::optional<std::int64_t> ended_utc_ns;  // deleted or idle-closed at (UTC ns); none = open
  std::vector<StoredBatch> batches;   // arrival order
};

class SessionStore {
 public:
  virtual ~SessionStore() = default;

  // Returns the new session's key (> 0).
  virtual Result<std::int64_t> createSession(const std::string& vehicle_id, const std::string& spec_json,
                                             std::int64_t created_utc_ns) = 0;
  // Durable (per the backend's fsync policy) when it returns Ok.
  virtual Status appendBatch(std::int64_t key, const StoredBatch& batch) = 0;
  // The session was deleted or closed: kept until pruned by retention.
  virtual Status markEnded(std::int64_t key, std::int64_t ended_utc_ns) = 0;
  // Removes a session and its batches at once (a create that did not happen).
  virtual Status eraseSession(std::int64_t key) = 0;
  // Every stored session in creation order: an open one with its batches, an
  // ended one without them (loadSession has them).
  virtual Result<std::vector<StoredSession>> loadAll() = 0;
  // One session with its batches; kNotFound if there is none (pruned, erased).
  virtual Result<StoredSession> loadSession(std::int64_t key) = 0;
  // Removes the sessions that ended before cutoff_utc_ns; returns how many.
  virtual Result<std::size_t> pruneEndedBefore(std::int64_t cutoff_utc_ns) = 0;

  // Shared stores (several servers on one database: PostgresStore) give every
  // open session one owning server: the one that created it or claimed it
  // last. A server serves only the sessions it owns and claims the others on
  // their first request (the service then replays them). False (SqliteStore):
  // this server owns every session of the store and replays them all at start.
  virtual bool shared() const { return false; }
  // Shared stores: the vehicle's open session with its batches, made this
  // server's - fenced, so the previous owner's writes to it are refused from
  // then on. kNotFound: the vehicle has no open session; kFailedPrecondition:
  // a live server owns it (the message names it). Not shared: kNotFound.
  virtual Result<StoredSession> claimOpenSession(const std::string& vehicle_id) {
    return Status(StatusCode::kNotFound, "no open session of '" + vehicle_id + "' to claim");
  }
  // Shared stores: this server's open sessions that another server asked
  // for (its claim found them owned here: the vehicle is now routed there),
  // to be handed over with releaseSession. Not shared: none.
  virtual Result<std::vector<std::int64_t>> wantedElsewhere() { return std::vector<std::int64_t>(); }
  // Shared stores: gives up this server's ownership of an open session (the
  // next claim by any server takes it at once). Not shared: nothing to do.
  virtual Status releaseSession(std::int64_t /*key*/) { return Status::Ok(); }
  // Why this server must not serve now (its ownership lease lost or not
  // renewed in time); none when it may.
  virtual std::optional<std::string> notReadyReason() const { return std::nullopt; }

  // Totals since open (for the durability cost figures and /metrics).
  struct Counters {
    std::uint64_t batches_written = 0;
    std::uint64_t bytes_written = 0;  // payload bytes
    std::uint64_t commits = 0;
  };
  virtual Counters counters() const = 0;
};

}  // namespace rtfgo::server

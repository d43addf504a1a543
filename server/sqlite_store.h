// SqliteStore: the SessionStore in one SQLite file, DIR/sessions.db, in WAL
// mode through SQLite's C API (prepared statements, one connection behind a
// mutex). Batches are group-committed: appendBatch calls that arrive while a
// commit is under way wait and go into the next transaction together, so one
// fsync serves every worker that was waiting: with one fsync per batch the
// disk's fsync latency alone would bound the batches per second of the whole
// server (docs/server.md, Durability, has the figures). Each member succeeds
// or fails on its own: one the database refuses does not fail the others.
//
// Fsync policy (`synchronous`):
//  * kFull (default): every commit is fsynced before it returns - an
//    acknowledged batch survives a process crash and a power loss.
//  * kNormal: the WAL is fsynced only at checkpoints - a process crash (kill
//    -9, abort) still loses nothing (the WAL is in the OS's page cache), a
//    power loss or kernel crash may lose the last transactions before it.
//
// The file is opened in exclusive locking mode: a second server on the same
// data dir is refused at open ("database is locked") instead of interleaving
// its writes; the OS drops the lock when the holder dies (kill -9 included).
#pragma once

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "server/session_store.h"

struct sqlite3;
struct sqlite3_stmt;

namespace rtfgo::server {

struct SqliteStoreOptions {
  enum class Sync { kFull, kNormal };
  Sync synchronous = Sync::kFull;
  double busy_timeout_s = 2.0;  // waits for a lock held by another connection, s

  Status validate() const;
};

// "full" / "normal" (case as written) -> Sync; anything else an error.
Result<SqliteStoreOptions::Sync> parseSqliteSync(const std::string& name);

class SqliteStore final : public SessionStore {
 public:
  // Creates DIR (one level) and DIR/sessions.db if missing. Errors name the
  // path: a parent that does not exist, a file that is not a database, a
  // database locked by another server.
  static Result<std::unique_ptr<SqliteStore>> open(const std::string& dir, const SqliteStoreOptions& options = {});
  ~SqliteStore() override;
  SqliteStore(const SqliteStore&) = delete;
  SqliteStore& operator=(const SqliteStore&) = delete;

  Result<std::int64_t> createSession(const std::string& vehicle_id, const std::string& spec_json,
                                     std::int64_t created_utc_ns) override;
  Status appendBatch(std::int64_t key, const StoredBatch& batch) override;
  Status markEnded(std::int64_t key, std::int64_t ended_utc_ns) override;
  Status eraseSession(std::int64_t key) override;
  Result<std::vector<StoredSession>> loadAll() override;
  Result<StoredSession> loadSession(std::int64_t key) override;
  Result<std::size_t> pruneEndedBefore(std::int64_t cutoff_utc_ns) override;
  Counters counters() const override;

  const std::string& path() const { return path_; }

 private:
  // Test seam (tests/server_store_test.cc): holds a group commit open, makes it
  // fail, or narrows what a statement can bind; unset in the server.
  friend class SqliteStoreTestPeer;
  struct TestHooks {
    std::function<void()> queued;                        // an append joined the queue (queue_mu_ held)
    std::function<void(std::size_t members)> in_commit;  // a group's transaction has begun (mu_ held)
  };
  void limitValueBytesForTest(int bytes);

  struct Statements;
  struct PendingAppend {
    std::int64_t key;
    const StoredBatch* batch;
    bool done = false;
    Status status;  // its outcome, set by the commit of its group
  };
  SqliteStore(std::string path, sqlite3* db);
  // Takes the queue as one group and commits it (queue_mu_ held on entry and
  // on return, released meanwhile); never throws.
  void leadGroup(std::unique_lock<std::mutex>& lock);
  // One transaction for the group; every member gets its outcome. May throw
  // (out of memory): leadGroup answers the group then.
  void commitGroup(const std::vector<PendingAppend*>& group);
  void failGroup(const std::vector<PendingAppend*>& group, const char* what) noexcept;
  Status insertBatch(const PendingAppend& p);  // one member's INSERT (mu_ held, in a transaction)
  Status init(const SqliteStoreOptions& options);
  Status error(const std::string& what) const;  // the connection's last error, naming the file
  Status exec(const char* sql);
  // Ok for SQLITE_OK, else an error naming the statement and the parameter.
  Status bindError(int rc, const char* statement, const char* parameter) const;

  std::string path_;
  sqlite3* db_ = nullptr;
  std::unique_ptr<Statements> st_;
  mutable std::mutex mu_;  // one statement at a time on the connection
  Counters counters_;
  // Group commit: appends waiting for the next transaction, and whether a
  // caller is committing one now (it takes the whole queue when it starts).
  std::mutex queue_mu_;
  std::condition_variable queue_cv_;
  std::vector<PendingAppend*> queue_;
  bool committing_ = false;
  TestHooks hooks_;
};

}  // namespace rtfgo::server

#include "server/sqlite_store.h"

#include <sqlite3.h>
#include <sys/stat.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <map>

namespace rtfgo::server {

namespace {

// Bumped when the tables change; an older file is refused rather than misread.
constexpr int kSchemaVersion = 1;

const char* kSchema = R"sql(
CREATE TABLE IF NOT EXISTS sessions (
  key INTEGER PRIMARY KEY AUTOINCREMENT,
  vehicle_id TEXT NOT NULL,
  spec_json TEXT NOT NULL,
  created_utc_ns INTEGER NOT NULL,
  ended_utc_ns INTEGER
);
CREATE TABLE IF NOT EXISTS batches (
  session_key INTEGER NOT NULL REFERENCES sessions(key) ON DELETE CASCADE,
  seq INTEGER NOT NULL,
  receive_utc_ns INTEGER NOT NULL,
  payload BLOB NOT NULL
);
CREATE INDEX IF NOT EXISTS batches_by_session ON batches(session_key);
CREATE INDEX IF NOT EXISTS sessions_by_end ON sessions(ended_utc_ns);
)sql";

// seq is a uint64 (up to 2^64-1); SQLite integers are int64: stored bit for bit.
sqlite3_int64 toDb(std::uint64_t v) {
  sqlite3_int64 out = 0;
  std::memcpy(&out, &v, sizeof out);
  return out;
}
std::uint64_t fromDb(sqlite3_int64 v) {
  std::uint64_t out = 0;
  std::memcpy(&out, &v, sizeof out);
  return out;
}

// A TEXT column as a string; NULL (out of memory while converting) as empty.
std::string columnText(sqlite3_stmt* s, int col) {
  const unsigned char* t = sqlite3_column_text(s, col);
  return t != nullptr
             ? std::string(reinterpret_cast<const char*>(t), static_cast<std::size_t>(sqlite3_column_bytes(s, col)))
             : std::string();
}

// The sessions row the statement is on (columns key, vehicle_id, spec_json,
// created_utc_ns, ended_utc_ns).
StoredSession sessionRow(sqlite3_stmt* s) {
  StoredSession ss;
  ss.key = sqlite3_column_int64(s, 0);
  ss.vehicle_id = columnText(s, 1);
  ss.spec_json = columnText(s, 2);
  ss.created_utc_ns = sqlite3_column_int64(s, 3);
  if (sqlite3_column_type(s, 4) != SQLITE_NULL) ss.ended_utc_ns = sqlite3_column_int64(s, 4);
  return ss;
}

// The batch the statement is on, its columns seq, receive_utc_ns, payload from `first`.
StoredBatch batchRow(sqlite3_stmt* s, int first) {
  StoredBatch b;
  b.seq = fromDb(sqlite3_column_int64(s, first));
  b.receive_utc_ns = sqlite3_column_int64(s, first + 1);
  const void* blob = sqlite3_column_blob(s, first + 2);
  if (blob != nullptr) {
    b.payload.assign(static_cast<const char*>(blob), static_cast<std::size_t>(sqlite3_column_bytes(s, first + 2)));
  }
  return b;
}

// Resets a prepared statement whatever way the scope is left.
struct Reset {
  sqlite3_stmt* s;
  ~Reset() {
    sqlite3_reset(s);
    sqlite3_clear_bindings(s);
  }
};

// Rolls back a transaction begun and not committed, whatever way the scope is
// left (an error, an exception); the next BEGIN would fail inside it.
struct Transaction {
  sqlite3* db;
  bool open = true;
  ~Transaction() {
    if (open) (void)sqlite3_exec(db, "ROLLBACK;", nullptr, nullptr, nullptr);
  }
};

}  // namespace

struct SqliteStore::Statements {
  sqlite3_stmt* create = nullptr;
  sqlite3_stmt* append = nullptr;
  sqlite3_stmt* end = nullptr;
  sqlite3_stmt* erase = nullptr;
  sqlite3_stmt* sessions = nullptr;
  sqlite3_stmt* open_batches = nullptr;
  sqlite3_stmt* session = nullptr;
  sqlite3_stmt* session_batches = nullptr;
  sqlite3_stmt* prune = nullptr;
  ~Statements() {
    for (sqlite3_stmt* s : {create, append, end, erase, sessions, open_batches, session, session_batches, prune}) {
      sqlite3_finalize(s);
    }
  }
};

Status SqliteStoreOptions::validate() const {
  if (!(busy_timeout_s >= 0.0 && busy_timeout_s <= 600.0)) {
    return Status(StatusCode::kInvalidArgument, "busy_timeout_s must be in [0, 600] s");
  }
  return Status::Ok();
}

Result<SqliteStoreOptions::Sync> parseSqliteSync(const std::string& name) {
  if (name == "full") return SqliteStoreOptions::Sync::kFull;
  if (name == "normal") return SqliteStoreOptions::Sync::kNormal;
  return Status(StatusCode::kInvalidArgument, "store_synchronous must be \"full\" or \"normal\", not \"" + name + "\"");
}

SqliteStore::SqliteStore(std::string path, sqlite3* db)
    : path_(std::move(path)), db_(db), st_(std::make_unique<Statements>()) {}

SqliteStore::~SqliteStore() {
  st_.reset();  // statements before the connection
  sqlite3_close(db_);
}

Status SqliteStore::error(const std::string& what) const {
  return Status(StatusCode::kIoError, "session store " + path_ + ": " + what + ": " + sqlite3_errmsg(db_));
}

Status SqliteStore::bindError(int rc, const char* statement, const char* parameter) const {
  if (rc == SQLITE_OK) return Status::Ok();
  // Too big is the value's fault (beyond SQLite's length limit); anything else
  // (a misuse, out of memory) is ours.
  const StatusCode code = rc == SQLITE_TOOBIG ? StatusCode::kInvalidArgument : StatusCode::kInternal;
  return Status(code,
                "session store " + path_ + ": " + statement + ": cannot bind " + parameter + ": " + sqlite3_errstr(rc));
}

Status SqliteStore::exec(const char* sql) {
  char* msg = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &msg) == SQLITE_OK) return Status::Ok();
  const std::string m = msg != nullptr ? msg : sqlite3_errmsg(db_);
  sqlite3_free(msg);
  return Status(StatusCode::kIoError, "session store " + path_ + ": " + m);
}

Result<std::unique_ptr<SqliteStore>> SqliteStore::open(const std::string& dir, const SqliteStoreOptions& options) {
  if (Status v = options.validate(); !v.ok()) return v;
  if (dir.empty()) return Status(StatusCode::kInvalidArgument, "session store: empty data dir");
  if (::mkdir(dir.c_str(), 0755) != 0 && errno != EEXIST) {
    return Status(StatusCode::kIoError, "session store: cannot create data dir " + dir + ": " + std::strerror(errno));
  }
  struct stat st {};
  if (::stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) {
    return Status(StatusCode::kIoError, "session store: " + dir + " is not a directory");
  }
  const std::string path = dir + "/sessions.db";
  sqlite3* db = nullptr;
  const int rc = sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX,
                                 nullptr);
  std::unique_ptr<SqliteStore> store(new SqliteStore(path, db));  // closes db on every path below
  if (rc != SQLITE_OK) return store->error("cannot open");
  if (Status s = store->init(options); !s.ok()) return s;
  return store;
}

Status SqliteStore::init(const SqliteStoreOptions& options) {
  sqlite3_extended_result_codes(db_, 1);
  sqlite3_busy_timeout(db_, static_cast<int>(std::lround(options.busy_timeout_s * 1000.0)));
  // The first statement reads the header: a file that is not a database fails here.
  if (Status s = exec("PRAGMA locking_mode=EXCLUSIVE; PRAGMA journal_mode=WAL;"); !s.ok()) return s;
  const char* sync = options.synchronous == SqliteStoreOptions::Sync::kFull ? "PRAGMA synchronous=FULL;"
                                                                            : "PRAGMA synchronous=NORMAL;";
  if (Status s = exec(sync); !s.ok()) return s;
  if (Status s = exec("PRAGMA foreign_keys=ON;"); !s.ok()) return s;
  // A write takes the exclusive lock now: a second server fails at open, not at its first batch.
  if (Status s = exec("BEGIN IMMEDIATE;"); !s.ok()) return s;
  if (Status s = exec(kSchema); !s.ok()) {
    (void)exec("ROLLBACK;");
    return s;
  }
  int version = 0;
  {
    sqlite3_stmt* v = nullptr;
    if (sqlite3_prepare_v2(db_, "PRAGMA user_version;", -1, &v, nullptr) != SQLITE_OK) return error("schema");
    if (sqlite3_step(v) == SQLITE_ROW) version = sqlite3_column_int(v, 0);
    sqlite3_finalize(v);
  }
  if (version == 0) {
    const std::string set = "PRAGMA user_version=" + std::to_string(kSchemaVersion) + ";";
    if (Status s = exec(set.c_str()); !s.ok()) return s;
  } else if (version != kSchemaVersion) {
    (void)exec("ROLLBACK;");
    return Status(StatusCode::kFailedPrecondition, "session store " + path_ + ": schema version " +
                                                       std::to_string(version) + ", this server reads " +
                                                       std::to_string(kSchemaVersion));
  }
  if (Status s = exec("COMMIT;"); !s.ok()) return s;

  const std::pair<sqlite3_stmt**, const char*> sql[] = {
      {&st_->create, "INSERT INTO sessions(vehicle_id, spec_json, created_utc_ns) VALUES(?1, ?2, ?3)"},
      {&st_->append, "INSERT INTO batches(session_key, seq, receive_utc_ns, payload) VALUES(?1, ?2, ?3, ?4)"},
      {&st_->end, "UPDATE sessions SET ended_utc_ns = ?2 WHERE key = ?1"},
      {&st_->erase, "DELETE FROM sessions WHERE key = ?1"},
      {&st_->sessions, "SELECT key, vehicle_id, spec_json, created_utc_ns, ended_utc_ns FROM sessions ORDER BY key"},
      // An ended session's batches are read when its trajectory is asked for (loadSession).
      {&st_->open_batches,
       "SELECT b.session_key, b.seq, b.receive_utc_ns, b.payload FROM batches b JOIN sessions s ON s.key = "
       "b.session_key WHERE s.ended_utc_ns IS NULL ORDER BY b.rowid"},
      {&st_->session, "SELECT key, vehicle_id, spec_json, created_utc_ns, ended_utc_ns FROM sessions WHERE key = ?1"},
      {&st_->session_batches, "SELECT seq, receive_utc_ns, payload FROM batches WHERE session_key = ?1 ORDER BY rowid"},
      {&st_->prune, "DELETE FROM sessions WHERE ended_utc_ns IS NOT NULL AND ended_utc_ns < ?1"},
  };
  for (const auto& [stmt, text] : sql) {
    if (sqlite3_prepare_v3(db_, text, -1, SQLITE_PREPARE_PERSISTENT, stmt, nullptr) != SQLITE_OK) {
      return error("prepare");
    }
  }
  return Status::Ok();
}

Result<std::int64_t> SqliteStore::createSession(const std::string& vehicle_id, const std::string& spec_json,
                                                std::int64_t created_utc_ns) {
  std::lock_guard<std::mutex> lock(mu_);
  sqlite3_stmt* s = st_->create;
  Reset reset{s};
  const char* what = "create session";
  if (Status b = bindError(sqlite3_bind_text64(s, 1, vehicle_id.data(), vehicle_id.size(), SQLITE_STATIC, SQLITE_UTF8),
                           what, "vehicle_id");
      !b.ok()) {
    return b;
  }
  if (Status b = bindError(sqlite3_bind_text64(s, 2, spec_json.data(), spec_json.size(), SQLITE_STATIC, SQLITE_UTF8),
                           what, "spec_json");
      !b.ok()) {
    return b;
  }
  if (Status b = bindError(sqlite3_bind_int64(s, 3, created_utc_ns), what, "created_utc_ns"); !b.ok()) return b;
  if (sqlite3_step(s) != SQLITE_DONE) return error(what);
  ++counters_.commits;
  return static_cast<std::int64_t>(sqlite3_last_insert_rowid(db_));
}

Status SqliteStore::appendBatch(std::int64_t key, const StoredBatch& batch) {
  // Refused unless a commit says otherwise: a member whose commit never ends
  // (it threw) is answered with this.
  PendingAppend me{key, &batch, false,
                   Status(StatusCode::kInternal, "session store " + path_ + ": append batch: not committed")};
  std::unique_lock<std::mutex> lock(queue_mu_);
  queue_.push_back(&me);
  if (hooks_.queued) hooks_.queued();
  // Leader / followers: whoever finds no commit running commits everything
  // queued (its own append included); the others wait for that, or lead the next.
  while (!me.done) {
    if (committing_) {
      queue_cv_.wait(lock);
      continue;
    }
    leadGroup(lock);
  }
  return me.status;
}

void SqliteStore::leadGroup(std::unique_lock<std::mutex>& lock) {
  committing_ = true;
  std::vector<PendingAppend*> group;
  group.swap(queue_);
  // However the commit ends, an exception included: every member is answered
  // and woken, and the next leader may start (else every later append waits
  // for a commit that never finishes).
  struct Release {
    SqliteStore& store;
    const std::vector<PendingAppend*>& group;
    std::unique_lock<std::mutex>& lock;
    ~Release() {
      if (!lock.owns_lock()) lock.lock();
      for (PendingAppend* p : group) p->done = true;
      store.committing_ = false;
      store.queue_cv_.notify_all();
    }
  } release{*this, group, lock};
  lock.unlock();
  try {
    commitGroup(group);
  } catch (const std::exception& e) {
    failGroup(group, e.what());
  } catch (...) {
    failGroup(group, "unknown exception");
  }
}

void SqliteStore::failGroup(const std::vector<PendingAppend*>& group, const char* what) noexcept {
  try {
    const Status s(StatusCode::kInternal, "session store " + path_ + ": append batch: " + what);
    for (PendingAppend* p : group) p->status = s;
  } catch (...) {
    // Out of memory again: the members keep the "not committed" they started with.
  }
}

void SqliteStore::commitGroup(const std::vector<PendingAppend*>& group) {
  std::lock_guard<std::mutex> lock(mu_);
  // Each member is one INSERT: one the database refuses (a session key that
  // does not exist, say) has only its own statement undone and is refused
  // alone; the others commit. An error that ends the whole transaction (I/O,
  // disk full: SQLite rolls it back) refuses the member that met it and the
  // rest are tried again in a new transaction - bounded, as the group shrinks
  // by one each time.
  std::vector<PendingAppend*> members = group;
  for (;;) {
    if (Status s = exec("BEGIN IMMEDIATE;"); !s.ok()) {
      for (PendingAppend* p : members) p->status = s;
      return;
    }
    Transaction tx{db_};
    if (hooks_.in_commit) hooks_.in_commit(members.size());
    std::size_t bytes = 0;
    bool transaction_lost = false;
    for (auto it = members.begin(); it != members.end();) {
      Status s = insertBatch(**it);
      if (s.ok()) {
        bytes += (*it)->batch->payload.size();
        ++it;
        continue;
      }
      (*it)->status = std::move(s);
      it = members.erase(it);
      if (sqlite3_get_autocommit(db_) != 0) {
        transaction_lost = true;
        break;
      }
    }
    if (transaction_lost) {
      tx.open = false;
      continue;
    }
    // Fsynced before it returns under synchronous=FULL.
    if (Status s = exec("COMMIT;"); !s.ok()) {
      for (PendingAppend* p : members) p->status = s;
      return;
    }
    tx.open = false;
    for (PendingAppend* p : members) p->status = Status::Ok();
    counters_.batches_written += members.size();
    counters_.bytes_written += bytes;
    ++counters_.commits;
    return;
  }
}

Status SqliteStore::insertBatch(const PendingAppend& p) {
  sqlite3_stmt* s = st_->append;
  Reset reset{s};
  const char* what = "append batch";
  if (Status b = bindError(sqlite3_bind_int64(s, 1, p.key), what, "session_key"); !b.ok()) return b;
  if (Status b = bindError(sqlite3_bind_int64(s, 2, toDb(p.batch->seq)), what, "seq"); !b.ok()) return b;
  if (Status b = bindError(sqlite3_bind_int64(s, 3, p.batch->receive_utc_ns), what, "receive_utc_ns"); !b.ok()) {
    return b;
  }
  const std::string& payload = p.batch->payload;
  if (Status b = bindError(sqlite3_bind_blob64(s, 4, payload.data(), payload.size(), SQLITE_STATIC), what, "payload");
      !b.ok()) {
    return b;
  }
  if (sqlite3_step(s) != SQLITE_DONE) return error(what);
  return Status::Ok();
}

Status SqliteStore::markEnded(std::int64_t key, std::int64_t ended_utc_ns) {
  std::lock_guard<std::mutex> lock(mu_);
  sqlite3_stmt* s = st_->end;
  Reset reset{s};
  const char* what = "mark session ended";
  if (Status b = bindError(sqlite3_bind_int64(s, 1, key), what, "key"); !b.ok()) return b;
  if (Status b = bindError(sqlite3_bind_int64(s, 2, ended_utc_ns), what, "ended_utc_ns"); !b.ok()) return b;
  if (sqlite3_step(s) != SQLITE_DONE) return error(what);
  ++counters_.commits;
  return Status::Ok();
}

Status SqliteStore::eraseSession(std::int64_t key) {
  std::lock_guard<std::mutex> lock(mu_);
  sqlite3_stmt* s = st_->erase;
  Reset reset{s};
  if (Status b = bindError(sqlite3_bind_int64(s, 1, key), "erase session", "key"); !b.ok()) return b;
  if (sqlite3_step(s) != SQLITE_DONE) return error("erase session");  // batches: ON DELETE CASCADE
  ++counters_.commits;
  return Status::Ok();
}

Result<std::vector<StoredSession>> SqliteStore::loadAll() {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<StoredSession> out;
  std::map<std::int64_t, std::size_t> index;  // key -> position in out
  {
    sqlite3_stmt* s = st_->sessions;
    Reset reset{s};
    int rc = 0;
    while ((rc = sqlite3_step(s)) == SQLITE_ROW) {
      StoredSession ss = sessionRow(s);
      index[ss.key] = out.size();
      out.push_back(std::move(ss));
    }
    if (rc != SQLITE_DONE) return error("load sessions");
  }
  sqlite3_stmt* s = st_->open_batches;
  Reset reset{s};
  int rc = 0;
  while ((rc = sqlite3_step(s)) == SQLITE_ROW) {
    const auto it = index.find(sqlite3_column_int64(s, 0));
    if (it == index.end()) continue;  // cannot happen with foreign keys on; tolerated
    out[it->second].batches.push_back(batchRow(s, 1));
  }
  if (rc != SQLITE_DONE) return error("load batches");
  return out;
}

Result<StoredSession> SqliteStore::loadSession(std::int64_t key) {
  std::lock_guard<std::mutex> lock(mu_);
  StoredSession out;
  {
    sqlite3_stmt* s = st_->session;
    Reset reset{s};
    if (Status b = bindError(sqlite3_bind_int64(s, 1, key), "load session", "key"); !b.ok()) return b;
    const int rc = sqlite3_step(s);
    if (rc == SQLITE_DONE) {
      return Status(StatusCode::kNotFound, "session store " + path_ + ": no session " + std::to_string(key));
    }
    if (rc != SQLITE_ROW) return error("load session");
    out = sessionRow(s);
  }
  sqlite3_stmt* s = st_->session_batches;
  Reset reset{s};
  if (Status b = bindError(sqlite3_bind_int64(s, 1, key), "load session batches", "key"); !b.ok()) return b;
  int rc = 0;
  while ((rc = sqlite3_step(s)) == SQLITE_ROW) out.batches.push_back(batchRow(s, 0));
  if (rc != SQLITE_DONE) return error("load session batches");
  return out;
}

Result<std::size_t> SqliteStore::pruneEndedBefore(std::int64_t cutoff_utc_ns) {
  std::lock_guard<std::mutex> lock(mu_);
  sqlite3_stmt* s = st_->prune;
  Reset reset{s};
  if (Status b = bindError(sqlite3_bind_int64(s, 1, cutoff_utc_ns), "prune", "cutoff_utc_ns"); !b.ok()) return b;
  if (sqlite3_step(s) != SQLITE_DONE) return error("prune");
  ++counters_.commits;
  return static_cast<std::size_t>(sqlite3_changes(db_));
}

void SqliteStore::limitValueBytesForTest(int bytes) {
  std::lock_guard<std::mutex> lock(mu_);
  sqlite3_limit(db_, SQLITE_LIMIT_LENGTH, bytes);
}

SessionStore::Counters SqliteStore::counters() const {
  std::lock_guard<std::mutex> lock(mu_);
  return counters_;
}

}  // namespace rtfgo::server

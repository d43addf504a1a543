// PgPool: a small pool of libpq connections for PostgresStore
// (server/postgres_store.h). Connections are made lazily, up to pool_size, and
// a broken one (the database was restarted, the network dropped) is closed
// and replaced by a fresh one on the next acquire: nothing here retries a
// statement - that decision (only when nothing of ours can have run) belongs
// to the caller. Every libpq failure comes back as a Status naming the
// database (host, port, dbname, user: never the password).
#pragma once

#include <condition_variable>
#include <cstddef>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "rtfgo/status.h"

struct pg_conn;

namespace rtfgo::server {

struct PostgresStoreOptions {
  // libpq connection string: a URI (postgres://user@host:port/db?sslmode=...,
  // postgresql://...) or key=value pairs (host=/run/postgresql dbname=rtfgo).
  std::string conninfo;
  std::size_t pool_size = 4;  // connections at most, [1, 64]
  // Per connection attempt, s, [1, 600]; libpq counts whole seconds (and at
  // least 2). A value in conninfo itself wins.
  double connect_timeout_s = 5.0;
  // Ownership (issue 16): only the holder of the database's lease writes to
  // it. owner_id names this server ("" = the host name); a server started
  // again under the id that holds the lease takes it over at once (the old
  // process is taken to be gone; if it is not, the new token fences it off),
  // any other id only once the lease has expired. Ids must differ between
  // servers that run at the same time.
  std::string owner_id;
  double lease_ttl_s = 10.0;  // a lease not renewed for this long expires, s, [1, 3600]
  double lease_wait_s = 0.0;  // open() waits this long for another owner's lease to expire, s, [0, 86400]

  Status validate() const;
};

// True for "postgres://..." and "postgresql://..." (the --store values that
// select this backend).
bool isPostgresUri(const std::string& s);
// The URI with its password (user:PASSWORD@ and password=...) as "***", for logs.
std::string redactPostgresUri(const std::string& uri);

class PgPool {
 public:
  // A connection taken from the pool, given back when destroyed.
  class Lease {
   public:
    Lease() = default;
    Lease(Lease&& o) noexcept;
    Lease& operator=(Lease&& o) noexcept;
    Lease(const Lease&) = delete;
    Lease& operator=(const Lease&) = delete;
    ~Lease();

    pg_conn* conn() const { return conn_; }
    // Connected by this acquire (not an idle one that may have gone stale).
    bool fresh() const { return fresh_; }

   private:
    friend class PgPool;
    void release();
    PgPool* pool_ = nullptr;
    pg_conn* conn_ = nullptr;
    bool fresh_ = false;
  };

  // Parses the conninfo (an error names what is wrong); connects nothing yet.
  static Result<std::unique_ptr<PgPool>> create(const PostgresStoreOptions& options);
  ~PgPool();
  PgPool(const PgPool&) = delete;
  PgPool& operator=(const PgPool&) = delete;

  // A live connection: an idle one, else a new one while fewer than
  // pool_size exist, else waits for one to be given back.
  Result<Lease> acquire();
  // Replaces the lease's connection by a new one (the old one is closed).
  Status reconnect(Lease* lease);
  // A statement run on every new connection before its first use (a failure
  // fails the connect). Set before the first acquire.
  void setOnConnect(std::string sql) { on_connect_ = std::move(sql); }

  // "host=... port=... dbname=... user=..." for messages.
  const std::string& where() const { return where_; }
  Status error(const std::string& what, pg_conn* conn) const;  // what + libpq's message
  std::size_t connectsMade() const;                            // successful connects since create

 private:
  explicit PgPool(const PostgresStoreOptions& options, std::string where);
  Result<pg_conn*> connect();
  void giveBack(pg_conn* conn);  // nullptr: the slot is free, the connection gone

  PostgresStoreOptions options_;
  std::string where_;
  std::string on_connect_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::vector<pg_conn*> idle_;
  std::size_t leased_ = 0;  // connections (or connect attempts) out of the pool
  std::size_t connects_ = 0;
};

}  // namespace rtfgo::server

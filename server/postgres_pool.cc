#include "server/postgres_pool.h"

#include <libpq-fe.h>

#include <algorithm>
#include <cmath>
#include <utility>

namespace rtfgo::server {

namespace {

// libpq's messages end in a newline (sometimes two lines): one line for logs.
std::string oneLine(const char* msg) {
  std::string s = msg != nullptr ? msg : "";
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  for (char& c : s) c = c == '\n' ? ' ' : c;
  return s.empty() ? "no message from libpq" : s;
}

}  // namespace

Status PostgresStoreOptions::validate() const {
  auto bad = [](const std::string& m) { return Status(StatusCode::kInvalidArgument, m); };
  if (conninfo.empty()) return bad("postgres store: empty conninfo");
  if (pool_size < 1 || pool_size > 64) return bad("postgres store: pool_size must be in [1, 64]");
  if (!(connect_timeout_s >= 1.0 && connect_timeout_s <= 600.0)) {
    return bad("postgres store: connect_timeout_s must be in [1, 600] s");
  }
  if (!(lease_ttl_s >= 1.0 && lease_ttl_s <= 3600.0)) return bad("postgres store: lease_ttl_s must be in [1, 3600] s");
  if (!(lease_wait_s >= 0.0 && lease_wait_s <= 86400.0)) {
    return bad("postgres store: lease_wait_s must be in [0, 86400] s");
  }
  return Status::Ok();
}

bool isPostgresUri(const std::string& s) { return s.rfind("postgres://", 0) == 0 || s.rfind("postgresql://", 0) == 0; }

std::string redactPostgresUri(const std::string& uri) {
  std::string out = uri;
  const std::size_t scheme = out.find("://");
  if (scheme != std::string::npos) {
    const std::size_t start = scheme + 3;
    const std::size_t end = std::min(out.find_first_of("/?", start), out.size());
    const std::size_t at = out.rfind('@', end - 1);
    if (at != std::string::npos && at >= start && at < end) {
      const std::size_t colon = out.find(':', start);
      if (colon != std::string::npos && colon < at) out.replace(colon + 1, at - colon - 1, "***");
    }
  }
  for (std::size_t p = out.find("password="); p != std::string::npos; p = out.find("password=", p + 1)) {
    const std::size_t v = p + 9;
    const std::size_t e = std::min(out.find_first_of("& ", v), out.size());
    out.replace(v, e - v, "***");
  }
  return out;
}

PgPool::Lease::Lease(Lease&& o) noexcept
    : pool_(std::exchange(o.pool_, nullptr)), conn_(std::exchange(o.conn_, nullptr)), fresh_(o.fresh_) {}

PgPool::Lease& PgPool::Lease::operator=(Lease&& o) noexcept {
  if (this != &o) {
    release();
    pool_ = std::exchange(o.pool_, nullptr);
    conn_ = std::exchange(o.conn_, nullptr);
    fresh_ = o.fresh_;
  }
  return *this;
}

PgPool::Lease::~Lease() { release(); }

void PgPool::Lease::release() {
  if (pool_ == nullptr) return;
  pool_->giveBack(std::exchange(conn_, nullptr));
  pool_ = nullptr;
}

PgPool::PgPool(const PostgresStoreOptions& options, std::string where) : options_(options), where_(std::move(where)) {}

PgPool::~PgPool() {
  for (PGconn* c : idle_) PQfinish(c);
}

Result<std::unique_ptr<PgPool>> PgPool::create(const PostgresStoreOptions& options) {
  if (Status v = options.validate(); !v.ok()) return v;
  char* err = nullptr;
  PQconninfoOption* parsed = PQconninfoParse(options.conninfo.c_str(), &err);
  if (parsed == nullptr) {
    const std::string m = err != nullptr ? oneLine(err) : "out of memory";
    PQfreemem(err);
    // The message may quote the string; it is the operator's own input.
    return Status(StatusCode::kInvalidArgument, "postgres store: bad conninfo: " + m);
  }
  std::string where;
  for (PQconninfoOption* o = parsed; o->keyword != nullptr; ++o) {
    const std::string k = o->keyword;
    if ((k == "host" || k == "hostaddr" || k == "port" || k == "dbname" || k == "user") && o->val != nullptr &&
        o->val[0] != '\0') {
      where += (where.empty() ? "" : " ") + k + "=" + o->val;
    }
  }
  PQconninfoFree(parsed);
  if (where.empty()) where = "libpq defaults";
  return std::unique_ptr<PgPool>(new PgPool(options, where));
}

Status PgPool::error(const std::string& what, PGconn* conn) const {
  return Status(StatusCode::kIoError, "session store postgres (" + where_ + "): " + what + ": " +
                                          oneLine(conn != nullptr ? PQerrorMessage(conn) : "no connection"));
}

Result<PGconn*> PgPool::connect() {
  const std::string timeout = std::to_string(std::lround(std::ceil(options_.connect_timeout_s)));
  // Earlier keywords are overridden by the expanded conninfo: its own
  // connect_timeout or application_name wins.
  const char* keys[] = {"connect_timeout", "application_name", "dbname", nullptr};
  const char* vals[] = {timeout.c_str(), "rtfgo-server", options_.conninfo.c_str(), nullptr};
  PGconn* c = PQconnectdbParams(keys, vals, /*expand_dbname=*/1);
  if (c == nullptr) return Status(StatusCode::kIoError, "session store postgres (" + where_ + "): out of memory");
  if (PQstatus(c) != CONNECTION_OK) {
    const Status s = error("cannot connect", c);
    PQfinish(c);
    return s;
  }
  // NOTICEs ("relation already exists, skipping") would go to stderr, which
  // carries the server's JSON log lines.
  PQsetNoticeProcessor(
      c, [](void*, const char*) {}, nullptr);
  if (!on_connect_.empty()) {
    PGresult* r = PQexec(c, on_connect_.c_str());
    const bool ok = r != nullptr && PQresultStatus(r) == PGRES_COMMAND_OK;
    PQclear(r);
    if (!ok) {
      const Status s = error("connection setup", c);
      PQfinish(c);
      return s;
    }
  }
  std::lock_guard<std::mutex> lock(mu_);
  ++connects_;
  return c;
}

Result<PgPool::Lease> PgPool::acquire() {
  PGconn* c = nullptr;
  {
    std::unique_lock<std::mutex> lock(mu_);
    cv_.wait(lock, [&] { return !idle_.empty() || leased_ + idle_.size() < options_.pool_size; });
    if (!idle_.empty()) {
      c = idle_.back();
      idle_.pop_back();
    }
    ++leased_;
  }
  Lease lease;
  lease.pool_ = this;
  // A connection libpq already knows to be broken is replaced right away; a
  // stale one that looks fine is the caller's to detect (PgPool::reconnect).
  if (c != nullptr && PQstatus(c) == CONNECTION_OK) {
    lease.conn_ = c;
    return lease;
  }
  if (c != nullptr) PQfinish(c);
  Result<PGconn*> fresh = connect();
  if (!fresh.ok()) return fresh.status();  // the lease gives the slot back
  lease.conn_ = fresh.value();
  lease.fresh_ = true;
  return lease;
}

Status PgPool::reconnect(Lease* lease) {
  if (lease->conn_ != nullptr) PQfinish(std::exchange(lease->conn_, nullptr));
  lease->fresh_ = false;
  Result<PGconn*> fresh = connect();
  if (!fresh.ok()) return fresh.status();
  lease->conn_ = fresh.value();
  lease->fresh_ = true;
  return Status::Ok();
}

void PgPool::giveBack(PGconn* conn) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    --leased_;
    // A connection given back in a failed state or mid-transaction (a caller
    // that could not roll back) is not reused.
    if (conn != nullptr && PQstatus(conn) == CONNECTION_OK && PQtransactionStatus(conn) == PQTRANS_IDLE) {
      idle_.push_back(conn);
      conn = nullptr;
    }
  }
  if (conn != nullptr) PQfinish(conn);
  cv_.notify_one();
}

std::size_t PgPool::connectsMade() const {
  std::lock_guard<std::mutex> lock(mu_);
  return connects_;
}

}  // namespace rtfgo::server

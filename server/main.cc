// rtfgo-server: one fixed-lag smoother session per vehicle over HTTP JSON and
// Cyclone DDS. See docs/server.md; `rtfgo-server --help`.
#include <csignal>
#include <cstdio>
#include <cstring>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "server/http_server.h"
#include "server/postgres_store.h"
#include "server/server_config.h"
#include "server/service.h"
#include "server/sqlite_store.h"
#ifdef RTFGO_HAVE_DDS
#include "server/dds_adapter.h"
#endif

namespace {

using rtfgo::server::ServerConfig;

const char* kHelp = R"(rtfgo-server - GNSS/IMU fixed-lag smoother sessions (one per vehicle) as a service

Usage: rtfgo-server [--config FILE] [--http-port N] [--dds on|off] [--<field> VALUE ...]

Each vehicle streams IMU and GNSS batches (HTTP POST /v1/sessions/{id}/imu|gnss|
measurements, or the rtfgo DDS topics) and reads back its current and smoothed
estimates with latency metadata. The HTTP API, the DDS topics and every config
field are documented in docs/server.md of the rtfgo sources; the packaged config
is /etc/rtfgo/server.json (a copy: /usr/share/rtfgo/server.json).

Options:
  --config FILE       server config JSON (default: built-in defaults; see
                      config/server.json for every field, documented in
                      docs/server.md). Applied first; flags below override it.
  --http-port N       HTTP port on http_host (default 8080; 0 = any free port)
  --http-host ADDR    bind address (default 127.0.0.1: loopback only)
  --dds on|off        serve DDS (default off); loopback-only unless dds_interface
                      or dds_config_file name something else
  --workers N         session worker threads (default 0 = two per core)
  --log-level L       debug|info|warn|error (default info)
  --data-dir DIR      session store directory (default rtfgo-data in the working
                      directory; "none" = memory only). Every accepted batch is
                      written there before it is acknowledged; on start the
                      stored sessions are replayed, so a restart loses nothing.
  --store-synchronous full|normal
                      fsync per write (default full: nothing acknowledged lost on
                      power loss) or at WAL checkpoints only (normal: a crash of
                      the process loses nothing, a power loss the last writes)
  --store URI         the shared PostgreSQL store instead of the SQLite one in
                      --data-dir: a libpq URI, postgres://USER@HOST:PORT/DB or
                      postgresql:///DB?host=/run/postgresql (the schema is
                      created / migrated at start). While the database is
                      unreachable ingest answers 503 with Retry-After and
                      acknowledges nothing; it reconnects by itself.
                      --store-pool-size N (default 4 connections),
                      --store-connect-timeout-s S (default 5)
  --store-owner ID    this server's owner id for the store's lease (default the
                      host name; unique among servers sharing the database):
                      the lease holder alone writes; another id takes over
                      once it expires (--store-lease-s, default 10), waiting
                      at start up to --store-lease-wait-s (default 30)
  --retention-s S     deleted / idle-closed sessions' trajectories stay
                      queryable this long (default 86400)
  --<field> VALUE     any other config field, e.g. --max-sessions 500,
                      --late-tolerance-s 0.2, --auth-token s3cret,
                      --estimator '{"lag_s": 5}'. VALUE is JSON when it parses
                      as JSON, else a string. '-' and '_' are interchangeable.
  --print-config      print the effective config (JSON) and exit
  --check-config      validate the config and exit 0 (valid) or 2 (invalid)
  -h, --help          this text

Endpoints: /healthz, /readyz, /metrics (Prometheus), /v1/sessions[/{id}[/imu|
/gnss|/measurements|/estimate|/trajectory]].
Logs: one JSON object per line on stderr (with vehicle_id where relevant).
Signals: SIGTERM/SIGINT stop accepting, finish in-flight requests, flush every
session, exit 0.
Exit codes: 0 clean shutdown (SIGTERM/SIGINT), or --help / --print-config /
--check-config done; 1 cannot serve (a listener, the session store or the DDS
domain could not be opened); 2 bad command line or invalid config.

Every config field is also a flag --<field> VALUE; their built-in defaults
(units in the names: _s seconds, _bytes bytes; counts otherwise):
)";

// The help's last section: "  --http-read-timeout-s 5.0" per config field, from
// the defaults themselves (serverConfigToJson), so that it cannot drift.
void printFieldDefaults() {
  const nlohmann::json defaults = nlohmann::json::parse(rtfgo::server::serverConfigToJson(ServerConfig{}, false));
  for (const auto& [key, value] : defaults.items()) {
    if (key.empty() || key[0] == '_') continue;
    std::string flag = key;
    for (char& c : flag) c = c == '_' ? '-' : c;
    const std::string shown =  // the estimator block is too long for a line
        value.is_object() ? "the built-in estimator options (an object of their keys: share/rtfgo/estimator.json)"
                          : value.dump();
    std::printf("  --%-30s %s\n", flag.c_str(), shown.c_str());
  }
}

int usageError(const std::string& msg) {
  std::fprintf(stderr, "rtfgo-server: %s (see --help)\n", msg.c_str());
  return 2;
}

// "--max-sessions 500" -> {"max_sessions": 500} applied over c.
bool applyFlag(const std::string& name, const std::string& value, ServerConfig* c, std::string* err) {
  std::string key = name;
  for (char& ch : key) ch = ch == '-' ? '_' : ch;
  nlohmann::json v = nlohmann::json::parse(value, nullptr, false);
  if (key == "dds" || key == "http") {
    if (value == "on") v = true;
    if (value == "off") v = false;
  }
  if (v.is_discarded()) v = value;  // a plain string
  nlohmann::json j;
  j[key] = v;
  rtfgo::Result<ServerConfig> r = rtfgo::server::parseServerConfig(j.dump(), *c);
  if (!r.ok()) {
    *err = "--" + name + ": " + r.status().message();
    return false;
  }
  *c = r.value();
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  ServerConfig config;
  bool print_only = false, check_only = false;
  // --config first, so flags override the file whatever their order.
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "-h" || args[i] == "--help") {
      std::fputs(kHelp, stdout);
      printFieldDefaults();
      return 0;
    }
    if (args[i] == "--config") {
      if (i + 1 >= args.size()) return usageError("--config needs a FILE");
      rtfgo::Result<ServerConfig> r = rtfgo::server::loadServerConfig(args[i + 1], config);
      if (!r.ok()) return usageError(r.status().toString());
      config = r.value();
    }
  }
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--config") {
      ++i;
      continue;
    }
    if (a == "--print-config") {
      print_only = true;
      continue;
    }
    if (a == "--check-config") {
      check_only = true;
      continue;
    }
    if (a.rfind("--", 0) != 0 || a.size() < 3) return usageError("unexpected argument '" + a + "'");
    if (i + 1 >= args.size()) return usageError(a + " needs a value");
    std::string err;
    if (!applyFlag(a.substr(2), args[++i], &config, &err)) return usageError(err);
  }
  const rtfgo::Status valid = config.validate();
  if (!valid.ok()) return usageError("invalid config: " + valid.message());
  if (check_only) return 0;
  if (print_only) {
    std::puts(rtfgo::server::serverConfigToJson(config).c_str());
    return 0;
  }
#ifndef RTFGO_HAVE_DDS
  if (config.dds) return usageError("this build has no DDS support (--dds off)");
#endif

  // Block the stop signals in every thread; this one waits for them below.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
  std::signal(SIGPIPE, SIG_IGN);

  rtfgo::server::Logger logger(rtfgo::server::Logger::parseLevel(config.log_level));
  logger.log(rtfgo::server::LogLevel::kInfo, "config", "",
             {{"config", nlohmann::ordered_json::parse(rtfgo::server::serverConfigToJson(config), nullptr, false)}});
  std::unique_ptr<rtfgo::server::SessionStore> store;
  if (!config.store.empty()) {
    rtfgo::server::PostgresStoreOptions po;
    po.conninfo = config.store;
    po.pool_size = config.store_pool_size;
    po.connect_timeout_s = config.store_connect_timeout_s;
    po.owner_id = config.store_owner;
    po.lease_ttl_s = config.store_lease_s;
    po.lease_wait_s = config.store_lease_wait_s;
    rtfgo::Result<std::unique_ptr<rtfgo::server::PostgresStore>> opened = rtfgo::server::PostgresStore::open(po);
    if (!opened.ok()) {
      logger.log(rtfgo::server::LogLevel::kError, "store_open_failed", "", {{"message", opened.status().message()}});
      std::fprintf(stderr, "rtfgo-server: %s\n", opened.status().toString().c_str());
      return 1;
    }
    logger.log(rtfgo::server::LogLevel::kInfo, "store_opened", "",
               {{"backend", "postgres"},
                {"database", opened.value()->where()},
                {"schema_version", rtfgo::server::PostgresStore::schemaVersion()},
                {"pool_size", config.store_pool_size},
                {"owner", opened.value()->ownerId()},
                {"lease_token", opened.value()->leaseToken()}});
    store = std::move(opened.value());
  } else if (config.data_dir != "none") {
    rtfgo::server::SqliteStoreOptions so;
    so.synchronous = rtfgo::server::parseSqliteSync(config.store_synchronous).value();  // validated above
    rtfgo::Result<std::unique_ptr<rtfgo::server::SqliteStore>> opened = rtfgo::server::SqliteStore::open(config.data_dir, so);
    if (!opened.ok()) {
      logger.log(rtfgo::server::LogLevel::kError, "store_open_failed", "", {{"message", opened.status().message()}});
      std::fprintf(stderr, "rtfgo-server: %s\n", opened.status().toString().c_str());
      return 1;
    }
    logger.log(rtfgo::server::LogLevel::kInfo, "store_opened", "",
               {{"backend", "sqlite"}, {"path", opened.value()->path()}, {"synchronous", config.store_synchronous}});
    store = std::move(opened.value());
  }
  rtfgo::server::Service service(config, &logger, std::move(store));
  // Before any listener: no request sees a half-rebuilt session.
  if (const rtfgo::Status r = service.recover(); !r.ok()) {
    logger.log(rtfgo::server::LogLevel::kError, "recovery_failed", "", {{"message", r.message()}});
    std::fprintf(stderr, "rtfgo-server: %s\n", r.toString().c_str());
    return 1;
  }
  std::unique_ptr<rtfgo::server::HttpServer> http;
  if (config.http) {
    http = std::make_unique<rtfgo::server::HttpServer>(&service);
    rtfgo::Result<int> port = http->start(config.http_port);
    if (!port.ok()) {
      logger.log(rtfgo::server::LogLevel::kError, "http_bind_failed", "", {{"message", port.status().message()}});
      return 1;
    }
    logger.log(rtfgo::server::LogLevel::kInfo, "http_listening", "",
               {{"host", config.http_host}, {"port", port.value()}});
    std::printf("listening http://%s:%d\n", config.http_host.c_str(), port.value());
    if (http->healthPort() >= 0) {
      logger.log(rtfgo::server::LogLevel::kInfo, "health_listening", "",
                 {{"host", config.http_host}, {"port", http->healthPort()}});
    }
    std::fflush(stdout);
  }
#ifdef RTFGO_HAVE_DDS
  std::unique_ptr<rtfgo::server::DdsAdapter> dds;
  if (config.dds) {
    rtfgo::Result<std::unique_ptr<rtfgo::server::DdsAdapter>> d = rtfgo::server::DdsAdapter::create(&service);
    if (!d.ok()) {
      logger.log(rtfgo::server::LogLevel::kError, "dds_start_failed", "", {{"message", d.status().message()}});
      return 1;
    }
    dds = std::move(d.value());
    logger.log(rtfgo::server::LogLevel::kInfo, "dds_started", "",
               {{"domain", config.dds_domain}, {"interface", config.dds_interface}});
  }
#endif

  int sig = 0;
  sigwait(&stop_signals, &sig);
  logger.log(rtfgo::server::LogLevel::kInfo, "shutdown_requested", "", {{"signal", strsignal(sig)}});
  if (http) http->stop();  // in-flight requests complete first
#ifdef RTFGO_HAVE_DDS
  dds.reset();
#endif
  service.shutdown();
  logger.log(rtfgo::server::LogLevel::kInfo, "stopped", "");
  return 0;
}

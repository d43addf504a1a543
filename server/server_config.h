// ServerConfig: every knob of rtfgo-server with its default, one validate(),
// JSON in/out (config/server.json; keys named exactly like the fields, the
// estimator defaults of every session nested under "estimator"). Every field
// can also be overridden from the command line (server/main.cc).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "rtfgo/options.h"
#include "rtfgo/status.h"

namespace rtfgo::server {

struct ServerConfig {
  // --- HTTP JSON adapter ---
  bool http = true;                        // serve HTTP
  std::string http_host = "127.0.0.1";     // bind address (loopback by default)
  int http_port = 8080;                    // 0 = any free port (tests)
  int http_threads = 64;                   // thread pool; >= expected concurrent clients (keep-alive)
  std::size_t max_payload_bytes = 4u << 20;// request body limit, bytes (413 above)
  double http_read_timeout_s = 5.0;        // socket read timeout, s
  double http_write_timeout_s = 5.0;       // socket write timeout, s
  double http_keep_alive_s = 10.0;         // idle keep-alive connection timeout, s
  // Whole request line + headers must arrive within this, from the request's
  // first byte (a new connection's: from the accept): trickling clients are
  // dropped instead of holding an HTTP thread for good, s.
  double http_header_timeout_s = 5.0;
  // Separate listener answering only /healthz and /readyz on threads of its
  // own (probes answered while every HTTP thread is held); -1 = none, 0 = any free port.
  int health_port = -1;
  std::string auth_token;                  // "" = no auth; else require "Authorization: Bearer <token>"

  // --- DDS adapter (Cyclone DDS) ---
  bool dds = false;                        // serve DDS
  int dds_domain = 0;                      // DDS domain id
  std::string dds_interface = "lo";        // network interface; loopback-only by default
  std::string dds_peer = "127.0.0.1";      // unicast peer (multicast is off)
  std::string dds_config_file;             // optional Cyclone XML replacing the embedded config
  // IMU/GNSS batches taken on Cyclone's delivering thread (a data-available
  // listener) and, when cheap and their session idle, ingested right there;
  // false = taken by the adapter's own waitset thread, every batch via a worker.
  bool dds_ingest_on_receive = true;

  // --- sessions and limits ---
  int workers = 0;                         // session worker threads; 0 = 2 x number of cores
  std::size_t max_sessions = 2000;         // sessions overall (503 above)
  std::size_t max_batch_samples = 5000;    // samples per batch (413 above)
  std::size_t max_queued_samples = 5000;   // per session, queued not yet processed (429 above)
  std::size_t max_queued_tasks = 8192;     // per worker (503 above)
  std::size_t max_trajectory_points = 36000;  // stored per session and kind (oldest dropped, counted)
  std::size_t max_trajectory_points_total = 4000000;  // stored over all sessions (~0.5 kB each: ~2 GB); above it each keeps its fair share
  double max_lag_s = 300.0;                // largest window a session may request (lag_s, robust_window_s), s
  double late_tolerance_s = 0.1;           // reorder window: later data merged in time order, s
  double idle_timeout_s = 300.0;           // session closed after this long without requests, s
  bool create_on_first_data = false;       // data for an unknown vehicle creates its session
  std::size_t idempotency_window = 256;    // acknowledged sequence numbers remembered per session
  // Largest step of a batch's seq past the session's highest (409 beyond, the
  // session unchanged). In force: min(max_seq_jump, idempotency_window), so the
  // seqs an accepted jump skips stay acceptable as late batches.
  std::size_t max_seq_jump = 256;
  // Largest step of a sample's time past the newest sample before it (the
  // session's, then the batch's own; 422 beyond, nothing applied), s.
  double max_time_jump_s = 600.0;

  // --- estimator defaults of every session (overridable per session) ---
  std::string estimator_config;            // path of an estimator JSON (applied before "estimator")
  EstimatorOptions estimator;

  std::string log_level = "info";          // "debug" | "info" | "warn" | "error"

  // --- durability (server/session_store.h) ---
  // Directory of the session store (sessions.db): every accepted batch is
  // written there before its acknowledgement, and replayed on start.
  // "none" = memory only (a restart loses every session).
  std::string data_dir = "rtfgo-data";
  // "" = the embedded SQLite store in data_dir (above). A libpq URI
  // ("postgres://user@host:5432/db", "postgresql:///db?host=/run/postgresql")
  // = the shared PostgreSQL store (server/postgres_store.h); data_dir and
  // store_synchronous are then unused (the database's synchronous_commit rules).
  std::string store;
  std::size_t store_pool_size = 4;       // PostgreSQL connections at most
  double store_connect_timeout_s = 5.0;  // per PostgreSQL connection attempt, s (whole seconds, >= 2 in libpq)
  // The PostgreSQL store's lease (server/postgres_store.h, Ownership): this
  // server's owner id ("" = the host name; unique among servers sharing the
  // database), the lease's TTL, and how long the start waits for another
  // owner's lease to expire before giving up (exit 1).
  std::string store_owner;
  double store_lease_s = 10.0;
  double store_lease_wait_s = 30.0;
  // "full": each write fsynced (nothing acknowledged lost, power loss included);
  // "normal": fsync at WAL checkpoints only (a process crash loses nothing, a
  // power loss the last transactions). docs/server.md, Durability.
  std::string store_synchronous = "full";
  // Deleted and idle-closed sessions keep their trajectories queryable this
  // long (memory and store), then are pruned, s.
  double retention_s = 86400.0;

  Status validate() const;
};

// JSON text -> config over `base`. Unknown keys, wrong types and invalid values
// are errors naming the key. Keys starting with '_' are comments.
Result<ServerConfig> parseServerConfig(const std::string& json_text, const ServerConfig& base = {});
Result<ServerConfig> loadServerConfig(const std::string& path, const ServerConfig& base = {});
// Every field, pretty-printed; parseServerConfig(serverConfigToJson(c, false)) == c.
// With redact_secrets the auth token prints as "***" (for the start-up log).
std::string serverConfigToJson(const ServerConfig& config, bool redact_secrets = true);

}  // namespace rtfgo::server

// rtfgo-load's run: validate, build the workload, spawn an in-process server
// (or check the external target is loopback), create the sessions, send on
// schedule, drain, collect the server's own counters, clean up.
#include "tools/load/load.h"

#include <Eigen/Core>
// clang-format off
#include <httplib.h>
// clang-format on
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>

#include "proto/dds_wire.h"
#include "rtfgo/io/config_json.h"
#include "server/dds_adapter.h"
#include "server/http_server.h"
#include "server/service.h"
#include "server/sqlite_store.h"
#include "tools/load/drivers.h"
#include "tools/load/workload.h"

namespace rtfgo::load {
namespace {

Status bad(const std::string& m) { return Status(StatusCode::kInvalidArgument, m); }

// "http://HOST:PORT[/]" -> host, port.
bool parseUrl(const std::string& url, std::string* host, int* port) {
  const std::string pre = "http://";
  if (url.compare(0, pre.size(), pre) != 0) return false;
  std::string rest = url.substr(pre.size());
  if (!rest.empty() && rest.back() == '/') rest.pop_back();
  const std::size_t colon = rest.rfind(':');
  if (colon == std::string::npos || colon == 0) return false;
  *host = rest.substr(0, colon);
  if (host->size() > 2 && host->front() == '[' && host->back() == ']') *host = host->substr(1, host->size() - 2);
  char* end = nullptr;
  const long p = std::strtol(rest.c_str() + colon + 1, &end, 10);
  if (end == nullptr || *end != '\0' || p <= 0 || p > 65535) return false;
  *port = static_cast<int>(p);
  return true;
}

}  // namespace

Percentiles percentiles(std::vector<double> v) {
  Percentiles p;
  p.n = v.size();
  if (v.empty()) return p;
  std::sort(v.begin(), v.end());
  // Nearest rank: the smallest value with at least q of the samples at or below it.
  auto at = [&](double q) {
    const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
    return 1e3 * v[std::min(v.size() - 1, rank == 0 ? 0 : rank - 1)];
  };
  p.p50_ms = at(0.50);
  p.p90_ms = at(0.90);
  p.p99_ms = at(0.99);
  p.max_ms = 1e3 * v.back();
  return p;
}

TailBreakdown tailBreakdown(const std::vector<double>& latency_s, const std::vector<LatencyParts>& parts) {
  TailBreakdown t;
  if (latency_s.empty() || parts.size() != latency_s.size()) return t;
  const double p99_ms = percentiles(latency_s).p99_ms;
  for (std::size_t i = 0; i < latency_s.size(); ++i) {
    const LatencyParts& p = parts[i];
    if (1e3 * latency_s[i] < p99_ms || p.queue_s < 0.0 || p.process_s < 0.0) continue;
    ++t.n;
    if (p.with_fix) ++t.with_fix;
    t.total_ms += 1e3 * latency_s[i];
    t.send_lag_ms += 1e3 * p.send_lag_s;
    t.queue_ms += 1e3 * p.queue_s;
    t.process_ms += 1e3 * p.process_s;
  }
  if (t.n == 0) return t;
  const double k = 1.0 / static_cast<double>(t.n);
  t.total_ms *= k;
  t.send_lag_ms *= k;
  t.queue_ms *= k;
  t.process_ms *= k;
  t.transport_ms = t.total_ms - t.send_lag_ms - t.queue_ms - t.process_ms;
  return t;
}

bool isLoopbackHost(const std::string& h) {
  return h == "localhost" || h == "::1" || h.compare(0, 4, "127.") == 0;
}

Status validate(const LoadConfig& c) {
  if (c.sessions < 1 || c.sessions > 100000) return bad("--sessions must be in [1, 100000]");
  if (!(c.duration_s > 0.0 && c.duration_s <= 86400.0)) return bad("--duration must be in (0, 86400] s");
  if (!(c.imu_rate_hz > 0.0 && c.imu_rate_hz <= 10000.0)) return bad("--imu-rate must be in (0, 10000] Hz");
  if (!(c.batch_rate_hz > 0.0 && c.batch_rate_hz <= c.imu_rate_hz)) return bad("--batch-rate must be in (0, imu rate]");
  if (!(c.gnss_rate_hz > 0.0 && c.gnss_rate_hz <= c.batch_rate_hz)) return bad("--gnss-rate must be in (0, batch rate]");
  if (c.variants < 1 || c.variants > 64) return bad("--variants must be in [1, 64]");
  if (!(c.late_tolerance_s >= 0.0)) return bad("--late-tolerance must be >= 0");
  if (!(c.drain_timeout_s >= 0.0)) return bad("--drain-timeout must be >= 0");
  if (c.client_threads < 0 || c.workers < 0) return bad("--client-threads / --workers must be >= 0");
  if (!c.url.empty()) {
    std::string host;
    int port = 0;
    if (!parseUrl(c.url, &host, &port)) return bad("--url must be http://HOST:PORT");
    if (!c.allow_remote && !isLoopbackHost(host)) {
      return bad("refusing non-loopback host '" + host + "' (pass --allow-remote to load another machine)");
    }
  }
  if (c.transport == Transport::kDds && !c.allow_remote && (c.dds_interface != "lo" || !isLoopbackHost(c.dds_peer))) {
    return bad("refusing DDS interface '" + c.dds_interface + "' / peer '" + c.dds_peer + "' (pass --allow-remote)");
  }
  return Status::Ok();
}

Result<LoadResult> runLoad(const LoadConfig& config) {
  LoadConfig c = config;
  if (c.vehicle_prefix.empty()) c.vehicle_prefix = "load" + std::to_string(getpid());
  if (Status s = validate(c); !s.ok()) return s;
  Result<Workload> wl = makeWorkload(c);
  if (!wl.ok()) return wl.status();
  const Workload& w = wl.value();

  // Target: an external server (loopback checked above) or one in this process.
  const bool spawn = c.url.empty();
  std::string host = "127.0.0.1";
  int port = 0;
  std::unique_ptr<server::Service> svc;
  std::unique_ptr<server::HttpServer> http;
  std::unique_ptr<server::DdsAdapter> dds_adapter;
  if (spawn) {
    server::ServerConfig sc;
    sc.http = c.transport == Transport::kHttp;
    sc.http_threads = c.sessions + 8;  // a keep-alive connection holds a thread
    sc.workers = c.workers;
    sc.max_sessions = static_cast<std::size_t>(c.sessions) + 16;
    sc.late_tolerance_s = c.late_tolerance_s;
    sc.idle_timeout_s = c.duration_s + 600.0;
    sc.dds = c.transport == Transport::kDds;
    sc.dds_domain = c.dds_domain;
    sc.dds_interface = c.dds_interface;
    sc.dds_peer = c.dds_peer;
    sc.dds_ingest_on_receive = c.server_dds_ingest_on_receive;
    if (Status s = sc.validate(); !s.ok()) return s;
    std::unique_ptr<server::SessionStore> store;
    if (!c.data_dir.empty()) {
      server::SqliteStoreOptions so;
      Result<server::SqliteStoreOptions::Sync> sync = server::parseSqliteSync(c.store_synchronous);
      if (!sync.ok()) return sync.status();
      so.synchronous = sync.value();
      Result<std::unique_ptr<server::SqliteStore>> opened = server::SqliteStore::open(c.data_dir, so);
      if (!opened.ok()) return opened.status();
      store = std::move(opened.value());
    }
    svc = std::make_unique<server::Service>(sc, nullptr, std::move(store));
    if (Status r = svc->recover(); !r.ok()) return r;
    if (sc.http) {
      http = std::make_unique<server::HttpServer>(svc.get());
      Result<int> p = http->start(0);
      if (!p.ok()) return p.status();
      port = p.value();
    } else {
      Result<std::unique_ptr<server::DdsAdapter>> a = server::DdsAdapter::create(svc.get());
      if (!a.ok()) return a.status();
      dds_adapter = std::move(a.value());
    }
  } else if (!parseUrl(c.url, &host, &port)) {
    return bad("--url must be http://HOST:PORT");
  }

  // Sessions: over HTTP (external server or spawned HTTP), else in-process.
  if (spawn && c.transport == Transport::kDds) {
    for (const VehiclePlan& p : w.vehicles) {
      server::SessionSpec spec;
      spec.vehicle_id = p.id;
      spec.options_json = io::estimatorOptionsToJson(w.streams[static_cast<std::size_t>(p.stream)].options);
      spec.late_tolerance_s = c.late_tolerance_s;
      server::Outcome<server::SessionInfo> s = svc->createSession(spec);
      if (!s.ok()) return Status(StatusCode::kIoError, "creating session '" + p.id + "': " + s.error().message);
    }
  } else if (Status s = createSessionsHttp(c, w, host, port); !s.ok()) {
    return s;
  }

  Recorder rec(w.vehicles.size(), 2 * w.batches_per_vehicle + 2);
  LoadResult out;
  out.config = c;
  Status run = Status::Ok();
  std::int64_t start_ns = 0, end_ns = 0;
  if (c.transport == Transport::kHttp) {
    start_ns = monoNs() + 200000000;
    run = runHttpLoad(c, w, host, port, start_ns, &rec);
    end_ns = monoNs();
  } else {
    dds_wire::NetworkConfig net;
    net.interface_name = c.dds_interface;
    net.peer = c.dds_peer;
    Result<std::unique_ptr<dds_wire::Participant>> pp = dds_wire::Participant::create(c.dds_domain, net);
    if (!pp.ok()) return pp.status();
    run = runDdsLoad(c, w, pp.value()->handle(), &start_ns, &rec);  // matches first, then starts
    end_ns = monoNs();
  }
  if (!run.ok()) return run;
  rec.fill(&out);
  out.wall_s = 1e-9 * static_cast<double>(end_ns - start_ns);

  if (spawn) {
    out.server_samples_accepted = 0;
    for (const server::SessionInfo& i : svc->listSessions()) {
      out.server_samples_accepted += static_cast<long long>(i.imu_accepted + i.gnss_accepted);
    }
    const server::Metrics& m = svc->metrics();
    out.server_updates = m.solve_time.count();
    if (m.solve_time.count() > 0) out.server_solve_mean_ms = 1e3 * m.solve_time.sumS() / static_cast<double>(m.solve_time.count());
    if (m.queue_time.count() > 0) out.server_queue_mean_ms = 1e3 * m.queue_time.sumS() / static_cast<double>(m.queue_time.count());
    out.server_metrics_text = svc->metricsText();
    if (std::optional<server::SessionStore::Counters> sc = svc->storeCounters()) {
      out.store = true;
      out.store_rows = sc->batches_written;
      out.store_bytes = sc->bytes_written;
      out.store_commits = sc->commits;
    }
    dds_adapter.reset();
    if (http) http->stop();
    svc->shutdown();
  } else {
    deleteSessionsHttp(w, host, port);
  }
  return out;
}

}  // namespace rtfgo::load

// HTTP driver of rtfgo-load: T sending threads, each owning vehicles v with
// v % T == t, a keep-alive connection per vehicle and a min-heap of their next
// due times. A thread sleeps until the earliest due batch, sends it and reads
// the acknowledgement (which carries the current estimate, so ingest and
// sample-to-estimate are measured on the same reply: from the actual send and
// from the scheduled send respectively).
#include <Eigen/Core>
// clang-format off
#include <httplib.h>
// clang-format on
#include <nlohmann/json.hpp>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <queue>
#include <thread>

#include "rtfgo/io/config_json.h"
#include "server/json_codec.h"
#include "tools/load/drivers.h"

namespace rtfgo::load {
namespace {

std::unique_ptr<httplib::Client> connect(const std::string& host, int port) {
  auto cli = std::make_unique<httplib::Client>(host, port);
  cli->set_keep_alive(true);
  cli->set_tcp_nodelay(true);
  cli->set_connection_timeout(5, 0);
  cli->set_read_timeout(10, 0);
  cli->set_write_timeout(5, 0);
  return cli;
}

// IMU-only batch body in the server's /measurements format (what
// json_codec::batchJson writes, without building a JSON tree: the load
// generator shares the machine with the server, so it stays light).
void imuBatchJson(const server::IngestBatch& b, std::string* out) {
  char buf[96];
  out->clear();
  out->append("{\"seq\":").append(std::to_string(b.seq)).append(",\"imu\":[");
  for (std::size_t i = 0; i < b.imu.size(); ++i) {
    const ImuSample& x = b.imu[i];
    out->append(i == 0 ? "{\"t_ns\":" : ",{\"t_ns\":").append(std::to_string(x.t_ns));
    std::snprintf(buf, sizeof buf, ",\"f_b\":[%.17g,%.17g,%.17g]", x.f_b.x(), x.f_b.y(), x.f_b.z());
    out->append(buf);
    std::snprintf(buf, sizeof buf, ",\"w_b\":[%.17g,%.17g,%.17g]}", x.w_b.x(), x.w_b.y(), x.w_b.z());
    out->append(buf);
  }
  out->append("]}");
}

// Unsigned integer after `key` inside [from, to) of s; false if absent.
bool uintAfter(const std::string& s, const char* key, std::size_t from, std::size_t to, std::size_t* v) {
  const std::size_t k = s.find(key, from);
  if (k == std::string::npos || k >= to) return false;
  const char* p = s.c_str() + k + std::strlen(key);
  char* end = nullptr;
  *v = static_cast<std::size_t>(std::strtoull(p, &end, 10));
  return end != p;
}

// The ack's counts by scanning its top-level keys (fast path; false if it has
// rejections or an unexpected shape, then the caller parses it fully).
bool scanAck(const std::string& s, std::size_t* accepted, bool* duplicate, bool* has_current) {
  const std::size_t a = s.find("\"accepted\":{");
  if (a == std::string::npos) return false;
  const std::size_t a_end = s.find('}', a);
  std::size_t imu = 0, gnss = 0;
  if (a_end == std::string::npos || !uintAfter(s, "\"imu\":", a, a_end, &imu) ||
      !uintAfter(s, "\"gnss\":", a, a_end, &gnss)) {
    return false;
  }
  if (s.find("\"rejected\":[]") == std::string::npos) return false;
  *accepted = imu + gnss;
  *duplicate = s.find("\"duplicate\":true") != std::string::npos;
  *has_current = s.find("\"current\":{") != std::string::npos;
  return true;
}

struct Due {
  std::int64_t due_ns;
  std::size_t vehicle;
  std::size_t batch;
  bool operator>(const Due& o) const { return due_ns > o.due_ns; }
};

void sendLoop(const Workload& w, const std::string& host, int port, std::size_t thread, std::size_t threads,
              bool connection_per_vehicle, std::int64_t start_ns, Recorder* rec) {
  std::priority_queue<Due, std::vector<Due>, std::greater<Due>> heap;
  // A thread sends one request at a time, so sharing one keep-alive
  // connection among its vehicles offers the server the same load; a
  // connection per vehicle adds idle connections (each polled by the server).
  std::vector<std::shared_ptr<httplib::Client>> cli(w.vehicles.size());
  std::shared_ptr<httplib::Client> shared;
  for (std::size_t v = thread; v < w.vehicles.size(); v += threads) {
    if (connection_per_vehicle || !shared) {
      shared = connect(host, port);
      // Open the keep-alive connection now, not inside the first timed request.
      (void)shared->Get("/healthz");
    }
    cli[v] = shared;
    if (w.batches_per_vehicle > 0) heap.push({start_ns + w.dueNs(v, 0), v, 0});
  }
  server::IngestBatch b;
  std::string body;
  while (!heap.empty()) {
    const Due d = heap.top();
    heap.pop();
    if (d.batch + 1 < w.batches_per_vehicle) heap.push({start_ns + w.dueNs(d.vehicle, d.batch + 1), d.vehicle, d.batch + 1});
    const std::int64_t now = monoNs();
    if (now < d.due_ns) std::this_thread::sleep_for(std::chrono::nanoseconds(d.due_ns - now));
    w.batch(d.vehicle, d.batch, &b.imu, &b.gnss);
    b.seq = d.batch + 1;
    if (b.gnss.empty()) imuBatchJson(b, &body);
    else body = server::json_codec::batchJson(b, server::json_codec::BatchShape::kMixed);
    BatchRecord* r = rec->at(d.vehicle, b.seq);
    const std::string path = "/v1/sessions/" + w.vehicles[d.vehicle].id + "/measurements";
    const std::int64_t t0 = monoNs();
    rec->sent(r, d.due_ns, t0, b.imu.size() + b.gnss.size());
    httplib::Result res = cli[d.vehicle]->Post(path, body, "application/json");
    const std::int64_t t1 = monoNs();
    if (!res) {
      rec->error(r, "transport", httplib::to_string(res.error()));
      continue;
    }
    if (res->status != 200) {
      std::string msg = res->body.substr(0, 200);
      rec->error(r, "http_" + std::to_string(res->status), msg);
      continue;
    }
    std::size_t accepted = 0;
    bool duplicate = false, has_current = false;
    if (scanAck(res->body, &accepted, &duplicate, &has_current)) {
      rec->acked(r, t1, accepted, 0, duplicate);
      if (has_current) rec->estimated(r, t1);
      continue;
    }
    const nlohmann::json a = nlohmann::json::parse(res->body, nullptr, /*allow_exceptions=*/false);
    if (a.is_discarded() || !a.contains("accepted")) {
      rec->error(r, "bad_reply", res->body.substr(0, 200));
      continue;
    }
    accepted = a["accepted"].value("imu", std::size_t{0}) + a["accepted"].value("gnss", std::size_t{0});
    const std::size_t rejected = a.contains("rejected") && a["rejected"].is_array() ? a["rejected"].size() : 0;
    rec->acked(r, t1, accepted, rejected, a.value("duplicate", false));
    if (a.contains("current") && a["current"].is_object()) rec->estimated(r, t1);
  }
}

}  // namespace

Status createSessionsHttp(const LoadConfig& c, const Workload& w, const std::string& host, int port) {
  auto cli = connect(host, port);
  for (const VehiclePlan& p : w.vehicles) {
    nlohmann::json body;
    body["vehicle_id"] = p.id;
    body["options"] = nlohmann::json::parse(
        io::estimatorOptionsToJson(w.streams[static_cast<std::size_t>(p.stream)].options), nullptr, false);
    body["late_tolerance_s"] = c.late_tolerance_s;
    body["idle_timeout_s"] = c.duration_s + 600.0;
    // X-Rtfgo-Vehicle: routable through a load balancer that hashes on the vehicle.
    httplib::Result r = cli->Post("/v1/sessions", {{"X-Rtfgo-Vehicle", p.id}}, body.dump(), "application/json");
    if (!r) {
      return Status(StatusCode::kIoError, "cannot reach http://" + host + ":" + std::to_string(port) + ": " +
                                              httplib::to_string(r.error()));
    }
    if (r->status != 201) {
      return Status(StatusCode::kIoError, "creating session '" + p.id + "': HTTP " + std::to_string(r->status) +
                                              " " + r->body.substr(0, 300));
    }
  }
  return Status::Ok();
}

void deleteSessionsHttp(const Workload& w, const std::string& host, int port) {
  auto cli = connect(host, port);
  for (const VehiclePlan& p : w.vehicles) (void)cli->Delete("/v1/sessions/" + p.id);
}

Status runHttpLoad(const LoadConfig& c, const Workload& w, const std::string& host, int port, std::int64_t start_ns,
                   Recorder* rec) {
  const std::size_t threads = static_cast<std::size_t>(
      c.client_threads > 0 ? c.client_threads : std::min(c.sessions, std::max(8, c.sessions / 10)));
  std::vector<std::thread> th;
  for (std::size_t t = 0; t < threads; ++t) {
    th.emplace_back([&, t] { sendLoop(w, host, port, t, threads, c.connection_per_vehicle, start_ns, rec); });
  }
  for (std::thread& t : th) t.join();
  return Status::Ok();
}

}  // namespace rtfgo::load

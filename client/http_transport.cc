// The HTTP transport of rtfgo::Client over cpp-httplib: URL parsing and the
// request/retry loop (wire format: client/wire.h).
#include <Eigen/Core>  // before httplib.h (house rule)
// clang-format off
#include <httplib.h>
// clang-format on

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <thread>

#include "client/transport.h"
#include "client/wire.h"

namespace rtfgo::client_internal {
namespace {

// "http://HOST:PORT[/]" -> host, port. false if malformed.
bool parseUrl(const std::string& url, std::string* host, int* port) {
  const std::string scheme = "http://";
  if (url.compare(0, scheme.size(), scheme) != 0) return false;
  std::string rest = url.substr(scheme.size());
  while (!rest.empty() && rest.back() == '/') rest.pop_back();
  const std::size_t colon = rest.rfind(':');
  if (colon == std::string::npos || colon == 0 || rest.find('/') != std::string::npos) return false;
  *host = rest.substr(0, colon);
  const std::string p = rest.substr(colon + 1);
  if (p.empty() || p.size() > 5 || p.find_first_not_of("0123456789") != std::string::npos) return false;
  *port = std::stoi(p);
  return *port > 0 && *port < 65536;
}

// Query times are GPS seconds; print enough digits for the ns.
std::string seconds(TimeNs t_ns) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.9f", nsToSeconds(t_ns));
  return buf;
}

const char* kindName(TrajectoryKind k) { return k == TrajectoryKind::kRealtime ? "realtime" : "smoothed"; }
const char* formatName(TrajectoryFormat f) {
  switch (f) {
    case TrajectoryFormat::kJson: return "json";
    case TrajectoryFormat::kCsv: return "csv";
    case TrajectoryFormat::kPos: return "pos";
    case TrajectoryFormat::kGeoJson: return "geojson";
  }
  return "json";
}

struct Reply {
  int status = 0;
  std::string body;
  int attempts = 0;
};

// Percent-encodes everything but RFC 3986 unreserved characters.
std::string sessionPath(const std::string& vehicle_id) {
  std::string out = "/v1/sessions/";
  for (const unsigned char c : vehicle_id) {
    if (std::isalnum(c) != 0 || c == '-' || c == '_' || c == '.' || c == '~') {
      out += static_cast<char>(c);
    } else {
      char buf[4];
      std::snprintf(buf, sizeof(buf), "%%%02X", c);
      out += buf;
    }
  }
  return out;
}

// 2xx -> the reply, else the server's error as a Status.
Result<Reply> expectOk(Result<Reply> r) {
  if (!r.ok()) return r;
  if (r->status < 200 || r->status >= 300) return client_wire::errorStatus(r->status, r->body);
  return r;
}


class HttpTransport final : public Transport {
 public:
  HttpTransport(const std::string& url, ClientOptions o) : options_(std::move(o)), url_(url) {
    valid_ = parseUrl(url, &host_, &port_);
    if (!valid_) return;
    http_ = std::make_unique<httplib::Client>(host_, port_);
    http_->set_tcp_nodelay(true);
    http_->set_keep_alive(true);
    const auto split = [](double s, time_t* sec, time_t* usec) {
      s = std::max(0.001, s);
      *sec = static_cast<time_t>(s);
      *usec = static_cast<time_t>((s - static_cast<double>(*sec)) * 1e6);
    };
    time_t s = 0, us = 0;
    split(options_.connect_timeout_s, &s, &us);
    http_->set_connection_timeout(s, us);
    split(options_.read_timeout_s, &s, &us);
    http_->set_read_timeout(s, us);
    http_->set_write_timeout(s, us);
    if (!options_.bearer_token.empty()) http_->set_bearer_token_auth(options_.bearer_token.c_str());
  }

  // One request with retries on transient failure: no response (connection
  // refused / dropped / timed out), 429, 503. The body is re-sent unchanged,
  // so an ingest retry carries the same seq and the server deduplicates it.
  // vehicle_id: sent as X-Rtfgo-Vehicle, for load balancers that route by
  // vehicle (a create's path does not name it).
  Result<Reply> request(const char* method, const std::string& path, const std::string& body = "",
                        const std::string& vehicle_id = "") {
    if (!valid_) return Status(StatusCode::kInvalidArgument, "client: malformed URL '" + url_ + "' (want http://HOST:PORT)");
    const int attempts = std::max(1, options_.max_attempts);
    double wait_s = options_.backoff_initial_s;
    std::string last_error;
    const auto first = std::chrono::steady_clock::now();
    auto more = [&](int made) {
      if (made < attempts) return true;
      return std::chrono::duration<double>(std::chrono::steady_clock::now() - first).count() < options_.retry_for_s;
    };
    int a = 1;
    for (;; ++a) {
      if (a > 1) {
        std::this_thread::sleep_for(std::chrono::duration<double>(wait_s));
        wait_s = std::min(options_.backoff_max_s, 2.0 * wait_s);
        std::lock_guard<std::mutex> l(stats_mu_);
        ++retries_;
      }
      httplib::Result r = send(method, path, body, vehicle_id);
      if (!r) {
        last_error = "no response from " + url_ + path + ": " + httplib::to_string(r.error());
        if (more(a)) continue;
        break;
      }
      if (r->status == 429 || r->status == 503) {
        last_error = client_wire::errorStatus(r->status, r->body).message();
        if (more(a)) continue;
        break;
      }
      return Reply{r->status, r->body, a};
    }
    return Status(StatusCode::kIoError, "gave up after " + std::to_string(a) + " attempts: " + last_error);
  }

  Status initStatus() const override {
    if (valid_) return Status::Ok();
    return Status(StatusCode::kInvalidArgument, "client: malformed URL '" + url_ + "' (want http://HOST:PORT)");
  }

  std::uint64_t retries() const override {
    std::lock_guard<std::mutex> l(stats_mu_);
    return retries_;
  }

  Status createSession(const std::string& vehicle_id, const std::string& body_json) override {
    Result<Reply> r = expectOk(request("POST", "/v1/sessions", body_json, vehicle_id));
    return r.ok() ? Status::Ok() : r.status();
  }

  Status deleteSession(const std::string& vehicle_id) override {
    Result<Reply> r = expectOk(request("DELETE", sessionPath(vehicle_id)));
    return r.ok() ? Status::Ok() : r.status();
  }

  Result<std::uint64_t> lastSeq(const std::string& vehicle_id) override {
    Result<Reply> r = expectOk(request("GET", sessionPath(vehicle_id)));
    if (!r.ok()) return r.status();
    return client_wire::parseLastSeq(r->body);
  }

  Result<IngestReply> ingest(const std::string& vehicle_id, Route route, const SeqSource& next_seq,
                             const std::vector<ImuSample>& imu, const std::vector<GnssFix>& gnss,
                             bool end_of_stream) override {
    const std::uint64_t seq = next_seq();
    std::string body, path = sessionPath(vehicle_id);
    switch (route) {
      case Route::kImu:
        body = client_wire::batchBody(seq, imu, {}, "samples", "", end_of_stream);
        path += "/imu";
        break;
      case Route::kGnss:
        body = client_wire::batchBody(seq, {}, gnss, "", "fixes", end_of_stream);
        path += "/gnss";
        break;
      case Route::kMixed:
        body = client_wire::batchBody(seq, imu, gnss, "imu", "gnss", end_of_stream);
        path += "/measurements";
        break;
    }
    Result<Reply> r = expectOk(request("POST", path, body));
    if (!r.ok()) return r.status();
    Result<IngestReply> a = client_wire::parseAck(r->body);
    if (a.ok()) a->attempts = r->attempts;
    return a;
  }

  Result<Estimate> estimate(const std::string& vehicle_id, std::optional<TimeNs> t_ns) override {
    std::string path = sessionPath(vehicle_id) + "/estimate";
    if (t_ns) path += "?t=" + seconds(*t_ns);
    Result<Reply> r = expectOk(request("GET", path));
    if (!r.ok()) return r.status();
    return client_wire::parseEstimate(r->body);
  }

  Result<std::string> trajectoryText(const std::string& vehicle_id, TrajectoryKind kind, TrajectoryFormat format,
                                     std::optional<TimeNs> from_ns, std::optional<TimeNs> to_ns) override {
    std::string path = sessionPath(vehicle_id) + "/trajectory?kind=" + kindName(kind) + "&format=" + formatName(format);
    if (from_ns) path += "&from=" + seconds(*from_ns);
    if (to_ns) path += "&to=" + seconds(*to_ns);
    Result<Reply> r = expectOk(request("GET", path));
    if (!r.ok()) return r.status();
    return std::move(r.value().body);
  }

  Result<std::vector<Estimate>> trajectory(const std::string& vehicle_id, TrajectoryKind kind,
                                           std::optional<TimeNs> from_ns, std::optional<TimeNs> to_ns) override {
    Result<std::string> body = trajectoryText(vehicle_id, kind, TrajectoryFormat::kJson, from_ns, to_ns);
    if (!body.ok()) return body.status();
    return client_wire::parseTrajectory(body.value());
  }

 private:
  httplib::Result send(const char* method, const std::string& path, const std::string& body,
                       const std::string& vehicle_id) {
    std::lock_guard<std::mutex> l(http_mu_);  // httplib::Client: one request at a time
    const std::string m = method;
    httplib::Headers headers;
    if (!vehicle_id.empty()) headers.emplace("X-Rtfgo-Vehicle", vehicle_id);
    if (m == "GET") return http_->Get(path, headers);
    if (m == "DELETE") return http_->Delete(path, headers);
    return http_->Post(path, headers, body, "application/json");
  }

  ClientOptions options_;
  std::string url_;
  bool valid_ = false;
  std::string host_;
  int port_ = 0;
  std::mutex http_mu_;
  std::unique_ptr<httplib::Client> http_;
  mutable std::mutex stats_mu_;
  std::uint64_t retries_ = 0;
};

}  // namespace

std::unique_ptr<Transport> makeHttpTransport(const std::string& url, const ClientOptions& options) {
  return std::make_unique<HttpTransport>(url, options);
}

}  // namespace rtfgo::client_internal

// Eigen before httplib.h (httplib pulls in system headers that clash otherwise).
#include <Eigen/Core>
// clang-format off
#include <httplib.h>
// clang-format on

#include "server/http_server.h"

#include <cerrno>
#include <cstdlib>

#include <strings.h>
#include <sys/socket.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>

#include "io/nmea_writer.h"
#include "server/api_docs.h"
#include "server/auth.h"
#include "server/clock.h"
#include "server/http_connection.h"
#include "server/http_request_checks.h"
#include "server/json_codec.h"

namespace rtfgo::server {
namespace {

constexpr const char* kJson = "application/json";
// Names the vehicle of a request whose path does not (POST /v1/sessions), for
// load balancers that route by vehicle (openapi.yaml, docs/deploy.md).
constexpr const char* kVehicleHeader = "X-Rtfgo-Vehicle";

void sendError(httplib::Response& res, const ServiceError& e) {
  res.status = httpStatus(e.kind);
  // Every 503 is transient (a store that is down, a full queue, a shutdown
  // with a restart behind it): say when to come back (RFC 9110 10.2.3), s.
  if (res.status == 503) res.set_header("Retry-After", "1");
  res.set_content(json_codec::errorJson(e), kJson);
}

// Counts the error in rtfgo_errors_total and answers it. (Ingest errors of the
// service are counted by the service, for DDS as well: those use sendError.)
void fail(Service* svc, httplib::Response& res, const ServiceError& e) {
  svc->metrics().countError(e.kind);
  sendError(res, e);
}

// Parses a query time in GPS seconds ("t", "from", "to"), strictly decimal.
bool queryTime(const httplib::Request& req, const char* key, std::optional<TimeNs>* out, ServiceError* err) {
  if (!req.has_param(key)) return true;
  TimeNs t_ns = 0;
  if (!http_checks::parseQueryTime(req.get_param_value(key), key, &t_ns, err)) return false;
  *out = t_ns;
  return true;
}

// A JSON route's body must be declared JSON (or not declared at all).
bool jsonBody(Service* svc, const httplib::Request& req, httplib::Response& res) {
  const std::string type = req.get_header_value("Content-Type");
  if (http_checks::isJsonContentType(type)) return true;
  fail(svc, res, makeError(ErrorKind::kUnsupportedMediaType,
                           "Content-Type '" + type + "' is not JSON (send application/json)", "Content-Type"));
  return false;
}

bool hasBodyMethod(const std::string& method) { return method == "POST" || method == "PUT" || method == "PATCH"; }

ConnectionLimits limits(const ServerConfig& c) {
  ConnectionLimits l;
  l.header_timeout_s = c.http_header_timeout_s;
  l.read_timeout_s = c.http_read_timeout_s;
  l.write_timeout_s = c.http_write_timeout_s;
  l.keep_alive_s = c.http_keep_alive_s;
  return l;
}

// A Content-Length that is not a plain decimal number (httplib would read it
// as 0 and the body as the next request).
bool badLength(const std::string& v) { return v.empty() || v.find_first_not_of("0123456789") != std::string::npos; }

bool lengthBeyond(const std::string& v, std::size_t max) {
  errno = 0;
  const unsigned long long n = std::strtoull(v.c_str(), nullptr, 10);
  return errno == ERANGE || n > max;
}

// GET /healthz and /readyz, on the main listener and on the health listener.
void healthGets(httplib::Server* h, Service* svc) {
  h->Get("/healthz", [](const httplib::Request&, httplib::Response& res) {
    res.set_content("{\"status\":\"ok\"}", kJson);
  });
  h->Get("/readyz", [svc](const httplib::Request&, httplib::Response& res) {
    const std::optional<std::string> why = svc->notReadyReason();
    if (!why) {
      res.set_content("{\"status\":\"ready\"}", kJson);
      return;
    }
    res.status = 503;
    res.set_header("Retry-After", "1");
    nlohmann::json j;
    j["status"] = *why == "shutting down" ? "shutting_down" : "not_ready";
    j["reason"] = *why;
    res.set_content(j.dump(), kJson);
  });
}

// The health listener: /healthz and /readyz only, on threads of their own.
void healthRoutes(httplib::Server* h, Service* svc) {
  healthGets(h, svc);
  h->set_pre_routing_handler([](const httplib::Request& req, httplib::Response& res) {
    GuardedHttpServer::headersDone();
    // Nothing here takes a body: never read one.
    if (req.method != "GET" && req.method != "HEAD") {
      GuardedHttpServer::closeAfterResponse();
      res.status = 404;
      res.set_content(json_codec::errorJson(makeError(ErrorKind::kNotFound, "the health listener serves GET /healthz and /readyz only")), kJson);
      return httplib::Server::HandlerResponse::Handled;
    }
    return httplib::Server::HandlerResponse::Unhandled;
  });
}

}  // namespace

HttpServer::HttpServer(Service* service)
    : service_(service), http_(std::make_unique<GuardedHttpServer>(limits(service->config()))) {
  const ServerConfig& c = service_->config();
  const int threads = c.http_threads;
  http_->new_task_queue = [threads] { return new httplib::ThreadPool(static_cast<std::size_t>(threads)); };
  http_->set_tcp_nodelay(true);
  http_->set_payload_max_length(c.max_payload_bytes);
  // Timeouts and keep-alive: GuardedHttpServer's connection loop (limits above).
  http_->set_keep_alive_max_count(1000000);
  // cpp-httplib (Debian's compiled 0.11.4) listens with a backlog of 5: a few
  // hundred vehicles connecting at once overflow it (dropped SYNs retried after
  // 1 s, resets). Remember the listening socket to raise the backlog in start().
  http_->set_socket_options([this](int sock) {
    httplib::default_socket_options(sock);
    listen_fd_ = sock;
  });
  routes();
}

HttpServer::~HttpServer() { stop(); }

Result<int> HttpServer::start(int port) {
  const std::string& host = service_->config().http_host;
  if (port == 0) {
    port_ = http_->bind_to_any_port(host);
  } else {
    port_ = http_->bind_to_port(host, port) ? port : -1;
  }
  if (port_ < 0) {
    return Status(StatusCode::kIoError, "cannot bind HTTP to " + host + ":" + std::to_string(port));
  }
  // listen() again on a listening socket only changes its backlog (Linux).
  if (listen_fd_ >= 0) (void)::listen(listen_fd_, 1024);
  thread_ = std::thread([this] { http_->listen_after_bind(); });
  while (!http_->is_running()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  const int hp = service_->config().health_port;
  if (hp >= 0) {
    health_ = std::make_unique<GuardedHttpServer>(limits(service_->config()));
    health_->new_task_queue = [] { return new httplib::ThreadPool(2); };
    health_->set_keep_alive_max_count(1000000);
    healthRoutes(health_.get(), service_);
    health_port_ = hp == 0 ? health_->bind_to_any_port(host) : (health_->bind_to_port(host, hp) ? hp : -1);
    if (health_port_ < 0) {
      stop();
      return Status(StatusCode::kIoError, "cannot bind the health listener to " + host + ":" + std::to_string(hp));
    }
    health_thread_ = std::thread([this] { health_->listen_after_bind(); });
    while (!health_->is_running()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return port_;
}

void HttpServer::stop() {
  if (thread_.joinable()) {
    http_->stop();  // closes the listener; the pool finishes in-flight requests
    thread_.join();
  }
  if (health_thread_.joinable()) {
    health_->stop();
    health_thread_.join();
  }
}

void HttpServer::routes() {
  Service* svc = service_;
  const std::string token = svc->config().auth_token;

  const std::size_t max_body = svc->config().max_payload_bytes;
  http_->set_pre_routing_handler([svc, token, max_body](const httplib::Request& req, httplib::Response& res) {
    GuardedHttpServer::headersDone();
    const bool chunked = strcasecmp(req.get_header_value("Transfer-Encoding").c_str(), "chunked") == 0;
    // httplib checks max_payload_bytes against Content-Length only and reads a
    // chunked body whole: cap what it may read of one (chunk framing included);
    // past it the read fails and the error handler answers 413.
    if (chunked) GuardedHttpServer::limitBody(max_body);
    // httplib reads a body without a length until the peer closes or the read
    // timeout passes (5 s of a thread): refuse it before reading. The unread
    // body would be taken as the next request: close the connection.
    if (hasBodyMethod(req.method) && !req.has_header("Content-Length") && !chunked) {
      GuardedHttpServer::closeAfterResponse();
      fail(svc, res, makeError(ErrorKind::kLengthRequired, "a body needs Content-Length (or chunked encoding)",
                               "Content-Length"));
      return httplib::Server::HandlerResponse::Handled;
    }
    // Too large by its Content-Length: answered before reading it (httplib
    // would read and discard all of it first), the connection closed.
    const std::string length = req.get_header_value("Content-Length");
    if (!chunked && req.has_header("Content-Length") && (badLength(length) || lengthBeyond(length, max_body))) {
      GuardedHttpServer::closeAfterResponse();
      if (badLength(length)) {
        fail(svc, res, makeError(ErrorKind::kBadRequest, "Content-Length is not a decimal number", "Content-Length"));
      } else {
        fail(svc, res, makeError(ErrorKind::kPayloadTooLarge,
                                 "body larger than max_payload_bytes (" + std::to_string(max_body) + ")",
                                 "Content-Length"));
      }
      return httplib::Server::HandlerResponse::Handled;
    }
    // The probes and the published contract (the same for every client) need no token.
    if (token.empty() || req.path == "/healthz" || req.path == "/readyz" || req.path == "/openapi.json" ||
        req.path == "/docs" || req.path == "/docs/redoc.standalone.js") {
      return httplib::Server::HandlerResponse::Unhandled;
    }
    if (!bearerTokenMatches(req.get_header_value("Authorization"), token)) {
      // Answered without reading the body: it would be parsed as the next request.
      if (chunked || length.find_first_not_of('0') != std::string::npos) {
        GuardedHttpServer::closeAfterResponse();
      }
      res.set_header("WWW-Authenticate", "Bearer");
      fail(svc, res, makeError(ErrorKind::kUnauthorized, "missing or wrong bearer token", "Authorization"));
      return httplib::Server::HandlerResponse::Handled;
    }
    return httplib::Server::HandlerResponse::Unhandled;
  });
  // httplib's own errors (no route 404, body too large 413, bad request 400)
  // -> JSON body, counted. Answers of the handlers have their body already.
  http_->set_error_handler(
      httplib::Server::HandlerWithResponse([svc](const httplib::Request&, httplib::Response& res) {
        if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
        // httplib saw the chunked body's read fail (400): it hit the cap.
        if (GuardedHttpServer::bodyOverLimit()) res.status = 413;
        ErrorKind k = ErrorKind::kBadRequest;
        if (res.status == 404) k = ErrorKind::kNotFound;
        if (res.status == 405) k = ErrorKind::kMethodNotAllowed;
        if (res.status == 413) k = ErrorKind::kPayloadTooLarge;
        if (res.status >= 500) k = ErrorKind::kInternal;
        svc->metrics().countError(k);
        std::string why = res.status == 404 ? "no such route" : "request rejected by the HTTP layer";
        if (k == ErrorKind::kPayloadTooLarge) why = "body larger than max_payload_bytes";
        ServiceError e = makeError(k, why);
        const int status = res.status;
        res.set_content(json_codec::errorJson(e), kJson);
        res.status = status;
        return httplib::Server::HandlerResponse::Handled;
      }));
  http_->set_exception_handler([svc](const httplib::Request&, httplib::Response& res, std::exception_ptr) {
    fail(svc, res, makeError(ErrorKind::kInternal, "internal error"));
  });

  healthGets(http_.get(), svc);
  http_->Get("/metrics", [svc](const httplib::Request&, httplib::Response& res) {
    res.set_content(svc->metricsText(), "text/plain; version=0.0.4");
  });
  http_->Get("/openapi.json", [](const httplib::Request&, httplib::Response& res) {
    const std::string_view text = api_docs::openapiJson();
    res.set_content(text.data(), text.size(), kJson);
  });
  auto docs = [svc](std::string_view body, const char* type) {
    return [svc, body, type](const httplib::Request&, httplib::Response& res) {
      if (api_docs::redocBundle().empty()) {
        return fail(svc, res,
                    makeError(ErrorKind::kNotFound, "the /docs page is not bundled: build with -DRTFGO_API_DOCS=ON"));
      }
      res.set_content(body.data(), body.size(), type);
    };
  };
  http_->Get("/docs", docs(api_docs::docsPage(), "text/html; charset=utf-8"));
  http_->Get("/docs/redoc.standalone.js", docs(api_docs::redocBundle(), "text/javascript; charset=utf-8"));

  http_->Post("/v1/sessions", [svc](const httplib::Request& req, httplib::Response& res) {
    if (!jsonBody(svc, req, res)) return;
    Outcome<SessionSpec> spec = json_codec::parseSessionSpec(req.body);
    if (!spec.ok()) return fail(svc, res, spec.error());
    // The routing header (a load balancer hashes on it, deploy/nginx/rtfgo.conf)
    // must name the vehicle of the body, else the session lands on a server
    // its later requests (routed by the path) do not reach.
    if (req.has_header(kVehicleHeader) && req.get_header_value(kVehicleHeader) != spec->vehicle_id) {
      return fail(
          svc, res,
          makeError(ErrorKind::kInvalidValue,
                    std::string(kVehicleHeader) + " names another vehicle than the body's vehicle_id", "vehicle_id"));
    }
    Outcome<SessionInfo> s = svc->createSession(spec.value());
    if (!s.ok()) return fail(svc, res, s.error());
    res.status = 201;
    res.set_header("Location", "/v1/sessions/" + s->vehicle_id);
    res.set_content(json_codec::sessionJson(s.value()), kJson);
  });
  http_->Get("/v1/sessions", [svc](const httplib::Request&, httplib::Response& res) {
    res.set_content(json_codec::sessionsJson(svc->listSessions()), kJson);
  });
  http_->Get(R"(/v1/sessions/([^/]+))", [svc](const httplib::Request& req, httplib::Response& res) {
    Outcome<SessionInfo> s = svc->getSession(req.matches[1]);
    if (!s.ok()) return fail(svc, res, s.error());
    res.set_content(json_codec::sessionJson(s.value()), kJson);
  });
  http_->Delete(R"(/v1/sessions/([^/]+))", [svc](const httplib::Request& req, httplib::Response& res) {
    Outcome<SessionInfo> s = svc->deleteSession(req.matches[1]);
    if (!s.ok()) return fail(svc, res, s.error());
    res.set_content(json_codec::sessionJson(s.value()), kJson);
  });

  auto ingest = [svc](json_codec::BatchShape shape) {
    return [svc, shape](const httplib::Request& req, httplib::Response& res) {
      const std::int64_t rx_mono = monoNowNs(), rx_utc = utcNowNs();
      if (!jsonBody(svc, req, res)) return;
      Outcome<IngestBatch> b = json_codec::parseBatch(req.body, shape);
      if (!b.ok()) return fail(svc, res, b.error());
      b->receive_mono_ns = rx_mono;
      b->receive_utc_ns = rx_utc;
      Outcome<IngestAck> a = svc->ingest(req.matches[1], std::move(b.value()));
      if (!a.ok()) return sendError(res, a.error());
      res.set_content(json_codec::ackJson(a.value()), kJson);
    };
  };
  http_->Post(R"(/v1/sessions/([^/]+)/imu)", ingest(json_codec::BatchShape::kImu));
  http_->Post(R"(/v1/sessions/([^/]+)/gnss)", ingest(json_codec::BatchShape::kGnss));
  http_->Post(R"(/v1/sessions/([^/]+)/measurements)", ingest(json_codec::BatchShape::kMixed));

  http_->Get(R"(/v1/sessions/([^/]+)/estimate)", [svc](const httplib::Request& req, httplib::Response& res) {
    std::optional<TimeNs> t;
    ServiceError err;
    if (!queryTime(req, "t", &t, &err)) return fail(svc, res, err);
    const std::string fmt_s = req.has_param("format") ? req.get_param_value("format") : "json";
    if (fmt_s != "json" && fmt_s != "nmea")
      return fail(svc, res, makeError(ErrorKind::kBadRequest, "json|nmea", "format"));
    Outcome<EstimateOut> e = svc->estimate(req.matches[1], t);
    if (!e.ok()) return fail(svc, res, e.error());
    if (fmt_s == "nmea") return res.set_content(io::nmeaSentences(e->estimate), "text/plain");
    res.set_content(json_codec::estimateJson(req.matches[1], e.value()), kJson);
  });
  http_->Get(R"(/v1/sessions/([^/]+)/trajectory)", [svc](const httplib::Request& req, httplib::Response& res) {
    const std::string kind_s = req.has_param("kind") ? req.get_param_value("kind") : "smoothed";
    const std::string fmt_s = req.has_param("format") ? req.get_param_value("format") : "json";
    TrajectoryKind kind = TrajectoryKind::kSmoothed;
    if (kind_s == "realtime") kind = TrajectoryKind::kRealtime;
    else if (kind_s != "smoothed") {
      return fail(svc, res, makeError(ErrorKind::kBadRequest, "realtime|smoothed", "kind"));
    }
    json_codec::TrajectoryFormat fmt = json_codec::TrajectoryFormat::kJson;
    if (fmt_s == "csv") fmt = json_codec::TrajectoryFormat::kCsv;
    else if (fmt_s == "pos") fmt = json_codec::TrajectoryFormat::kPos;
    else if (fmt_s == "geojson") fmt = json_codec::TrajectoryFormat::kGeoJson;
    else if (fmt_s != "json") {
      return fail(svc, res, makeError(ErrorKind::kBadRequest, "json|csv|pos|geojson", "format"));
    }
    std::optional<TimeNs> from, to;
    ServiceError err;
    if (!queryTime(req, "from", &from, &err) || !queryTime(req, "to", &to, &err)) return fail(svc, res, err);
    Outcome<std::vector<EstimateOut>> tr =
        svc->trajectory(req.matches[1], kind, from.value_or(std::numeric_limits<TimeNs>::min()),
                        to.value_or(std::numeric_limits<TimeNs>::max()));
    if (!tr.ok()) return fail(svc, res, tr.error());
    std::string content_type;
    Outcome<std::string> body = json_codec::trajectoryBody(req.matches[1], kind, tr.value(), fmt, &content_type);
    if (!body.ok()) return fail(svc, res, body.error());
    res.set_content(body.value(), content_type.c_str());
  });
  methodNotAllowed();
}

// Every method a route does not serve answers 405 naming the ones it does
// (httplib alone answers 404, as if the resource did not exist).
void HttpServer::methodNotAllowed() {
  Service* svc = service_;
  for (const http_checks::RouteMethods& r : http_checks::routeTable()) {
    const std::string allow = r.allow;
    auto h = [svc, allow](const httplib::Request& req, httplib::Response& res) {
      res.set_header("Allow", allow);
      fail(svc, res, makeError(ErrorKind::kMethodNotAllowed, req.method + " not allowed here (Allow: " + allow + ")"));
    };
    for (const std::string& m : http_checks::routableMethods()) {
      if (std::find(r.methods.begin(), r.methods.end(), m) != r.methods.end()) continue;
      if (m == "GET") http_->Get(r.pattern, h);
      if (m == "POST") http_->Post(r.pattern, h);
      if (m == "PUT") http_->Put(r.pattern, h);
      if (m == "PATCH") http_->Patch(r.pattern, h);
      if (m == "DELETE") http_->Delete(r.pattern, h);
      if (m == "OPTIONS") http_->Options(r.pattern, h);
    }
  }
}

}  // namespace rtfgo::server

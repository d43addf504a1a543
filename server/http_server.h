// HTTP JSON adapter (cpp-httplib) over the Service: routes under /v1 plus
// /healthz, /readyz and /metrics (and, with health_port, a listener of their
// own for the two probes). Connections: server/http_connection.h. Contract:
// proto/openapi.json. Errors are
// {"error": {"code", "message", "field"}} with the status of the ErrorKind;
// routing/parse failures of httplib itself (404, 413, 400) get the same body.
#pragma once

#include <memory>
#include <string>
#include <thread>

#include "server/service.h"

namespace httplib {
class Server;
}

namespace rtfgo::server {

class HttpServer {
 public:
  // Uses config().http_host/http_threads/timeouts/payload limit/auth_token.
  explicit HttpServer(Service* service);
  ~HttpServer();  // stop()
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  // Binds (port 0 = any free port) and serves on a background thread.
  // Returns the bound port, or an error Status.
  Result<int> start(int port);
  // Stops listening, lets in-flight requests finish, joins. Idempotent.
  void stop();
  int port() const { return port_; }
  // The health listener's port (config health_port), -1 without one.
  int healthPort() const { return health_port_; }

 private:
  void routes();
  void methodNotAllowed();
  Service* service_;
  std::unique_ptr<httplib::Server> http_;
  std::thread thread_;
  std::unique_ptr<httplib::Server> health_;  // config health_port >= 0: /healthz and /readyz only
  std::thread health_thread_;
  int port_ = -1;
  int health_port_ = -1;
  int listen_fd_ = -1;  // the listening socket, seen by the socket-options hook
};

}  // namespace rtfgo::server

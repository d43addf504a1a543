// Test helpers (header-only, GoogleTest): a Service with its HTTP adapter listening
// on a free loopback port (and optionally its DDS adapter), for the server and
// client integration tests.
#pragma once

#include <gtest/gtest.h>

#include <string>

#include "server/dds_adapter.h"
#include "server/http_server.h"
#include "server/server_config.h"
#include "server/service.h"

namespace rtfgo::server::testing {

struct LoopbackHttpServer {
  explicit LoopbackHttpServer(const ServerConfig& config) : svc(config, nullptr), http(&svc) {
    Result<int> p = http.start(0);  // port 0: the OS picks a free port
    EXPECT_TRUE(p.ok()) << p.status().toString();
    port = p.ok() ? p.value() : 0;
  }
  std::string url() const { return "http://127.0.0.1:" + std::to_string(port); }

  Service svc;
  HttpServer http;
  int port = 0;
};

// The same with the DDS adapter on `config.dds_domain` as well (DDS and HTTP
// feed the same sessions).
struct LoopbackDdsServer {
  explicit LoopbackDdsServer(const ServerConfig& config) : http(config) {
    Result<std::unique_ptr<DdsAdapter>> d = DdsAdapter::create(&http.svc);
    EXPECT_TRUE(d.ok()) << d.status().toString();
    if (d.ok()) dds = std::move(d.value());
  }
  LoopbackHttpServer http;
  std::unique_ptr<DdsAdapter> dds;
};

// Config of the HTTP client test servers: 2 workers, `http_threads` HTTP threads,
// no reorder window, sessions created explicitly.
inline ServerConfig httpTestConfig(int http_threads) {
  ServerConfig c;
  c.workers = 2;
  c.http_threads = http_threads;
  c.late_tolerance_s = 0.0;
  c.create_on_first_data = false;
  return c;
}

// Config of the hostile-input server tests: 1 worker (one queue to starve), 4 HTTP
// threads, no reorder window.
inline ServerConfig hostileTestConfig() {
  ServerConfig c;
  c.workers = 1;
  c.http_threads = 4;
  c.late_tolerance_s = 0.0;
  return c;
}

// Config of the DDS test servers: 2 workers, 4 HTTP threads, DDS on `domain`,
// a 0.2 s reorder window (IMU and GNSS topics are read in any order).
inline ServerConfig ddsTestConfig(int domain) {
  ServerConfig c;
  c.workers = 2;
  c.http_threads = 4;
  c.dds = true;
  c.dds_domain = domain;
  c.late_tolerance_s = 0.2;
  return c;
}

}  // namespace rtfgo::server::testing

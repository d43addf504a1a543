// Hostile HTTP clients (issue 15, findings 2 and 3) against the real server on
// 127.0.0.1: a body over max_payload_bytes is answered 413 while the client is
// still sending - chunked or with a Content-Length - instead of being read
// whole (a 200 MB chunked body was buffered and parsed); clients trickling
// their headers one byte at a time are dropped after http_header_timeout_s,
// and the health listener answers /healthz and /readyz while every HTTP
// thread is held by them.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

#include "server/test_http_server.h"
#include "tests/support/wait.h"

namespace rtfgo::server {
namespace {

using Clock = std::chrono::steady_clock;

constexpr std::size_t kLimit = 64 * 1024;          // max_payload_bytes of these servers
constexpr std::size_t kHostileBytes = 64u << 20;   // what the hostile client tries to send

// A loopback TCP connection with 10 s send/receive timeouts (every test bounded).
int connectTo(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  timeval tv{10, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  ::setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

bool sendAll(int fd, const std::string& s) {
  std::size_t off = 0;
  while (off < s.size()) {
    const ssize_t n = ::send(fd, s.data() + off, s.size() - off, MSG_NOSIGNAL);
    if (n <= 0) return false;
    off += static_cast<std::size_t>(n);
  }
  return true;
}

bool readable(int fd) {
  pollfd p{fd, POLLIN, 0};
  return ::poll(&p, 1, 0) > 0;
}

// Reads until the end of the response headers (or EOF / the 10 s timeout) and
// returns the status line.
std::string statusLine(int fd) {
  std::string got;
  char buf[4096];
  while (got.find("\r\n\r\n") == std::string::npos) {
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) break;
    got.append(buf, static_cast<std::size_t>(n));
  }
  return got.substr(0, got.find("\r\n"));
}

ServerConfig config() {
  ServerConfig c;
  c.workers = 1;
  c.http_threads = 8;
  c.max_payload_bytes = kLimit;
  return c;
}

struct Upload {
  std::string status;
  std::size_t sent = 0;  // body bytes (chunk framing included) sent before the answer came
};

// POSTs a JSON array of `kHostileBytes` in 16 KiB pieces (chunked or with a
// Content-Length), looking for an answer before each piece: stops sending at
// the first answer or failed send, then reads the status line.
Upload hostileUpload(int port, bool chunked) {
  Upload u;
  const int fd = connectTo(port);
  if (fd < 0) return u;
  std::string head = "POST /v1/sessions HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n";
  head += chunked ? "Transfer-Encoding: chunked\r\n\r\n"
                  : "Content-Length: " + std::to_string(kHostileBytes) + "\r\n\r\n";
  const std::string piece = "[" + std::string(16 * 1024 - 2, '1') + ",";
  char size_line[32];
  std::snprintf(size_line, sizeof size_line, "%zx\r\n", piece.size());
  const std::string wire = chunked ? size_line + piece + "\r\n" : piece;
  bool ok = sendAll(fd, head);
  while (ok && u.sent < kHostileBytes && !readable(fd)) {
    ok = sendAll(fd, wire);
    if (ok) u.sent += wire.size();
  }
  u.status = statusLine(fd);
  ::close(fd);
  return u;
}

TEST(ServerHttpSlowClients, ChunkedBodyOverTheLimitIsAnswered413WhileStillSending) {
  testing::LoopbackHttpServer s(config());
  const Upload u = hostileUpload(s.port, true);
  EXPECT_EQ(u.status.substr(0, 12), "HTTP/1.1 413") << u.status;
  // Answered after about the limit, not after the whole body (socket buffers
  // on loopback hold a few MB at most).
  EXPECT_LT(u.sent, kHostileBytes / 4) << "the server read " << u.sent << " bytes";
  // The server is fine afterwards.
  const int fd = connectTo(s.port);
  ASSERT_GE(fd, 0);
  ASSERT_TRUE(sendAll(fd, "GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n"));
  EXPECT_EQ(statusLine(fd), "HTTP/1.1 200 OK");
  ::close(fd);
}

TEST(ServerHttpSlowClients, SizedBodyOverTheLimitIsAnswered413WithoutReadingIt) {
  testing::LoopbackHttpServer s(config());
  const Upload u = hostileUpload(s.port, false);
  EXPECT_EQ(u.status.substr(0, 12), "HTTP/1.1 413") << u.status;
  EXPECT_LT(u.sent, kHostileBytes / 4) << "the server read " << u.sent << " bytes";
}

TEST(ServerHttpSlowClients, ChunkedBodyWithinTheLimitIsTaken) {
  testing::LoopbackHttpServer s(config());
  const int fd = connectTo(s.port);
  ASSERT_GE(fd, 0);
  const std::string body = R"({"vehicle_id": "car-1"})";
  char size_line[32];
  std::snprintf(size_line, sizeof size_line, "%zx\r\n", body.size());
  ASSERT_TRUE(sendAll(fd, "POST /v1/sessions HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                          "Transfer-Encoding: chunked\r\n\r\n" +
                              std::string(size_line) + body + "\r\n0\r\n\r\n"));
  EXPECT_EQ(statusLine(fd).substr(0, 12), "HTTP/1.1 201");
  ::close(fd);
}

// An answer given before the body was read (401 here) closes the connection:
// the body is never parsed as a next request (it used to be: a request
// smuggled in the body of an unauthorized one was answered).
TEST(ServerHttpSlowClients, AnAnswerLeavingTheBodyUnreadClosesTheConnection) {
  ServerConfig c = config();
  c.auth_token = "secret";
  testing::LoopbackHttpServer s(c);
  const int fd = connectTo(s.port);
  ASSERT_GE(fd, 0);
  const std::string inner = "GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n";
  ASSERT_TRUE(sendAll(fd, "POST /v1/sessions HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                          "Content-Length: " + std::to_string(inner.size()) + "\r\n\r\n" + inner));
  std::string all;
  char buf[4096];
  for (;;) {
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);  // EOF expected (10 s timeout otherwise)
    if (n <= 0) break;
    all.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fd);
  EXPECT_EQ(all.substr(0, 12), "HTTP/1.1 401");
  EXPECT_EQ(all.find("HTTP/1.1", 1), std::string::npos) << all;
}

// Opens `n` connections that send a request line and then one header byte per
// connection every 100 ms, until stopped.
struct Tricklers {
  Tricklers(int port, int n) {
    for (int i = 0; i < n; ++i) fds.push_back(connectTo(port));
    for (int fd : fds) sendAll(fd, "GET /healthz HTTP/1.1\r\nX-Slow: ");
    thread = std::thread([this] {
      while (!stop.load()) {
        for (int fd : fds) ::send(fd, "a", 1, MSG_NOSIGNAL | MSG_DONTWAIT);
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
    });
  }
  ~Tricklers() {
    stop = true;
    thread.join();
    for (int fd : fds) ::close(fd);
  }
  // Connections the server has dropped: an answer (its 400), EOF or a reset
  // seen without blocking.
  int droppedByServer() const {
    int dropped = 0;
    for (int fd : fds) {
      char c;
      const ssize_t n = ::recv(fd, &c, 1, MSG_DONTWAIT | MSG_PEEK);
      if (n >= 0 || (errno != EAGAIN && errno != EWOULDBLOCK)) ++dropped;
    }
    return dropped;
  }
  std::vector<int> fds;
  std::atomic<bool> stop{false};
  std::thread thread;
};

// GET `path` on a fresh connection; the status line, or "" if there is no
// answer within `timeout_s`.
std::string probe(int port, const std::string& path, double timeout_s) {
  const int fd = connectTo(port);
  if (fd < 0) return "";
  std::string line;
  if (sendAll(fd, "GET " + path + " HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n")) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(timeout_s * 1000)) > 0) line = statusLine(fd);
  }
  ::close(fd);
  return line;
}

ServerConfig tricklingConfig() {
  ServerConfig c = config();
  c.http_threads = 64;  // the default pool
  c.http_header_timeout_s = 1.0;
  c.health_port = 0;  // a free port
  return c;
}

TEST(ServerHttpSlowClients, HealthListenerAnswersWhileSeventyClientsTrickleHeaders) {
  testing::LoopbackHttpServer s(tricklingConfig());
  ASSERT_GT(s.http.healthPort(), 0);
  Tricklers slow(s.port, 70);
  for (int fd : slow.fds) ASSERT_GE(fd, 0);
  // Its own threads: answered at once, every time, while the pool is held.
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(probe(s.http.healthPort(), "/healthz", 1.0), "HTTP/1.1 200 OK");
    EXPECT_EQ(probe(s.http.healthPort(), "/readyz", 1.0), "HTTP/1.1 200 OK");
  }
  EXPECT_EQ(probe(s.http.healthPort(), "/v1/sessions", 1.0).substr(0, 12), "HTTP/1.1 404");
}

TEST(ServerHttpSlowClients, TricklingClientsAreDroppedAfterTheHeaderTimeout) {
  testing::LoopbackHttpServer s(tricklingConfig());
  Tricklers slow(s.port, 70);
  for (int fd : slow.fds) ASSERT_GE(fd, 0);
  // Dropped after 1 s though they keep trickling: the main port answers again
  // within the header timeout plus scheduling slack (before: never, while they trickle).
  const auto t0 = Clock::now();
  EXPECT_EQ(probe(s.port, "/healthz", 5.0), "HTTP/1.1 200 OK");
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - t0).count(), 5.0);
  EXPECT_TRUE(rtfgo::test::waitFor([&] { return slow.droppedByServer() == 70; }, 5.0)) << slow.droppedByServer();
}

}  // namespace
}  // namespace rtfgo::server

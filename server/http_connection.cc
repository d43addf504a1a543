// Eigen before httplib.h (httplib pulls in system headers that clash otherwise).
#include <Eigen/Core>

#include "server/http_connection.h"

#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstring>
#include <limits>

namespace rtfgo::server {
namespace {

using Clock = std::chrono::steady_clock;

// After an answer that left the body unread: drain what the client still
// sends for at most this long / this much before closing (closing a socket
// with unread data sends a reset, which can discard the answer at the client).
constexpr double kDrainTimeS = 1.0;
constexpr std::size_t kDrainBytes = 4u << 20;

int pollFor(int fd, short events, double timeout_s) {
  pollfd p{fd, events, 0};
  const int ms = static_cast<int>(std::clamp(timeout_s * 1e3, 0.0, 3.6e6));
  int r = 0;
  do {
    r = ::poll(&p, 1, ms);
  } while (r < 0 && errno == EINTR);
  return r;
}

void ipAndPort(const sockaddr_storage& a, socklen_t len, std::string& ip, int& port) {
  std::array<char, NI_MAXHOST> host{};
  std::array<char, NI_MAXSERV> serv{};
  if (::getnameinfo(reinterpret_cast<const sockaddr*>(&a), len, host.data(), host.size(), serv.data(), serv.size(),
                    NI_NUMERICHOST | NI_NUMERICSERV) == 0) {
    ip = host.data();
    port = std::atoi(serv.data());
  }
}

// One connection: httplib's Stream over the socket (a 4 KiB read buffer, as
// httplib's own: its line reader reads one byte at a time), with the header
// deadline and the body budget.
class Connection final : public httplib::Stream {
 public:
  Connection(int fd, const ConnectionLimits& limits) : fd_(fd), limits_(limits) {}

  // A new request starts: no body budget, a fresh header deadline.
  void startRequest(Clock::time_point deadline) {
    budget_ = std::numeric_limits<std::size_t>::max();
    over_budget_ = false;
    deadline_ = deadline;
    has_deadline_ = true;
  }
  bool buffered() const { return off_ < size_; }
  bool timedOut() const { return timed_out_; }

  bool is_readable() const override { return buffered() || waitRead(); }
  bool is_writable() const override { return pollFor(fd_, POLLOUT, limits_.write_timeout_s) > 0; }

  ssize_t read(char* ptr, std::size_t n) override {
    if (budget_ == 0) {
      over_budget_ = true;
      close_after = true;  // the rest of the body stays unread
      return -1;
    }
    n = std::min(n, budget_);
    if (!buffered()) {
      if (!waitRead()) return -1;
      ssize_t got = 0;
      do {
        got = ::recv(fd_, buf_.data(), buf_.size(), 0);
      } while (got < 0 && errno == EINTR);
      if (got <= 0) return got;
      off_ = 0;
      size_ = static_cast<std::size_t>(got);
    }
    n = std::min(n, size_ - off_);
    std::memcpy(ptr, buf_.data() + off_, n);
    off_ += n;
    if (budget_ != std::numeric_limits<std::size_t>::max()) budget_ -= n;
    return static_cast<ssize_t>(n);
  }

  ssize_t write(const char* ptr, std::size_t n) override {
    if (!is_writable()) return -1;
    ssize_t sent = 0;
    do {
      sent = ::send(fd_, ptr, n, MSG_NOSIGNAL);
    } while (sent < 0 && errno == EINTR);
    return sent;
  }

  void get_remote_ip_and_port(std::string& ip, int& port) const override {
    sockaddr_storage a{};
    socklen_t len = sizeof a;
    if (::getpeername(fd_, reinterpret_cast<sockaddr*>(&a), &len) == 0) ipAndPort(a, len, ip, port);
  }
  void get_local_ip_and_port(std::string& ip, int& port) const override {
    sockaddr_storage a{};
    socklen_t len = sizeof a;
    if (::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len) == 0) ipAndPort(a, len, ip, port);
  }
  socket_t socket() const override { return fd_; }

  bool close_after = false;  // closeAfterResponse() was called
  bool has_deadline_ = false;
  std::size_t budget_ = std::numeric_limits<std::size_t>::max();
  bool over_budget_ = false;

 private:
  // Readable within the read timeout and, while the headers are read, the
  // request's deadline (past it the connection is done: timedOut()).
  bool waitRead() const {
    double wait_s = limits_.read_timeout_s;
    if (has_deadline_) {
      const double left_s = std::chrono::duration<double>(deadline_ - Clock::now()).count();
      if (left_s < wait_s) {
        if (left_s <= 0.0 || pollFor(fd_, POLLIN, left_s) <= 0) {
          timed_out_ = true;
          return false;
        }
        return true;
      }
    }
    return pollFor(fd_, POLLIN, wait_s) > 0;
  }

  int fd_;
  ConnectionLimits limits_;
  std::array<char, 4096> buf_{};
  std::size_t off_ = 0, size_ = 0;
  Clock::time_point deadline_{};
  mutable bool timed_out_ = false;
};

thread_local Connection* t_connection = nullptr;

Clock::time_point after(double s) {
  return Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

// Sends FIN, then reads and discards until the client closes or the drain bound.
void drainAndClose(int fd) {
  ::shutdown(fd, SHUT_WR);
  const auto end = after(kDrainTimeS);
  std::array<char, 16384> sink{};
  std::size_t drained = 0;
  while (drained < kDrainBytes) {
    const double left_s = std::chrono::duration<double>(end - Clock::now()).count();
    if (left_s <= 0.0 || pollFor(fd, POLLIN, left_s) <= 0) break;
    const ssize_t n = ::recv(fd, sink.data(), sink.size(), 0);
    if (n <= 0) break;
    drained += static_cast<std::size_t>(n);
  }
  ::close(fd);
}

}  // namespace

void GuardedHttpServer::headersDone() {
  if (t_connection != nullptr) t_connection->has_deadline_ = false;
}

void GuardedHttpServer::limitBody(std::size_t bytes) {
  if (t_connection != nullptr) t_connection->budget_ = bytes;
}

bool GuardedHttpServer::bodyOverLimit() { return t_connection != nullptr && t_connection->over_budget_; }

void GuardedHttpServer::closeAfterResponse() {
  if (t_connection != nullptr) t_connection->close_after = true;
}

bool GuardedHttpServer::waitReadable(socket_t sock, double timeout_s) const {
  // Slices of 50 ms so that stop() (svr_sock_ invalid) ends idle connections soon.
  const auto end = after(timeout_s);
  while (svr_sock_ != INVALID_SOCKET) {
    const double left_s = std::chrono::duration<double>(end - Clock::now()).count();
    if (left_s <= 0.0) return false;
    const int r = pollFor(sock, POLLIN, std::min(left_s, 0.05));
    if (r != 0) return r > 0;
  }
  return false;
}

bool GuardedHttpServer::process_and_close_socket(socket_t sock) {
  Connection conn(sock, limits_);
  t_connection = &conn;
  // The first request's deadline runs from the accept: a client that connects
  // and sends nothing is dropped as early as one that trickles.
  auto deadline = after(limits_.header_timeout_s);
  bool ok = waitReadable(sock, limits_.header_timeout_s);
  bool ret = false;
  for (std::size_t left = keep_alive_max_count_; ok && left > 0; --left) {
    conn.startRequest(deadline);
    bool closed_by_request = false;
    ret = process_request(conn, left == 1, closed_by_request, nullptr);
    if (!ret || closed_by_request || conn.close_after || conn.timedOut()) break;
    ok = conn.buffered() || waitReadable(sock, limits_.keep_alive_s);
    deadline = after(limits_.header_timeout_s);
  }
  t_connection = nullptr;
  if (conn.close_after) {
    drainAndClose(sock);
  } else {
    ::shutdown(sock, SHUT_RDWR);
    ::close(sock);
  }
  return ret;
}

}  // namespace rtfgo::server

// rtfgo::Client retries against a server whose connections drop: a raw TCP
// proxy in front of the in-process server closes the client's connection
// without an answer on chosen ingest requests - either after forwarding the
// request (the server applied it: the retry must come back as a duplicate) or
// before (nothing applied: the retry is applied for real). Every sample is
// applied exactly once and the trajectory is the in-process estimator's.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <unistd.h>

#include <Eigen/Core>
// clang-format off
#include <httplib.h>
// clang-format on

#include <atomic>
#include <cstring>
#include <map>
#include <thread>
#include <vector>

#include "rtfgo/client.h"
#include "rtfgo/io/config_json.h"
#include "server/test_http_server.h"
#include "server/test_support.h"

namespace rtfgo {
namespace {

namespace st = server::testing;

class DroppingProxy {
 public:
  enum class Drop { kAfterForwarding, kBeforeForwarding };
  DroppingProxy(int upstream, std::map<int, Drop> drops) : upstream_(upstream), drops_(std::move(drops)) {
    listen_fd_ = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a;
    std::memset(&a, 0, sizeof a);
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = 0;
    EXPECT_EQ(bind(listen_fd_, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    EXPECT_EQ(listen(listen_fd_, 16), 0);
    socklen_t len = sizeof a;
    getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
    thread_ = std::thread([this] { acceptLoop(); });
  }
  ~DroppingProxy() {
    stop_ = true;
    shutdown(listen_fd_, SHUT_RDWR);
    close(listen_fd_);
    thread_.join();
  }
  int port() const { return port_; }
  int ingests() const { return ingests_.load(); }

 private:
  void acceptLoop() {
    while (!stop_) {
      const int fd = accept(listen_fd_, nullptr, nullptr);
      if (fd < 0) return;
      serve(fd);  // one connection at a time: the client has one
      close(fd);
    }
  }
  // Reads one request (headers + Content-Length body); false on EOF.
  static bool readRequest(int fd, std::string* head, std::string* body) {
    std::string buf;
    char c[4096];
    std::size_t end = std::string::npos;
    while ((end = buf.find("\r\n\r\n")) == std::string::npos) {
      const ssize_t n = read(fd, c, sizeof c);
      if (n <= 0) return false;
      buf.append(c, static_cast<std::size_t>(n));
    }
    *head = buf.substr(0, end);
    std::size_t length = 0;
    std::string lower = *head;
    for (char& ch : lower) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    if (const std::size_t p = lower.find("content-length:"); p != std::string::npos) {
      length = std::stoul(lower.substr(p + 15));
    }
    *body = buf.substr(end + 4);
    while (body->size() < length) {
      const ssize_t n = read(fd, c, sizeof c);
      if (n <= 0) return false;
      body->append(c, static_cast<std::size_t>(n));
    }
    return true;
  }
  void serve(int fd) {
    httplib::Client up("127.0.0.1", upstream_);
    up.set_tcp_nodelay(true);
    std::string head, body;
    while (readRequest(fd, &head, &body)) {
      const std::string method = head.substr(0, head.find(' '));
      const std::size_t p0 = head.find(' ') + 1;
      const std::string target = head.substr(p0, head.find(' ', p0) - p0);
      int n = 0;
      if (target.find("/measurements") != std::string::npos) n = ++ingests_;
      const auto drop = drops_.find(n);
      if (drop != drops_.end() && drop->second == Drop::kBeforeForwarding) return;  // closed, nothing applied
      httplib::Result r = method == "GET"      ? up.Get(target.c_str())
                          : method == "DELETE" ? up.Delete(target.c_str())
                                               : up.Post(target.c_str(), body, "application/json");
      if (drop != drops_.end()) return;  // applied upstream, the answer is lost with the connection
      const int status = r ? r->status : 502;
      const std::string out = r ? r->body : "";
      const std::string reply = "HTTP/1.1 " + std::to_string(status) + " X\r\nContent-Type: application/json\r\n" +
                                "Content-Length: " + std::to_string(out.size()) + "\r\n\r\n" + out;
      if (write(fd, reply.data(), reply.size()) != static_cast<ssize_t>(reply.size())) return;
    }
  }

  int upstream_;
  std::map<int, Drop> drops_;
  int listen_fd_ = -1, port_ = 0;
  std::atomic<bool> stop_{false};
  std::atomic<int> ingests_{0};
  std::thread thread_;
};

TEST(ClientRetry, DroppedConnectionsAreRetriedWithoutDoubleApplying) {
  server::ServerConfig cfg;
  cfg.workers = 2;
  cfg.late_tolerance_s = 0.0;
  st::LoopbackHttpServer f(cfg);
  const sim::SimData d = sim::simulate(st::urbanSim(71, 20.0));
  const EstimatorOptions o = st::matchedOptions(d);
  using Drop = DroppingProxy::Drop;
  DroppingProxy proxy(f.port, {{2, Drop::kAfterForwarding}, {5, Drop::kBeforeForwarding}, {9, Drop::kAfterForwarding},
                               {10, Drop::kAfterForwarding}});
  ClientOptions co;
  co.max_attempts = 4;
  co.backoff_initial_s = 0.01;
  Client c("http://127.0.0.1:" + std::to_string(proxy.port()), co);
  ASSERT_TRUE(c.createSession("x", io::estimatorOptionsToJson(o)).ok());
  const std::vector<server::IngestBatch> batches = st::makeBatches(d, 10);
  int duplicates = 0;
  std::vector<std::uint64_t> dup_seqs;
  for (const server::IngestBatch& b : batches) {
    Result<IngestReply> a = c.sendMeasurements("x", b.imu, b.gnss);
    ASSERT_TRUE(a.ok()) << a.status().toString();
    EXPECT_EQ(a->rejected, 0);
    if (a->duplicate) dup_seqs.push_back(a->seq);
    duplicates += a->duplicate ? 1 : 0;
  }
  ASSERT_TRUE(c.finish("x").ok());
  // Ingest 2 = seq 2 (its retry, ingest 3, a duplicate); ingest 5 = seq 4,
  // dropped unapplied, applied by its retry (ingest 6); ingest 9 = seq 7, its
  // retry (ingest 10) dropped too, the third try (ingest 11) a duplicate.
  EXPECT_EQ(dup_seqs, (std::vector<std::uint64_t>{2, 7}));
  EXPECT_EQ(c.retries(), 4u);
  EXPECT_EQ(proxy.ingests(), static_cast<int>(batches.size()) + 1 + 4);
  const server::SessionInfo s = f.svc.getSession("x").value();
  EXPECT_EQ(s.imu_accepted, d.imu.size());
  EXPECT_EQ(s.gnss_accepted, d.gnss.size());
  EXPECT_EQ(s.last_seq, batches.size() + 1);
  const std::vector<Estimate> ref = st::referenceSmoothed(d, o);
  Result<std::vector<Estimate>> got = c.trajectory("x", TrajectoryKind::kSmoothed);
  ASSERT_TRUE(got.ok());
  ASSERT_GT(ref.size(), 5u);
  ASSERT_EQ(got->size(), ref.size());
  for (std::size_t i = 0; i < ref.size(); ++i) EXPECT_LT((got.value()[i].p_w_b - ref[i].p_w_b).norm(), 1e-6) << i;
}

}  // namespace
}  // namespace rtfgo

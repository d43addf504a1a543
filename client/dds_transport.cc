// The DDS transport of rtfgo::Client (Cyclone DDS C API, proto/dds_wire.h).
//
// Ingest: a batch is published on rtfgo_imu_batch / rtfgo_gnss_batch (a mixed
// batch as an IMU batch then a GNSS batch, two sequence numbers) and its
// rtfgo_ingest_ack awaited; without an ack in time the SAME batch (same seq)
// is re-published, with a doubling wait, and the server acknowledges a repeat
// as a duplicate instead of applying it twice. 429/503 acks are retried too.
// Sessions and queries: rtfgo_session_request / rtfgo_session_reply with a
// per-client id and request ids; the server answers a repeated request id
// from its cache, so re-sent requests are not applied twice either.
// One reader thread takes acks, replies and the estimate topics.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <limits>
#include <map>
#include <mutex>
#include <random>
#include <thread>
#include <unistd.h>

#include "client/transport.h"
#include "client/wire.h"
#include "proto/dds_wire.h"

namespace rtfgo::client_internal {
namespace {

namespace topics = dds_wire::topics;

struct Reply {
  int status = 0;
  std::string message;
  std::vector<Estimate> estimates;
};

Status replyError(int status, const char* code, const char* message) {
  std::string m = code;
  if (*message != '\0') m += std::string(m.empty() ? "" : ": ") + message;
  return client_wire::statusFromHttp(status, m);
}

class DdsTransport final : public Transport {
 public:
  DdsTransport(ClientOptions o, std::unique_ptr<Transport> http) : options_(std::move(o)), http_(std::move(http)) {}

  ~DdsTransport() override {
    stop_ = true;
    if (guard_ > 0) dds_set_guardcondition(guard_, true);
    if (thread_.joinable()) thread_.join();
    participant_.reset();
  }

  Status open(int domain) {
    dds_wire::NetworkConfig net;
    net.interface_name = options_.dds_interface;
    net.peer = options_.dds_peer;
    net.config_file = options_.dds_config_file;
    Result<std::unique_ptr<dds_wire::Participant>> p = dds_wire::Participant::create(domain, net);
    if (!p.ok()) return p.status();
    participant_ = std::move(p.value());
    const dds_entity_t pp = participant_->handle();
    dds_qos_t* in = dds_wire::inputQos();  // writers of inputs; KEEP_ALL readers of outputs
    imu_w_ = dds_create_writer(pp, dds_wire::createTopic(pp, &rtfgo_dds_ImuBatch_desc, topics::kImuTopic), in, nullptr);
    gnss_w_ = dds_create_writer(pp, dds_wire::createTopic(pp, &rtfgo_dds_GnssBatch_desc, topics::kGnssTopic), in, nullptr);
    req_w_ = dds_create_writer(
        pp, dds_wire::createTopic(pp, &rtfgo_dds_SessionRequest_desc, topics::kSessionRequestTopic), in, nullptr);
    ack_r_ = dds_create_reader(pp, dds_wire::createTopic(pp, &rtfgo_dds_IngestAck_desc, topics::kAckTopic), in, nullptr);
    rep_r_ = dds_create_reader(
        pp, dds_wire::createTopic(pp, &rtfgo_dds_SessionReply_desc, topics::kSessionReplyTopic), in, nullptr);
    cur_r_ = dds_create_reader(pp, dds_wire::createTopic(pp, &rtfgo_dds_Estimate_desc, topics::kCurrentTopic), in, nullptr);
    sm_r_ = dds_create_reader(pp, dds_wire::createTopic(pp, &rtfgo_dds_Estimate_desc, topics::kSmoothedTopic), in, nullptr);
    dds_delete_qos(in);
    for (dds_entity_t e : {imu_w_, gnss_w_, req_w_, ack_r_, rep_r_, cur_r_, sm_r_}) {
      if (e < 0) return Status(StatusCode::kIoError, std::string("creating DDS readers/writers: ") + dds_strretcode(e));
    }
    waitset_ = dds_create_waitset(pp);
    guard_ = dds_create_guardcondition(pp);
    dds_waitset_attach(waitset_, guard_, 0);
    int i = 1;
    for (dds_entity_t r : {ack_r_, rep_r_, cur_r_, sm_r_}) {
      dds_waitset_attach(waitset_, dds_create_readcondition(r, DDS_ANY_STATE), i++);
    }
    std::random_device rd;
    client_id_ = "c" + std::to_string(getpid()) + "-" + std::to_string(rd()) + "-" + std::to_string(rd());
    thread_ = std::thread([this] { readLoop(); });
    return Status::Ok();
  }

  Status createSession(const std::string& vehicle_id, const std::string& body_json) override {
    rtfgo_dds_SessionRequest q = request("create", vehicle_id);
    std::string body = body_json;
    q.body_json = body.data();
    Result<Reply> r = call(&q, vehicle_id);
    return r.ok() ? Status::Ok() : r.status();
  }

  Status deleteSession(const std::string& vehicle_id) override {
    rtfgo_dds_SessionRequest q = request("delete", vehicle_id);
    Result<Reply> r = call(&q, vehicle_id);
    return r.ok() ? Status::Ok() : r.status();
  }

  Result<Estimate> estimate(const std::string& vehicle_id, std::optional<TimeNs> t_ns) override {
    rtfgo_dds_SessionRequest q = request("estimate", vehicle_id);
    q.has_t = t_ns.has_value();
    q.t_ns = t_ns.value_or(0);
    Result<Reply> r = call(&q, vehicle_id);
    if (!r.ok()) return r.status();
    if (r->estimates.size() != 1) return Status(StatusCode::kParseError, "DDS estimate reply without one estimate");
    return r->estimates.front();
  }

  Result<std::vector<Estimate>> trajectory(const std::string& vehicle_id, TrajectoryKind kind,
                                           std::optional<TimeNs> from_ns, std::optional<TimeNs> to_ns) override {
    rtfgo_dds_SessionRequest q = request("trajectory", vehicle_id);
    dds_wire::copyString(q.kind, kind == TrajectoryKind::kRealtime ? "realtime" : "smoothed");
    q.from_ns = from_ns.value_or(std::numeric_limits<TimeNs>::min());
    q.to_ns = to_ns.value_or(std::numeric_limits<TimeNs>::max());
    Result<Reply> r = call(&q, vehicle_id);
    if (!r.ok()) return r.status();
    return std::move(r.value().estimates);
  }

  Result<std::string> trajectoryText(const std::string& vehicle_id, TrajectoryKind kind, TrajectoryFormat format,
                                     std::optional<TimeNs> from_ns, std::optional<TimeNs> to_ns) override {
    if (http_ == nullptr) {
      return Status(StatusCode::kFailedPrecondition,
                    "trajectoryText over DDS needs an HTTP server: set ClientOptions::http_url "
                    "(DDS carries trajectories as estimates: use trajectory())");
    }
    return http_->trajectoryText(vehicle_id, kind, format, from_ns, to_ns);
  }

  Result<IngestReply> ingest(const std::string& vehicle_id, Route route, const SeqSource& next_seq,
                             const std::vector<ImuSample>& imu, const std::vector<GnssFix>& gnss,
                             bool end_of_stream) override {
    if (vehicle_id.empty() || vehicle_id.size() > 64) {
      return Status(StatusCode::kInvalidArgument, "vehicle id: 1..64 characters");
    }
    const bool send_imu = route == Route::kImu || (route == Route::kMixed && (!imu.empty() || gnss.empty()));
    const bool send_gnss = route == Route::kGnss || (route == Route::kMixed && !gnss.empty());
    {
      std::lock_guard<std::mutex> l(mu_);
      own_vehicles_[vehicle_id];  // remember its current estimates from now on
    }
    IngestReply total;
    total.duplicate = true;
    if (send_imu) {
      Result<Ack> a = publishImu(vehicle_id, next_seq(), imu, end_of_stream && !send_gnss);
      if (!a.ok()) return a.status();
      merge(a.value(), &total);
    }
    if (send_gnss) {
      Result<Ack> a = publishGnss(vehicle_id, next_seq(), gnss, end_of_stream);
      if (!a.ok()) return a.status();
      merge(a.value(), &total);
    }
    total.finished = end_of_stream;
    std::lock_guard<std::mutex> l(mu_);
    const auto cur = own_vehicles_.find(vehicle_id);
    if (cur != own_vehicles_.end() && cur->second.seq == total.seq && cur->second.valid) total.current = cur->second.e;
    return total;
  }

  std::uint64_t retries() const override { return retries_.load() + (http_ ? http_->retries() : 0); }

  bool setEstimateSink(EstimateSink sink) override {
    std::lock_guard<std::mutex> l(sink_mu_);
    sink_ = std::move(sink);
    return true;
  }

 private:
  struct Ack {
    std::uint64_t seq = 0;
    int status = 0;
    bool duplicate = false;
    int imu_accepted = 0, gnss_accepted = 0, rejected = 0, attempts = 0;
    std::string error_code, message;
  };
  struct Current {
    bool valid = false;
    std::uint64_t seq = 0;
    Estimate e;
  };
  using AckKey = std::pair<std::string, std::uint64_t>;

  static void merge(const Ack& a, IngestReply* r) {
    r->seq = a.seq;
    r->duplicate = r->duplicate && a.duplicate;
    r->imu_accepted += a.imu_accepted;
    r->gnss_accepted += a.gnss_accepted;
    r->rejected += a.rejected;
    r->attempts = std::max(r->attempts, a.attempts);
  }

  Result<Ack> publishImu(const std::string& vid, std::uint64_t seq, const std::vector<ImuSample>& imu, bool eos) {
    rtfgo_dds_ImuBatch m;
    std::memset(&m, 0, sizeof m);
    dds_wire::copyString(m.vehicle_id, vid);
    m.seq = seq;
    m.end_of_stream = eos;
    std::vector<rtfgo_dds_ImuSample> s(imu.size());
    for (std::size_t i = 0; i < imu.size(); ++i) s[i] = dds_wire::toDds(imu[i]);
    m.samples._length = m.samples._maximum = static_cast<std::uint32_t>(s.size());
    m.samples._buffer = s.data();
    m.samples._release = false;
    return publish(imu_w_, &m, vid, seq);
  }

  Result<Ack> publishGnss(const std::string& vid, std::uint64_t seq, const std::vector<GnssFix>& gnss, bool eos) {
    rtfgo_dds_GnssBatch m;
    std::memset(&m, 0, sizeof m);
    dds_wire::copyString(m.vehicle_id, vid);
    m.seq = seq;
    m.end_of_stream = eos;
    std::vector<rtfgo_dds_GnssFix> f(gnss.size());
    for (std::size_t i = 0; i < gnss.size(); ++i) f[i] = dds_wire::toDds(gnss[i]);
    m.fixes._length = m.fixes._maximum = static_cast<std::uint32_t>(f.size());
    m.fixes._buffer = f.data();
    m.fixes._release = false;
    return publish(gnss_w_, &m, vid, seq);
  }

  // Discovery of the server's side of both directions before the first write
  // (outputs are VOLATILE: an answer to an unmatched reader is lost).
  Status matched(dds_entity_t writer, dds_entity_t reader) {
    if (dds_wire::waitPublicationMatched(writer, options_.dds_match_timeout_s) &&
        dds_wire::waitSubscriptionMatched(reader, options_.dds_match_timeout_s)) {
      return Status::Ok();
    }
    return Status(StatusCode::kIoError, "no rtfgo-server on DDS domain " + std::to_string(participant_->domainId()) +
                                            " within " + std::to_string(options_.dds_match_timeout_s) + " s");
  }

  // Writes `sample` until a matching ack (or reply) arrives: the wait starts
  // at dds_reply_timeout_s and doubles (cap read_timeout_s); 429/503 answers
  // back off (backoff_*) and re-send. `wait(timeout)` returns the answer if any.
  template <class T, class Wait>
  Result<T> exchange(dds_entity_t writer, const void* sample, Wait wait, const std::string& what) {
    const int attempts = std::max(1, options_.max_attempts);
    double timeout_s = options_.dds_reply_timeout_s, backoff_s = options_.backoff_initial_s;
    std::string last = "no answer";
    for (int a = 1; a <= attempts; ++a) {
      if (a > 1) retries_.fetch_add(1);
      const dds_return_t rc = dds_write(writer, sample);
      if (rc != DDS_RETCODE_OK) {
        last = std::string("dds_write: ") + dds_strretcode(rc);
      } else if (std::optional<T> got = wait(timeout_s)) {
        if (got->status != 429 && got->status != 503) {
          got->attempts = a;
          return std::move(*got);
        }
        last = "HTTP " + std::to_string(got->status) + " " + got->message;
        std::this_thread::sleep_for(std::chrono::duration<double>(backoff_s));
        backoff_s = std::min(options_.backoff_max_s, 2.0 * backoff_s);
        continue;
      } else {
        last = "no answer within " + std::to_string(timeout_s) + " s";
      }
      timeout_s = std::min(std::max(options_.read_timeout_s, options_.dds_reply_timeout_s), 2.0 * timeout_s);
    }
    return Status(StatusCode::kIoError, "gave up after " + std::to_string(attempts) + " attempts (" + what + "): " + last);
  }

  Result<Ack> publish(dds_entity_t writer, const void* sample, const std::string& vid, std::uint64_t seq) {
    if (Status s = matched(writer, ack_r_); !s.ok()) return s;
    const AckKey key{vid, seq};
    {
      std::lock_guard<std::mutex> l(mu_);
      acks_[key].reset();
    }
    auto wait = [&](double timeout_s) -> std::optional<Ack> {
      std::unique_lock<std::mutex> l(mu_);
      cv_.wait_for(l, std::chrono::duration<double>(timeout_s), [&] { return acks_[key].has_value() || stop_; });
      std::optional<Ack> got = std::move(acks_[key]);
      acks_[key].reset();
      return got;
    };
    Result<Ack> r = exchange<Ack>(writer, sample, wait, vid + " seq " + std::to_string(seq));
    {
      std::lock_guard<std::mutex> l(mu_);
      acks_.erase(key);
    }
    if (!r.ok()) return r;
    if (r->status != 200) return replyError(r->status, r->error_code.c_str(), r->message.c_str());
    return r;
  }

  rtfgo_dds_SessionRequest request(const char* op, const std::string& vid) {
    rtfgo_dds_SessionRequest q;
    std::memset(&q, 0, sizeof q);
    dds_wire::copyString(q.client_id, client_id_);
    q.request_id = next_request_.fetch_add(1) + 1;
    dds_wire::copyString(q.op, op);
    dds_wire::copyString(q.vehicle_id, vid);
    q.body_json = empty_;
    return q;
  }

  struct Answer {
    int status = 0;
    int attempts = 0;
    std::string code, message;
    std::vector<Estimate> estimates;
  };

  Result<Reply> call(rtfgo_dds_SessionRequest* q, const std::string& vid) {
    if (vid.empty() || vid.size() > 64) return Status(StatusCode::kInvalidArgument, "vehicle id: 1..64 characters");
    if (Status s = matched(req_w_, rep_r_); !s.ok()) return s;
    const std::uint64_t id = q->request_id;
    {
      std::lock_guard<std::mutex> l(mu_);
      replies_[id].reset();
    }
    auto wait = [&](double timeout_s) -> std::optional<Answer> {
      std::unique_lock<std::mutex> l(mu_);
      cv_.wait_for(l, std::chrono::duration<double>(timeout_s), [&] { return replies_[id].has_value() || stop_; });
      std::optional<Answer> got = std::move(replies_[id]);
      replies_[id].reset();
      return got;
    };
    Result<Answer> r = exchange<Answer>(req_w_, q, wait, std::string(q->op) + " " + q->vehicle_id);
    {
      std::lock_guard<std::mutex> l(mu_);
      replies_.erase(id);
    }
    if (!r.ok()) return r.status();
    if (r->status < 200 || r->status >= 300) return replyError(r->status, r->code.c_str(), r->message.c_str());
    return Reply{r->status, r->message, std::move(r.value().estimates)};
  }

  void readLoop() {
    while (!stop_) {
      dds_attach_t triggered[5];
      (void)dds_waitset_wait(waitset_, triggered, 5, DDS_MSECS(200));
      if (stop_) break;
      takeAcks();
      takeReplies();
      takeEstimates(cur_r_, true);
      takeEstimates(sm_r_, false);
    }
  }

  void takeAcks() {
    bool any = false;
    dds_wire::takeAll<rtfgo_dds_IngestAck>(ack_r_, [&](const rtfgo_dds_IngestAck& m) {
      std::lock_guard<std::mutex> l(mu_);
      const auto it = acks_.find(AckKey{m.vehicle_id, m.seq});
      if (it == acks_.end() || it->second.has_value()) return;  // not ours, or already answered
      Ack a;
      a.seq = m.seq;
      a.status = m.status;
      a.duplicate = m.duplicate;
      a.imu_accepted = static_cast<int>(m.imu_accepted);
      a.gnss_accepted = static_cast<int>(m.gnss_accepted);
      a.rejected = static_cast<int>(m.rejected);
      a.error_code = m.error_code;
      a.message = m.message;
      it->second = std::move(a);
      any = true;
    });
    if (any) cv_.notify_all();
  }

  void takeReplies() {
    bool any = false;
    dds_wire::takeAll<rtfgo_dds_SessionReply>(rep_r_, [&](const rtfgo_dds_SessionReply& m) {
      if (client_id_ != m.client_id) return;
      std::lock_guard<std::mutex> l(mu_);
      const auto it = replies_.find(m.request_id);
      if (it == replies_.end() || it->second.has_value()) return;
      Answer a;
      a.status = m.status;
      a.code = m.error_code;
      a.message = m.message;
      a.estimates.reserve(m.estimates._length);
      for (std::uint32_t k = 0; k < m.estimates._length; ++k) a.estimates.push_back(dds_wire::fromDds(m.estimates._buffer[k]));
      it->second = std::move(a);
      any = true;
    });
    if (any) cv_.notify_all();
  }

  void takeEstimates(dds_entity_t reader, bool current) {
    std::vector<std::pair<std::string, Estimate>> got;
    dds_wire::takeAll<rtfgo_dds_Estimate>(reader, [&](const rtfgo_dds_Estimate& m) {
      got.emplace_back(m.vehicle_id, dds_wire::fromDds(m));
      if (!current) return;
      std::lock_guard<std::mutex> l(mu_);
      const auto it = own_vehicles_.find(m.vehicle_id);
      if (it != own_vehicles_.end()) it->second = Current{true, m.seq, got.back().second};
    });
    std::lock_guard<std::mutex> l(sink_mu_);
    if (!sink_) return;
    for (const auto& [vid, e] : got) sink_(vid, e);
  }

  ClientOptions options_;
  std::unique_ptr<Transport> http_;
  std::unique_ptr<dds_wire::Participant> participant_;
  dds_entity_t imu_w_ = 0, gnss_w_ = 0, req_w_ = 0, ack_r_ = 0, rep_r_ = 0, cur_r_ = 0, sm_r_ = 0;
  dds_entity_t waitset_ = 0, guard_ = 0;
  std::string client_id_;
  char empty_[1] = {'\0'};  // body_json of requests without a body
  std::atomic<std::uint64_t> next_request_{0}, retries_{0};
  std::atomic<bool> stop_{false};
  std::mutex mu_;  // acks_, replies_, own_vehicles_
  std::condition_variable cv_;
  std::map<AckKey, std::optional<Ack>> acks_;            // awaited acks
  std::map<std::uint64_t, std::optional<Answer>> replies_;  // awaited replies
  std::map<std::string, Current> own_vehicles_;          // newest current estimate of vehicles sent to
  std::mutex sink_mu_;
  EstimateSink sink_;
  std::thread thread_;
};

}  // namespace

Result<std::unique_ptr<Transport>> makeDdsTransport(int domain, const ClientOptions& options,
                                                    std::unique_ptr<Transport> http) {
  auto t = std::make_unique<DdsTransport>(options, std::move(http));
  if (Status s = t->open(domain); !s.ok()) return s;
  return std::unique_ptr<Transport>(std::move(t));
}

}  // namespace rtfgo::client_internal

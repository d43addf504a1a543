// The DDS transport of rtfgo::Client (Cyclone DDS C API, proto/dds_wire.h).
// Private to rtfgo_client (transport.h: makeDdsTransport).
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
//
// Its members by concept:
//   dds_transport.cc  participant, readers/writers, the Transport operations
//                     (requests, ingest routing, batch messages)
//   dds_exchange.cc   the request/answer protocol: discovery, re-publishing
//                     with doubling waits and backoff, awaiting acks / replies
//   dds_reader.cc     the reader thread: acks, replies, estimate topics
#pragma once

#include <atomic>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "client/transport.h"
#include "proto/dds_wire.h"

namespace rtfgo::client_internal {

class DdsTransport final : public Transport {
 public:
  DdsTransport(ClientOptions o, std::unique_ptr<Transport> http) : options_(std::move(o)), http_(std::move(http)) {}
  ~DdsTransport() override;

  Status open(int domain);

  Status createSession(const std::string& vehicle_id, const std::string& body_json) override;
  Status deleteSession(const std::string& vehicle_id) override;
  Result<std::uint64_t> lastSeq(const std::string& vehicle_id) override;
  Result<Estimate> estimate(const std::string& vehicle_id, std::optional<TimeNs> t_ns) override;
  Result<std::vector<Estimate>> trajectory(const std::string& vehicle_id, TrajectoryKind kind,
                                           std::optional<TimeNs> from_ns, std::optional<TimeNs> to_ns) override;
  Result<std::string> trajectoryText(const std::string& vehicle_id, TrajectoryKind kind, TrajectoryFormat format,
                                     std::optional<TimeNs> from_ns, std::optional<TimeNs> to_ns) override;
  Result<IngestReply> ingest(const std::string& vehicle_id, Route route, const SeqSource& next_seq,
                             const std::vector<ImuSample>& imu, const std::vector<GnssFix>& gnss,
                             bool end_of_stream) override;

  std::uint64_t retries() const override { return retries_.load() + (http_ ? http_->retries() : 0); }

  bool setEstimateSink(EstimateSink sink) override;

 private:
  struct Reply {
    int status = 0;
    std::string message;
    std::vector<Estimate> estimates;
    std::uint64_t last_seq = 0;
  };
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
  struct Answer {
    int status = 0;
    int attempts = 0;
    std::string code, message;
    std::vector<Estimate> estimates;
    std::uint64_t last_seq = 0;
  };

  static void merge(const Ack& a, IngestReply* r);
  Result<Ack> publishImu(const std::string& vid, std::uint64_t seq, const std::vector<ImuSample>& imu, bool eos);
  Result<Ack> publishGnss(const std::string& vid, std::uint64_t seq, const std::vector<GnssFix>& gnss, bool eos);
  rtfgo_dds_SessionRequest request(const char* op, const std::string& vid);

  // dds_exchange.cc
  Status matched(dds_entity_t writer, dds_entity_t reader);
  template <class T, class Wait>
  Result<T> exchange(dds_entity_t writer, const void* sample, Wait wait, const std::string& what);
  template <class Map>  // Map: acks_ or replies_
  Result<typename Map::mapped_type::value_type> exchangeFor(Map* slots, const typename Map::key_type& key,
                                                            dds_entity_t writer, const void* sample,
                                                            const std::string& what);
  Result<Ack> publish(dds_entity_t writer, const void* sample, const std::string& vid, std::uint64_t seq);
  Result<Reply> call(rtfgo_dds_SessionRequest* q, const std::string& vid);

  // dds_reader.cc
  void readLoop();
  void takeAcks();
  void takeReplies();
  void takeEstimates(dds_entity_t reader, bool current);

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

}  // namespace rtfgo::client_internal

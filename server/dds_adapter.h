// DDS adapter (Cyclone DDS 0.10 C API, types from proto/rtfgo.idl) over the
// Service. Inputs: topics rtfgo_imu_batch / rtfgo_gnss_batch (keyed by
// vehicle_id, RELIABLE, KEEP_ALL within resource limits). Outputs:
// rtfgo_estimate_current (KEEP_LAST 1), rtfgo_estimate_smoothed (KEEP_LAST 64),
// rtfgo_ingest_ack (KEEP_LAST 16), all RELIABLE and VOLATILE (proto/README.md).
// Session control and queries: rtfgo_session_request in, rtfgo_session_reply
// out (create / delete / estimate / trajectory, answered on the reader thread).
// Topic names, QoS, the embedded config and conversions: proto/dds_wire.h.
//
// Receive path (config.dds_ingest_on_receive, default): the IMU and GNSS
// readers have a data-available listener, so batches are taken on the thread
// that delivers them (Cyclone's receive thread; the writer's own thread for a
// writer in this process) and queued on their session's worker at once: no
// wake-up of an adapter thread per batch (fewer context switches and less CPU
// under load: docs/RESULTS.md, Server load). The ingest itself stays
// on the workers: run inline, ~10k cheap batches/s would saturate the one
// delivering thread. Session requests stay on the adapter's waitset thread
// (they wait for workers). dds_ingest_on_receive false: that thread takes
// the batches too (one more wake-up per batch; kept for comparison).
//
// Network: loopback only by default. The Cyclone config is embedded (interface
// config.dds_interface = "lo", multicast off, unicast peer 127.0.0.1) and passed
// to dds_create_domain(); if the interface is missing, creation fails - it never
// falls back to another interface. config.dds_config_file replaces the
// embedded XML entirely (an operator's explicit choice).
#pragma once

#include <atomic>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "proto/dds_wire.h"
#include "server/reply_cache.h"
#include "server/service.h"

namespace rtfgo::server {

// The names and QoS live in the shared wire layer (proto/dds_wire.h); these
// aliases keep the adapter's older spelling working.
namespace dds_names = rtfgo::dds_wire::topics;
inline dds_qos_t* ddsInputQos() { return dds_wire::inputQos(); }
inline dds_qos_t* ddsOutputQos(int history_depth) { return dds_wire::outputQos(history_depth); }

class DdsAdapter {
 public:
  static Result<std::unique_ptr<DdsAdapter>> create(Service* service);
  ~DdsAdapter();  // stops the reader thread and deletes the domain
  DdsAdapter(const DdsAdapter&) = delete;
  DdsAdapter& operator=(const DdsAdapter&) = delete;

  // The embedded loopback-only Cyclone XML for a config.
  static std::string embeddedConfigXml(const ServerConfig& config);
  dds_domainid_t domainId() const { return domain_id_; }
  std::uint64_t batchesReceived() const { return received_.load(); }

 private:
  explicit DdsAdapter(Service* service) : service_(service) {}
  struct Received {
    dds_time_t source_ts;
    std::string vehicle_id;
    IngestBatch batch;
  };
  void readLoop();
  void takeImu(dds_entity_t reader, std::vector<Received>* out);
  void takeGnss(dds_entity_t reader, std::vector<Received>* out);
  // Data-available listeners of the IMU / GNSS reader (arg = the adapter).
  // Cyclone runs a reader's listener one call at a time, so per-reader order holds.
  static void onImuData(dds_entity_t reader, void* arg);
  static void onGnssData(dds_entity_t reader, void* arg);
  void submitAll(std::vector<Received>* got);
  void submit(const std::string& vehicle_id, IngestBatch batch);
  void takeRequests();
  void answer(const rtfgo_dds_SessionRequest& req);

  Service* service_;
  dds_domainid_t domain_id_ = 0;
  std::unique_ptr<dds_wire::Participant> participant_;
  dds_entity_t waitset_ = 0, guard_ = 0;
  dds_entity_t imu_reader_ = 0, gnss_reader_ = 0, request_reader_ = 0, imu_cond_ = 0, gnss_cond_ = 0, request_cond_ = 0;
  dds_entity_t current_writer_ = 0, smoothed_writer_ = 0, ack_writer_ = 0, reply_writer_ = 0;
  // The last reply per client id: a re-sent request (same id) is answered
  // again from here instead of being applied twice; at most 4096 clients, the
  // least recently used evicted first. Reader thread only.
  struct CachedReply {
    std::uint64_t request_id = 0;
    int status = 0;
    std::string error_code, message;
    std::vector<rtfgo_dds_Estimate> estimates;
    std::uint64_t last_seq = 0;
  };
  ReplyCache<CachedReply> replies_{4096};
  bool on_receive_ = false;  // ingest from the listener (config.dds_ingest_on_receive)
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> received_{0};
  std::thread thread_;
};

}  // namespace rtfgo::server

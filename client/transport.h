// The transports behind rtfgo::Client (private to rtfgo_client): the same
// operations over HTTP (client/http_transport.cc) and DDS
// (client/dds_transport.h). The Client owns the sequence numbers and the
// subscriptions; a transport moves one request and does its retries.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "rtfgo/client.h"

namespace rtfgo::client_internal {

// Which HTTP route a batch is for (/imu, /gnss, /measurements).
enum class Route { kImu, kGnss, kMixed };
// Hands out the session's next sequence number (a DDS mixed batch takes two:
// one IMU and one GNSS batch).
using SeqSource = std::function<std::uint64_t()>;
// Every estimate a transport receives unasked (DDS topics), any vehicle.
using EstimateSink = std::function<void(const std::string& vehicle_id, const Estimate& estimate)>;

class Transport {
 public:
  virtual ~Transport() = default;
  // Ok, or why every call fails (a malformed URL).
  virtual Status initStatus() const { return Status::Ok(); }
  // body_json: client_wire::sessionBody (the POST /v1/sessions body).
  virtual Status createSession(const std::string& vehicle_id, const std::string& body_json) = 0;
  virtual Status deleteSession(const std::string& vehicle_id) = 0;
  // The session's last applied sequence number (GET /v1/sessions/{id}: last_seq).
  virtual Result<std::uint64_t> lastSeq(const std::string& vehicle_id) {
    (void)vehicle_id;
    return Status(StatusCode::kFailedPrecondition, "client: resuming a session needs HTTP");
  }
  virtual Result<IngestReply> ingest(const std::string& vehicle_id, Route route, const SeqSource& next_seq,
                                     const std::vector<ImuSample>& imu, const std::vector<GnssFix>& gnss,
                                     bool end_of_stream) = 0;
  virtual Result<Estimate> estimate(const std::string& vehicle_id, std::optional<TimeNs> t_ns) = 0;
  virtual Result<std::vector<Estimate>> trajectory(const std::string& vehicle_id, TrajectoryKind kind,
                                                   std::optional<TimeNs> from_ns, std::optional<TimeNs> to_ns) = 0;
  virtual Result<std::string> trajectoryText(const std::string& vehicle_id, TrajectoryKind kind,
                                             TrajectoryFormat format, std::optional<TimeNs> from_ns,
                                             std::optional<TimeNs> to_ns) = 0;
  virtual std::uint64_t retries() const = 0;
  // Native estimate streams: installs the sink (nullptr removes it) and
  // returns true; false if the transport has none (HTTP: the Client polls).
  virtual bool setEstimateSink(EstimateSink sink) {
    (void)sink;
    return false;
  }
};

// url must start with "http://"; a malformed one gives a transport whose every
// call returns kInvalidArgument.
std::unique_ptr<Transport> makeHttpTransport(const std::string& url, const ClientOptions& options);
// Joins DDS domain `domain` with the options' network config (loopback only by
// default); http (may be null) serves trajectoryText(). The DDS transport is a
// plugin (client/dds_loader.cc): an HTTP-only program never loads Cyclone DDS.
Result<std::unique_ptr<Transport>> makeDdsTransport(int domain, const ClientOptions& options,
                                                    std::unique_ptr<Transport> http);

// The plugin: librtfgo_client_dds.so in the directory rtfgo/ beside
// librtfgo_client.so, built from the same sources (same version), exporting
// kDdsPluginEntry of type DdsPluginEntry (client/dds_transport.cc). It takes
// ownership of `http`; on failure it returns null and sets *error.
constexpr const char* kDdsPluginFile = "librtfgo_client_dds.so";
constexpr const char* kDdsPluginEntry = "rtfgo_client_dds_make_transport_v1";
using DdsPluginEntry = Transport* (*)(int domain, const ClientOptions* options, Transport* http, Status* error);

}  // namespace rtfgo::client_internal

// rtfgo::Client: the C++ client of rtfgo-server, one interface over two
// transports chosen at construction by the URL:
//  * "http://HOST:PORT" - the HTTP JSON API (proto/openapi.json);
//  * "dds://DOMAIN"     - Cyclone DDS (proto/rtfgo.idl), loopback only unless
//    ClientOptions names another interface. Everything is native over DDS
//    (sessions and queries through the rtfgo_session_request/reply topics)
//    except trajectoryText(), which needs ClientOptions::http_url. Estimates
//    over DDS carry standard deviations (diagonal covariances) and no biases.
//
// Sessions are named by vehicle id. Every ingest call (sendImu / sendGnss / sendMeasurements /
// finish) carries a per-session sequence number assigned here (1, 2, ...);
// transient failures (no connection, connection dropped, HTTP 429 or 503) are
// retried with exponential backoff re-sending the SAME sequence number, and
// the server acknowledges a repeated number as a duplicate instead of applying
// it twice (over DDS: the batch is re-published with the same seq when its ack
// does not arrive in time). Errors come back as rtfgo::Status carrying the
// server's message; nothing throws. Thread-safe: calls may come from several
// threads (HTTP requests are serialized over one keep-alive connection).
//
// subscribe(): a callback per estimate - natively over DDS (estimate topics,
// delivered on a dispatcher thread of the client), by polling over HTTP
// (ClientOptions::poll_rate_hz).
// Batching and pacing: rtfgo/buffered_sender.h.
//
// The DDS transport is a plugin, rtfgo/librtfgo_client_dds.so beside this
// library (Debian package librtfgo-client-dds), loaded by the first "dds://"
// client: an HTTP-only program never loads Cyclone DDS, and without the plugin a
// dds:// client's initStatus() says it is missing.
//
// This header pulls in no HTTP, JSON, Ceres or DDS headers (pimpl).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "rtfgo/status.h"
#include "rtfgo/time.h"
#include "rtfgo/types.h"

namespace rtfgo {

struct ClientOptions {
  double connect_timeout_s = 5.0;
  double read_timeout_s = 30.0;
  int max_attempts = 6;             // per request, first try included (>= 1)
  double backoff_initial_s = 0.05;  // wait before the 2nd attempt; doubles after each
  double backoff_max_s = 2.0;       // cap of one wait
  // HTTP: a transient failure is retried until max_attempts were made AND this
  // long has passed since the first attempt, so a server restart (the process
  // gone for a few seconds, then replaying its store) is ridden out; 0 = by
  // max_attempts only. s
  double retry_for_s = 30.0;
  std::string bearer_token;         // sent as "Authorization: Bearer ..." if not empty

  // HTTP subscriptions: polls per second of each subscription (> 0).
  double poll_rate_hz = 10.0;

  // DDS ("dds://DOMAIN") only.
  double dds_reply_timeout_s = 1.0;  // first wait for an ack/reply before re-sending; doubles per attempt
                                     // (capped at read_timeout_s), max_attempts in all
  double dds_match_timeout_s = 5.0;  // wait for the server's readers/writers to be discovered
  std::string dds_interface = "lo";  // the only network interface used (loopback by default)
  std::string dds_peer = "127.0.0.1";// unicast peer (multicast is off)
  std::string dds_config_file;       // a whole Cyclone XML instead of the embedded loopback config
  std::string http_url;              // optional "http://HOST:PORT" for trajectoryText() over DDS
};

// The server's acknowledgement of one ingest batch.
struct IngestReply {
  std::uint64_t seq = 0;
  bool duplicate = false;           // the server had this seq already (a retry)
  int imu_accepted = 0, gnss_accepted = 0;
  int rejected = 0;                 // samples the server rejected (see its log/ack)
  bool finished = false;            // end_of_stream processed
  int attempts = 1;                 // HTTP attempts this call took
  std::optional<Estimate> current;  // real-time estimate after the batch, if any
};

enum class TrajectoryKind { kRealtime, kSmoothed };
enum class TrajectoryFormat { kJson, kCsv, kPos, kGeoJson };
enum class TransportKind { kHttp, kDds };

// Called once per new estimate of a subscribed vehicle, on a thread of the
// client (never concurrently for one subscription). It may call any Client
// method, unsubscribe() included.
using EstimateCallback = std::function<void(const std::string& vehicle_id, const Estimate& estimate)>;
using SubscriptionId = std::uint64_t;

class Client {
 public:
  // url: "http://HOST:PORT" (a trailing '/' is allowed) or "dds://DOMAIN"
  // (0..232). A malformed URL makes every call return kInvalidArgument; a DDS
  // domain that cannot be joined (no such interface) makes every call return
  // that error (see initStatus()).
  explicit Client(const std::string& url, ClientOptions options = {});
  ~Client();
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  // POST /v1/sessions. options_json: estimator overrides as a JSON object text
  // (rtfgo/io/config_json.h: io::estimatorOptionsToJson(EstimatorOptions) writes
  // it from typed options), "" for the server defaults. Resets
  // this client's sequence counter of that vehicle.
  Status createSession(const std::string& vehicle_id, const std::string& options_json = "");
  Status deleteSession(const std::string& vehicle_id);
  // Continues an existing session (this client's or another's, e.g. before
  // its own restart): reads the session's last applied sequence number and
  // numbers this client's next batch of it last + 1. Returns that last seq
  // (0: nothing applied yet). The caller resumes its data after the batches
  // the server has. Over DDS a mixed batch takes two seqs (IMU, then GNSS).
  Result<std::uint64_t> resumeSession(const std::string& vehicle_id);

  Result<IngestReply> sendImu(const std::string& vehicle_id, const std::vector<ImuSample>& samples);
  Result<IngestReply> sendGnss(const std::string& vehicle_id, const std::vector<GnssFix>& fixes);
  // One batch with both streams (/measurements), optionally the last one.
  Result<IngestReply> sendMeasurements(const std::string& vehicle_id, const std::vector<ImuSample>& imu,
                                       const std::vector<GnssFix>& gnss, bool end_of_stream = false);
  // An empty end_of_stream batch: the server flushes the smoother.
  Result<IngestReply> finish(const std::string& vehicle_id);

  // GET .../estimate, at t_ns if given (else the newest).
  Result<Estimate> estimate(const std::string& vehicle_id, std::optional<TimeNs> t_ns = std::nullopt);
  // GET .../trajectory?kind=..&format=json, optionally limited to [from, to].
  Result<std::vector<Estimate>> trajectory(const std::string& vehicle_id, TrajectoryKind kind,
                                           std::optional<TimeNs> from_ns = std::nullopt,
                                           std::optional<TimeNs> to_ns = std::nullopt);
  // The same in any server format, as the body text (csv, pos, geojson, json).
  Result<std::string> trajectoryText(const std::string& vehicle_id, TrajectoryKind kind, TrajectoryFormat format,
                                     std::optional<TimeNs> from_ns = std::nullopt,
                                     std::optional<TimeNs> to_ns = std::nullopt);

  // Subscribes to the estimates of one vehicle: kind kCurrent (real time) or
  // kSmoothed. DDS: every estimate the server publishes (the current topic
  // keeps only the newest, so a slow callback may skip some). HTTP: polls
  // .../estimate (current; delivered when its time advances) or
  // .../trajectory?kind=smoothed&from=<last> (each smoothed state once);
  // polling errors (session not created yet, ...) are retried silently.
  Result<SubscriptionId> subscribe(const std::string& vehicle_id, EstimateKind kind, EstimateCallback callback);
  // After it returns the callback is not called again (unless called from
  // inside that callback: then after the callback returns). kNotFound if unknown.
  Status unsubscribe(SubscriptionId id);
  // Ends every subscription and stops the client's threads; later calls return
  // kFailedPrecondition. Idempotent; the destructor calls it.
  void shutdown();

  TransportKind transport() const;
  // Ok, or why the client cannot work (malformed URL, DDS domain not joined).
  Status initStatus() const;
  // Total retries made so far (attempts beyond the first), all calls.
  std::uint64_t retries() const;

 private:
  class Impl;
  std::shared_ptr<Impl> impl_;  // shared with the client's threads (destruction from a callback)
};

}  // namespace rtfgo

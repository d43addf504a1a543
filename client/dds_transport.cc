// DdsTransport (dds_transport.h): the participant and its readers/writers, the
// Transport operations mapped onto session requests and batch messages.
#include "client/dds_transport.h"

#include <algorithm>
#include <cstring>
#include <limits>
#include <random>
#include <unistd.h>

namespace rtfgo::client_internal {

namespace topics = dds_wire::topics;

DdsTransport::~DdsTransport() {
  stop_ = true;
  if (guard_ > 0) dds_set_guardcondition(guard_, true);
  if (thread_.joinable()) thread_.join();
  participant_.reset();
}

Status DdsTransport::open(int domain) {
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

Status DdsTransport::createSession(const std::string& vehicle_id, const std::string& body_json) {
  rtfgo_dds_SessionRequest q = request("create", vehicle_id);
  std::string body = body_json;
  q.body_json = body.data();
  Result<Reply> r = call(&q, vehicle_id);
  return r.ok() ? Status::Ok() : r.status();
}

Status DdsTransport::deleteSession(const std::string& vehicle_id) {
  rtfgo_dds_SessionRequest q = request("delete", vehicle_id);
  Result<Reply> r = call(&q, vehicle_id);
  return r.ok() ? Status::Ok() : r.status();
}

Result<std::uint64_t> DdsTransport::lastSeq(const std::string& vehicle_id) {
  rtfgo_dds_SessionRequest q = request("get", vehicle_id);
  Result<Reply> r = call(&q, vehicle_id);
  if (!r.ok()) return r.status();
  return r->last_seq;
}

Result<Estimate> DdsTransport::estimate(const std::string& vehicle_id, std::optional<TimeNs> t_ns) {
  rtfgo_dds_SessionRequest q = request("estimate", vehicle_id);
  q.has_t = t_ns.has_value();
  q.t_ns = t_ns.value_or(0);
  Result<Reply> r = call(&q, vehicle_id);
  if (!r.ok()) return r.status();
  if (r->estimates.size() != 1) return Status(StatusCode::kParseError, "DDS estimate reply without one estimate");
  return r->estimates.front();
}

Result<std::vector<Estimate>> DdsTransport::trajectory(const std::string& vehicle_id, TrajectoryKind kind,
                                                       std::optional<TimeNs> from_ns, std::optional<TimeNs> to_ns) {
  rtfgo_dds_SessionRequest q = request("trajectory", vehicle_id);
  dds_wire::copyString(q.kind, kind == TrajectoryKind::kRealtime ? "realtime" : "smoothed");
  q.from_ns = from_ns.value_or(std::numeric_limits<TimeNs>::min());
  q.to_ns = to_ns.value_or(std::numeric_limits<TimeNs>::max());
  Result<Reply> r = call(&q, vehicle_id);
  if (!r.ok()) return r.status();
  return std::move(r.value().estimates);
}

Result<std::string> DdsTransport::trajectoryText(const std::string& vehicle_id, TrajectoryKind kind,
                                                 TrajectoryFormat format, std::optional<TimeNs> from_ns,
                                                 std::optional<TimeNs> to_ns) {
  if (http_ == nullptr) {
    return Status(StatusCode::kFailedPrecondition,
                  "trajectoryText over DDS needs an HTTP server: set ClientOptions::http_url "
                  "(DDS carries trajectories as estimates: use trajectory())");
  }
  return http_->trajectoryText(vehicle_id, kind, format, from_ns, to_ns);
}

Result<IngestReply> DdsTransport::ingest(const std::string& vehicle_id, Route route, const SeqSource& next_seq,
                                         const std::vector<ImuSample>& imu, const std::vector<GnssFix>& gnss,
                                         bool end_of_stream) {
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

bool DdsTransport::setEstimateSink(EstimateSink sink) {
  std::lock_guard<std::mutex> l(sink_mu_);
  sink_ = std::move(sink);
  return true;
}

void DdsTransport::merge(const Ack& a, IngestReply* r) {
  r->seq = a.seq;
  r->duplicate = r->duplicate && a.duplicate;
  r->imu_accepted += a.imu_accepted;
  r->gnss_accepted += a.gnss_accepted;
  r->rejected += a.rejected;
  r->attempts = std::max(r->attempts, a.attempts);
}

namespace {

// A batch message (rtfgo_dds_ImuBatch / rtfgo_dds_GnssBatch) around the wire form of
// `items`, which `wire` holds: the message borrows its buffer (_release = false).
template <typename Msg, typename Seq, typename Item, typename Wire>
Msg batchMessage(const std::string& vid, std::uint64_t seq, bool eos, const std::vector<Item>& items,
                 std::vector<Wire>* wire, Seq Msg::*field) {
  Msg m;
  std::memset(&m, 0, sizeof m);
  dds_wire::copyString(m.vehicle_id, vid);
  m.seq = seq;
  m.end_of_stream = eos;
  wire->resize(items.size());
  for (std::size_t i = 0; i < items.size(); ++i) (*wire)[i] = dds_wire::toDds(items[i]);
  (m.*field)._length = (m.*field)._maximum = static_cast<std::uint32_t>(wire->size());
  (m.*field)._buffer = wire->data();
  (m.*field)._release = false;
  return m;
}

}  // namespace

Result<DdsTransport::Ack> DdsTransport::publishImu(const std::string& vid, std::uint64_t seq,
                                                   const std::vector<ImuSample>& imu, bool eos) {
  std::vector<rtfgo_dds_ImuSample> wire;
  const rtfgo_dds_ImuBatch m = batchMessage(vid, seq, eos, imu, &wire, &rtfgo_dds_ImuBatch::samples);
  return publish(imu_w_, &m, vid, seq);
}

Result<DdsTransport::Ack> DdsTransport::publishGnss(const std::string& vid, std::uint64_t seq,
                                                    const std::vector<GnssFix>& gnss, bool eos) {
  std::vector<rtfgo_dds_GnssFix> wire;
  const rtfgo_dds_GnssBatch m = batchMessage(vid, seq, eos, gnss, &wire, &rtfgo_dds_GnssBatch::fixes);
  return publish(gnss_w_, &m, vid, seq);
}

rtfgo_dds_SessionRequest DdsTransport::request(const char* op, const std::string& vid) {
  rtfgo_dds_SessionRequest q;
  std::memset(&q, 0, sizeof q);
  dds_wire::copyString(q.client_id, client_id_);
  q.request_id = next_request_.fetch_add(1) + 1;
  dds_wire::copyString(q.op, op);
  dds_wire::copyString(q.vehicle_id, vid);
  q.body_json = empty_;
  return q;
}

}  // namespace rtfgo::client_internal

// The plugin's entry point (client/transport.h: kDdsPluginEntry), looked up by
// name with dlsym, hence C linkage.
extern "C" __attribute__((visibility("default"))) rtfgo::client_internal::Transport* rtfgo_client_dds_make_transport_v1(
    int domain, const rtfgo::ClientOptions* options, rtfgo::client_internal::Transport* http, rtfgo::Status* error) {
  using rtfgo::client_internal::DdsTransport;
  auto t = std::make_unique<DdsTransport>(*options, std::unique_ptr<rtfgo::client_internal::Transport>(http));
  if (rtfgo::Status s = t->open(domain); !s.ok()) {
    *error = s;
    return nullptr;
  }
  return t.release();
}

// DdsTransport (dds_transport.h), the reader thread: takes acks and replies
// into the awaited maps (dds_exchange.cc waits on them) and the estimate
// topics into the current estimates and the sink.
#include "client/dds_transport.h"

namespace rtfgo::client_internal {

void DdsTransport::readLoop() {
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

void DdsTransport::takeAcks() {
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

void DdsTransport::takeReplies() {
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
    a.last_seq = m.last_seq;
    a.estimates.reserve(m.estimates._length);
    for (std::uint32_t k = 0; k < m.estimates._length; ++k) a.estimates.push_back(dds_wire::fromDds(m.estimates._buffer[k]));
    it->second = std::move(a);
    any = true;
  });
  if (any) cv_.notify_all();
}

void DdsTransport::takeEstimates(dds_entity_t reader, bool current) {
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

}  // namespace rtfgo::client_internal

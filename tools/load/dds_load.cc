// DDS driver of rtfgo-load: one writer thread walks a min-heap of every
// vehicle's next due batch and writes an ImuBatch (plus a GnssBatch when the
// batch carries fixes). Acknowledgements and current estimates are taken by a
// data-available listener on the thread that delivers them (Cyclone's receive
// thread, or the server's writing thread when it runs in this process): the
// arrival time is stamped without waking a reader thread per sample, so the
// tester's own wake-ups do not compete with the server for the CPU.
// (--dds-reader waitset: one reader thread woken through a waitset, as before.)
// Ingest latency = write -> ack; sample-to-estimate = scheduled send -> the
// current estimate of that seq arrives.
#include <dds/dds.h>

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <queue>
#include <thread>

#include "proto/dds_wire.h"
#include "tools/load/drivers.h"

namespace rtfgo::load {
namespace {

struct Due {
  std::int64_t due_ns;
  std::size_t vehicle;
  std::size_t batch;
  bool operator>(const Due& o) const { return due_ns > o.due_ns; }
};

// "prefix-123" -> 123 (SIZE_MAX if malformed).
std::size_t vehicleIndex(const char* id) {
  const char* dash = std::strrchr(id, '-');
  if (dash == nullptr || dash[1] == '\0') return SIZE_MAX;
  char* end = nullptr;
  const unsigned long v = std::strtoul(dash + 1, &end, 10);
  return end != nullptr && *end == '\0' ? static_cast<std::size_t>(v) : SIZE_MAX;
}

class DdsRun {
 public:
  DdsRun(const Workload& w, dds_entity_t pp, Recorder* rec, bool listener)
      : w_(w), pp_(pp), rec_(rec), listener_(listener) {}

  Status open() {
    dds_qos_t* in = dds_wire::inputQos();
    imu_w_ = dds_create_writer(pp_, dds_wire::createTopic(pp_, &rtfgo_dds_ImuBatch_desc, dds_wire::topics::kImuTopic),
                               in, nullptr);
    gnss_w_ = dds_create_writer(
        pp_, dds_wire::createTopic(pp_, &rtfgo_dds_GnssBatch_desc, dds_wire::topics::kGnssTopic), in, nullptr);
    // Readers of outputs that must see every sample use the input QoS (dds_wire.h).
    dds_listener_t* on_cur = nullptr;
    dds_listener_t* on_ack = nullptr;
    if (listener_) {
      on_cur = dds_create_listener(this);
      on_ack = dds_create_listener(this);
      dds_lset_data_available(on_cur, [](dds_entity_t r, void* self) { static_cast<DdsRun*>(self)->takeEstimates(r); });
      dds_lset_data_available(on_ack, [](dds_entity_t r, void* self) { static_cast<DdsRun*>(self)->takeAcks(r); });
    }
    cur_r_ = dds_create_reader(
        pp_, dds_wire::createTopic(pp_, &rtfgo_dds_Estimate_desc, dds_wire::topics::kCurrentTopic), in, on_cur);
    ack_r_ = dds_create_reader(pp_, dds_wire::createTopic(pp_, &rtfgo_dds_IngestAck_desc, dds_wire::topics::kAckTopic),
                               in, on_ack);
    dds_delete_qos(in);
    if (on_cur != nullptr) dds_delete_listener(on_cur);
    if (on_ack != nullptr) dds_delete_listener(on_ack);
    for (dds_entity_t e : {imu_w_, gnss_w_, cur_r_, ack_r_}) {
      if (e < 0) return Status(StatusCode::kIoError, std::string("creating DDS readers/writers: ") + dds_strretcode(e));
    }
    if (!dds_wire::waitPublicationMatched(imu_w_, 10.0) || !dds_wire::waitPublicationMatched(gnss_w_, 10.0) ||
        !dds_wire::waitSubscriptionMatched(ack_r_, 10.0) || !dds_wire::waitSubscriptionMatched(cur_r_, 10.0)) {
      return Status(StatusCode::kIoError, "no rtfgo-server matched on the DDS domain within 10 s");
    }
    waitset_ = dds_create_waitset(pp_);
    guard_ = dds_create_guardcondition(pp_);
    dds_waitset_attach(waitset_, guard_, 0);
    if (!listener_) {  // a read condition would stay triggered while a listener takes
      dds_waitset_attach(waitset_, dds_create_readcondition(cur_r_, DDS_ANY_STATE), 1);
      dds_waitset_attach(waitset_, dds_create_readcondition(ack_r_, DDS_ANY_STATE), 2);
    }
    return Status::Ok();
  }

  // Waitset mode only (with listeners the thread just waits for stop()).
  void readLoop() {
    while (!stop_.load()) {
      dds_attach_t trig[3];
      (void)dds_waitset_wait(waitset_, trig, 3, DDS_MSECS(100));
      if (listener_) continue;
      takeEstimates(cur_r_);
      takeAcks(ack_r_);
    }
  }

  // Everything available now (dds_wire::takeAll: loaned samples, in chunks).
  void takeEstimates(dds_entity_t reader) {
    dds_wire::takeAll<rtfgo_dds_Estimate>(reader, [&](const rtfgo_dds_Estimate& e) {
      if (BatchRecord* r = record(e.vehicle_id, e.seq)) {
        rec_->estimated(r, monoNs(), e.latency.queue_s, e.latency.process_s, /*with_fix=*/e.seq % 2 == 0);
      }
    });
  }
  void takeAcks(dds_entity_t reader) {
    dds_wire::takeAll<rtfgo_dds_IngestAck>(reader, [&](const rtfgo_dds_IngestAck& a) {
      BatchRecord* r = record(a.vehicle_id, a.seq);
      if (r == nullptr) return;
      if (a.status == 200) {
        rec_->acked(r, monoNs(), a.imu_accepted + a.gnss_accepted, a.rejected, a.duplicate);
      } else {
        rec_->error(r, "dds_" + std::to_string(a.status), std::string(a.error_code) + ": " + a.message);
      }
    });
  }

  void writeLoop(std::int64_t start_ns) {
    std::priority_queue<Due, std::vector<Due>, std::greater<Due>> heap;
    for (std::size_t v = 0; v < w_.vehicles.size(); ++v) {
      if (w_.batches_per_vehicle > 0) heap.push({start_ns + w_.dueNs(v, 0), v, 0});
    }
    std::vector<ImuSample> imu;
    std::vector<GnssFix> gnss;
    std::vector<rtfgo_dds_ImuSample> ibuf;
    std::vector<rtfgo_dds_GnssFix> gbuf;
    while (!heap.empty()) {
      const Due d = heap.top();
      heap.pop();
      if (d.batch + 1 < w_.batches_per_vehicle) {
        heap.push({start_ns + w_.dueNs(d.vehicle, d.batch + 1), d.vehicle, d.batch + 1});
      }
      // 1 ms timer ticks: sleep to the tick at or after the due time, then
      // write everything due by then (~10 writes per wake-up at 1000
      // vehicles instead of a sleep per write; the <= 1 ms this adds is
      // inside the measured latencies, which start at the due time).
      const std::int64_t now = monoNs();
      if (now < d.due_ns) {
        constexpr std::int64_t kTickNs = 1000000;
        const std::int64_t tick = (d.due_ns + kTickNs - 1) / kTickNs * kTickNs;
        std::this_thread::sleep_for(std::chrono::nanoseconds(tick - now));
      }
      w_.batch(d.vehicle, d.batch, &imu, &gnss);
      const std::string& id = w_.vehicles[d.vehicle].id;
      rtfgo_dds_ImuBatch m;
      std::memset(&m, 0, sizeof m);
      dds_wire::copyString(m.vehicle_id, id);
      m.seq = 2 * d.batch + 1;  // odd: IMU; even: the GNSS batch of the same tick
      ibuf.clear();
      for (const ImuSample& x : imu) ibuf.push_back(dds_wire::toDds(x));
      m.samples._length = m.samples._maximum = static_cast<std::uint32_t>(ibuf.size());
      m.samples._buffer = ibuf.data();
      write(imu_w_, &m, m.seq, d, imu.size());
      if (gnss.empty()) continue;
      rtfgo_dds_GnssBatch g;
      std::memset(&g, 0, sizeof g);
      dds_wire::copyString(g.vehicle_id, id);
      g.seq = 2 * d.batch + 2;
      gbuf.clear();
      for (const GnssFix& f : gnss) gbuf.push_back(dds_wire::toDds(f));
      g.fixes._length = g.fixes._maximum = static_cast<std::uint32_t>(gbuf.size());
      g.fixes._buffer = gbuf.data();
      write(gnss_w_, &g, g.seq, d, gnss.size());
    }
  }

  void stop() {
    stop_.store(true);
    dds_set_guardcondition(guard_, true);
  }
  void close() {
    // Waits for a listener call in progress (none starts afterwards).
    for (dds_entity_t r : {cur_r_, ack_r_}) {
      if (r > 0) (void)dds_set_listener(r, nullptr);
    }
    for (dds_entity_t e : {waitset_, guard_, imu_w_, gnss_w_, cur_r_, ack_r_}) {
      if (e > 0) dds_delete(e);
    }
  }

 private:
  BatchRecord* record(const char* vehicle_id, std::uint64_t seq) {
    const std::size_t v = vehicleIndex(vehicle_id);
    if (v >= w_.vehicles.size() || w_.vehicles[v].id != vehicle_id) return nullptr;
    return rec_->at(v, static_cast<std::size_t>(seq));
  }
  void write(dds_entity_t writer, const void* sample, std::uint64_t seq, const Due& d, std::size_t n) {
    BatchRecord* r = rec_->at(d.vehicle, static_cast<std::size_t>(seq));
    rec_->sent(r, d.due_ns, monoNs(), n);
    const dds_return_t rc = dds_write(writer, sample);
    if (rc != DDS_RETCODE_OK) rec_->error(r, "dds_write", dds_strretcode(rc));
  }

  const Workload& w_;
  dds_entity_t pp_;
  Recorder* rec_;
  bool listener_;
  dds_entity_t imu_w_ = 0, gnss_w_ = 0, cur_r_ = 0, ack_r_ = 0, waitset_ = 0, guard_ = 0;
  std::atomic<bool> stop_{false};
};

}  // namespace

Status runDdsLoad(const LoadConfig& c, const Workload& w, std::int32_t participant, std::int64_t* start_ns,
                  Recorder* rec) {
  DdsRun run(w, participant, rec, c.dds_listener);
  const Status s = run.open();
  if (!s.ok()) {
    run.close();
    return s;
  }
  std::thread reader([&] { run.readLoop(); });
  *start_ns = monoNs() + 200000000;
  run.writeLoop(*start_ns);
  const std::int64_t deadline = monoNs() + static_cast<std::int64_t>(c.drain_timeout_s * 1e9);
  while (!rec->allAnswered() && monoNs() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  // The last current estimates trail their acks by a write: a short grace.
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  run.stop();
  reader.join();
  run.close();
  return Status::Ok();
}

}  // namespace rtfgo::load

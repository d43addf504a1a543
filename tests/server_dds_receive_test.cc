// The DDS adapter's receive path (ServerConfig::dds_ingest_on_receive): IMU and
// GNSS batches taken by the readers' data-available listener on the thread
// delivering them (default), or by the adapter's waitset thread. Both must give
// every batch acknowledged exactly once, each session's batches processed in
// the order written, and the in-process estimator's smoothed trajectory, with
// several vehicles interleaved and fixes sent ahead of their IMU; the adapter
// must stop cleanly while a writer keeps sending. Runs in a private network
// namespace when permitted (tests/support/netns.h), else on host loopback.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <limits>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "proto/dds_wire.h"
#include "rtfgo/io/config_json.h"
#include "server/dds_adapter.h"
#include "server/server_config.h"
#include "server/test_http_server.h"
#include "server/test_support.h"
#include "tests/support/netns.h"
#include "tests/support/wait.h"

namespace rtfgo::server {
namespace {

using rtfgo::test::waitFor;

// Distinct per process (and from server_dds_test's 100..199) outside a namespace.
int testDomain(int k) { return 200 + 3 * static_cast<int>(getpid() % 10) + k; }

TEST(ServerDdsReceive, ConfigKeyDefaultsOnAndRoundTrips) {
  ServerConfig c;
  EXPECT_TRUE(c.dds_ingest_on_receive);
  c.dds_ingest_on_receive = false;
  Result<ServerConfig> back = parseServerConfig(serverConfigToJson(c, /*redact_secrets=*/false));
  ASSERT_TRUE(back.ok()) << back.status().toString();
  EXPECT_FALSE(back->dds_ingest_on_receive);
  EXPECT_FALSE(parseServerConfig(R"({"dds_ingest_on_receive": 1})").ok());  // a bool, not a number
}

// A DDS client in this process: IMU / GNSS writers and a KEEP_ALL ack reader.
struct RawClient {
  explicit RawClient(int domain) {
    Result<std::unique_ptr<dds_wire::Participant>> p = dds_wire::Participant::create(domain);
    EXPECT_TRUE(p.ok()) << p.status().toString();
    if (!p.ok()) return;
    pp = std::move(p.value());
    const dds_entity_t h = pp->handle();
    dds_qos_t* q = dds_wire::inputQos();
    imu_w = dds_create_writer(h, dds_wire::createTopic(h, &rtfgo_dds_ImuBatch_desc, dds_wire::topics::kImuTopic), q,
                              nullptr);
    gnss_w = dds_create_writer(h, dds_wire::createTopic(h, &rtfgo_dds_GnssBatch_desc, dds_wire::topics::kGnssTopic),
                               q, nullptr);
    ack_r = dds_create_reader(h, dds_wire::createTopic(h, &rtfgo_dds_IngestAck_desc, dds_wire::topics::kAckTopic), q,
                              nullptr);
    dds_delete_qos(q);
  }
  bool matched() const {
    return pp && dds_wire::waitPublicationMatched(imu_w, 10.0) && dds_wire::waitPublicationMatched(gnss_w, 10.0) &&
           dds_wire::waitSubscriptionMatched(ack_r, 10.0);
  }
  dds_return_t sendImu(const std::string& vid, std::uint64_t seq, const std::vector<ImuSample>& imu, bool eos) {
    rtfgo_dds_ImuBatch m;
    std::memset(&m, 0, sizeof m);
    dds_wire::copyString(m.vehicle_id, vid);
    m.seq = seq;
    m.end_of_stream = eos;
    std::vector<rtfgo_dds_ImuSample> s;
    for (const ImuSample& x : imu) s.push_back(dds_wire::toDds(x));
    m.samples._length = m.samples._maximum = static_cast<std::uint32_t>(s.size());
    m.samples._buffer = s.data();
    return dds_write(imu_w, &m);
  }
  dds_return_t sendGnss(const std::string& vid, std::uint64_t seq, const std::vector<GnssFix>& fixes) {
    rtfgo_dds_GnssBatch m;
    std::memset(&m, 0, sizeof m);
    dds_wire::copyString(m.vehicle_id, vid);
    m.seq = seq;
    std::vector<rtfgo_dds_GnssFix> f;
    for (const GnssFix& x : fixes) f.push_back(dds_wire::toDds(x));
    m.fixes._length = m.fixes._maximum = static_cast<std::uint32_t>(f.size());
    m.fixes._buffer = f.data();
    return dds_write(gnss_w, &m);
  }
  void drain() {
    dds_wire::takeAll<rtfgo_dds_IngestAck>(ack_r, [this](const rtfgo_dds_IngestAck& a) { acks.push_back(a); });
  }
  bool waitAcks(std::size_t n) {
    return waitFor(
        [&] {
          drain();
          return acks.size() >= n;
        },
        30.0);
  }

  std::unique_ptr<dds_wire::Participant> pp;
  dds_entity_t imu_w = 0, gnss_w = 0, ack_r = 0;
  std::vector<rtfgo_dds_IngestAck> acks;
};

class ServerDdsReceivePath : public ::testing::TestWithParam<bool> {};

TEST_P(ServerDdsReceivePath, InterleavedVehiclesAckedOnceInOrderAndEqualToInProcess) {
  const bool on_receive = GetParam();
  ServerConfig c = testing::ddsTestConfig(testDomain(on_receive ? 0 : 1));
  c.http = false;
  c.dds_ingest_on_receive = on_receive;
  Service svc(c, nullptr);
  Result<std::unique_ptr<DdsAdapter>> dds = DdsAdapter::create(&svc);
  ASSERT_TRUE(dds.ok()) << dds.status().toString();

  // Three vehicles with distinct trajectories, 20 s each, batches of 10 IMU samples.
  constexpr int kVehicles = 3;
  std::vector<sim::SimData> data;
  std::vector<EstimatorOptions> options;
  std::vector<std::vector<IngestBatch>> batches;
  for (int v = 0; v < kVehicles; ++v) {
    data.push_back(sim::simulate(testing::urbanSim(70 + static_cast<std::uint64_t>(v), 20.0)));
    options.push_back(testing::matchedOptions(data.back()));
    batches.push_back(testing::makeBatches(data.back(), 10));
    SessionSpec spec;
    spec.vehicle_id = "rx-" + std::to_string(v);
    spec.options_json = io::estimatorOptionsToJson(options.back());
    ASSERT_TRUE(svc.createSession(spec).ok());
  }
  RawClient cl(c.dds_domain);
  ASSERT_TRUE(cl.matched());

  // Round-robin over the vehicles; every other fix is written ahead of the IMU
  // batch reaching its time (the session holds it for its IMU).
  std::vector<std::uint64_t> seq(kVehicles, 0);
  std::size_t sent = 0, fixes_first = 0;
  for (std::size_t j = 0;; ++j) {
    bool any = false;
    for (int v = 0; v < kVehicles; ++v) {
      if (j >= batches[v].size()) continue;
      any = true;
      const std::string vid = "rx-" + std::to_string(v);
      const IngestBatch& b = batches[v][j];
      const std::uint64_t imu_seq = ++seq[v];
      const std::uint64_t gnss_seq = b.gnss.empty() ? 0 : ++seq[v];
      const bool fix_first = !b.gnss.empty() && (fixes_first++ % 2 == 0);
      if (fix_first) {
        ASSERT_EQ(cl.sendGnss(vid, gnss_seq, b.gnss), DDS_RETCODE_OK);
      }
      ASSERT_EQ(cl.sendImu(vid, imu_seq, b.imu, false), DDS_RETCODE_OK);
      if (!b.gnss.empty() && !fix_first) {
        ASSERT_EQ(cl.sendGnss(vid, gnss_seq, b.gnss), DDS_RETCODE_OK);
      }
      sent += b.gnss.empty() ? 1 : 2;
    }
    if (!any) break;
    if (j % 8 == 7) {
      ASSERT_TRUE(cl.waitAcks(sent - 12));  // bounded backlog, still overlapping vehicles
    }
  }
  std::map<std::string, std::uint64_t> eos_seq;
  for (int v = 0; v < kVehicles; ++v) {
    const std::string vid = "rx-" + std::to_string(v);
    eos_seq[vid] = ++seq[v];
    ASSERT_EQ(cl.sendImu(vid, eos_seq[vid], {}, /*eos=*/true), DDS_RETCODE_OK);
    ++sent;
  }
  ASSERT_TRUE(cl.waitAcks(sent));
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  cl.drain();
  ASSERT_EQ(cl.acks.size(), sent);  // exactly once: nothing lost, nothing twice

  // Per vehicle: every seq acknowledged once with 200; IMU batches (one reader)
  // processed in the order written, and so GNSS batches.
  std::map<std::string, std::map<std::uint64_t, int>> count;
  std::map<std::string, std::uint64_t> last_imu, last_gnss;
  for (const rtfgo_dds_IngestAck& a : cl.acks) {
    const std::string vid = a.vehicle_id;
    EXPECT_EQ(a.status, 200) << vid << " seq " << a.seq << ": " << a.message;
    if (a.seq != eos_seq[vid]) {
      EXPECT_EQ(a.rejected, 0u) << vid << " seq " << a.seq << ": " << a.message;
    }
    EXPECT_FALSE(a.duplicate);
    ++count[vid][a.seq];
    std::uint64_t& last = a.gnss_accepted > 0 ? last_gnss[vid] : last_imu[vid];
    EXPECT_GT(a.seq, last) << vid << ": acknowledged out of the written order";
    last = a.seq;
  }
  ASSERT_EQ(count.size(), static_cast<std::size_t>(kVehicles));
  for (int v = 0; v < kVehicles; ++v) {
    const std::string vid = "rx-" + std::to_string(v);
    EXPECT_EQ(count[vid].size(), seq[v]) << vid;
    for (const auto& [s, n] : count[vid]) EXPECT_EQ(n, 1) << vid << " seq " << s;
    // Same smoothed trajectory as the estimator fed in-process (rtfgo-replay's order).
    const std::vector<Estimate> ref = testing::referenceSmoothed(data[v], options[v]);
    Outcome<std::vector<EstimateOut>> got = svc.trajectory(vid, TrajectoryKind::kSmoothed,
                                                           std::numeric_limits<TimeNs>::min(),
                                                           std::numeric_limits<TimeNs>::max());
    ASSERT_TRUE(got.ok());
    ASSERT_GT(ref.size(), 5u);
    ASSERT_EQ(got->size(), ref.size()) << vid;
    for (std::size_t i = 0; i < ref.size(); ++i) {
      EXPECT_EQ(got.value()[i].estimate.t_ns, ref[i].t_ns);
      EXPECT_LT((got.value()[i].estimate.p_w_b - ref[i].p_w_b).norm(), 1e-6) << vid << " " << i;
    }
    EXPECT_EQ(svc.getSession(vid)->imu_accepted, data[v].imu.size());
  }
  EXPECT_EQ(dds.value()->batchesReceived(), sent);
}

INSTANTIATE_TEST_SUITE_P(BothPaths, ServerDdsReceivePath, ::testing::Values(true, false),
                         [](const ::testing::TestParamInfo<bool>& p) {
                           return std::string(p.param ? "OnReceive" : "AdapterThread");
                         });

// The listener is removed before the adapter goes: a writer still sending
// while it is destroyed neither crashes it nor reaches the service afterwards.
TEST(ServerDdsReceive, AdapterStopsCleanlyWhileBatchesArrive) {
  ServerConfig c = testing::ddsTestConfig(testDomain(2));
  c.http = false;
  Service svc(c, nullptr);
  Result<std::unique_ptr<DdsAdapter>> dds = DdsAdapter::create(&svc);
  ASSERT_TRUE(dds.ok()) << dds.status().toString();
  const sim::SimData d = sim::simulate(testing::urbanSim(81, 30.0));
  SessionSpec spec;
  spec.vehicle_id = "rx-stop";
  spec.options_json = io::estimatorOptionsToJson(testing::matchedOptions(d));
  ASSERT_TRUE(svc.createSession(spec).ok());
  RawClient cl(c.dds_domain);
  ASSERT_TRUE(cl.matched());
  const std::vector<IngestBatch> batches = testing::makeBatches(d, 10);

  std::atomic<std::size_t> written{0};
  std::atomic<bool> stop{false};
  std::thread writer([&] {
    std::uint64_t seq = 0;
    for (const IngestBatch& b : batches) {
      if (stop.load()) return;
      if (cl.sendImu("rx-stop", ++seq, b.imu, false) == DDS_RETCODE_OK) written.fetch_add(1);
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  });
  ASSERT_TRUE(waitFor([&] { return written.load() >= 100; }, 30.0));
  dds.value().reset();  // while the writer is sending
  const std::size_t at_stop = written.load();
  EXPECT_TRUE(waitFor([&] { return written.load() > at_stop; }, 30.0));  // the writer went on (nothing blocked it)
  stop.store(true);
  writer.join();
  // What the adapter had taken is processed; nothing arrives after it is gone.
  EXPECT_TRUE(
      waitFor([&] { return svc.getSession("rx-stop").ok() && svc.getSession("rx-stop")->queued_samples == 0; }, 30.0));
  Outcome<SessionInfo> s1 = svc.getSession("rx-stop");
  ASSERT_TRUE(s1.ok());
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  Outcome<SessionInfo> s2 = svc.getSession("rx-stop");
  ASSERT_TRUE(s2.ok());
  EXPECT_GT(s1->imu_accepted, 0u);
  EXPECT_EQ(s2->imu_accepted, s1->imu_accepted);
  EXPECT_LE(s1->imu_accepted, 10 * at_stop);
}

}  // namespace
}  // namespace rtfgo::server

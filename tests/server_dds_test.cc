// DDS adapter on a loopback-only domain. The test first moves itself into a
// fresh network namespace (unshare(CLONE_NEWNET) + lo up) when it may, so no
// packet can leave the host; otherwise it runs on the host's loopback.
// A simulated stream sent as DDS IMU and GNSS batches gives the in-process
// estimator's smoothed trajectory; acks, estimates and retries are checked.
#include <gtest/gtest.h>
#include <net/if.h>
#include <sched.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <Eigen/Core>
// clang-format off
#include <httplib.h>
// clang-format on
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstring>
#include <map>
#include <thread>

#include "rtfgo.h"
#include "rtfgo/io/config_json.h"
#include "server/dds_adapter.h"
#include "server/http_server.h"
#include "server/test_support.h"
#include "tests/support/netns.h"
#include "tests/support/wait.h"

namespace rtfgo::server {
namespace {

using rtfgo::test::waitFor;

// Domain ids differ per process so parallel runs outside a namespace do not mix.
int testDomain() { return 100 + static_cast<int>(getpid() % 100); }

TEST(ServerDds, EmbeddedConfigIsLoopbackOnly) {
  ServerConfig c;
  const std::string xml = DdsAdapter::embeddedConfigXml(c);
  EXPECT_NE(xml.find("<NetworkInterface name=\"lo\"/>"), std::string::npos);
  EXPECT_NE(xml.find("<AllowMulticast>false</AllowMulticast>"), std::string::npos);
  EXPECT_NE(xml.find("<Peer address=\"127.0.0.1\"/>"), std::string::npos);
}

TEST(ServerDds, MissingInterfaceFailsInsteadOfFallingBack) {
  ServerConfig c;
  c.dds_domain = testDomain() + 1;
  c.dds_interface = "rtfgo-none0";
  Service svc(c, nullptr);
  EXPECT_FALSE(DdsAdapter::create(&svc).ok());
}

struct Client {
  explicit Client(int domain) {
    participant = dds_create_participant(static_cast<dds_domainid_t>(domain), nullptr, nullptr);
    dds_qos_t* in = ddsInputQos();
    dds_qos_t* out64 = ddsOutputQos(64);
    dds_qos_t* keep_all = ddsInputQos();
    imu_w = dds_create_writer(participant,
                              dds_create_topic(participant, &rtfgo_dds_ImuBatch_desc, dds_names::kImuTopic, nullptr,
                                               nullptr),
                              in, nullptr);
    gnss_w = dds_create_writer(participant,
                               dds_create_topic(participant, &rtfgo_dds_GnssBatch_desc, dds_names::kGnssTopic,
                                                nullptr, nullptr),
                               in, nullptr);
    // The client keeps every ack/estimate it is sent (KEEP_ALL reader).
    ack_r = dds_create_reader(participant,
                              dds_create_topic(participant, &rtfgo_dds_IngestAck_desc, dds_names::kAckTopic, nullptr,
                                               nullptr),
                              keep_all, nullptr);
    sm_r = dds_create_reader(participant,
                             dds_create_topic(participant, &rtfgo_dds_Estimate_desc, dds_names::kSmoothedTopic,
                                              nullptr, nullptr),
                             keep_all, nullptr);
    dds_delete_qos(in);
    dds_delete_qos(out64);
    dds_delete_qos(keep_all);
  }
  ~Client() { dds_delete(participant); }
  bool waitMatched(dds_entity_t w) {
    return waitFor(
        [&] {
          dds_publication_matched_status_t st;
          return dds_get_publication_matched_status(w, &st) == DDS_RETCODE_OK && st.current_count > 0;
        },
        10.0);
  }
  void sendImu(const std::string& vid, const IngestBatch& b) {
    rtfgo_dds_ImuBatch m;
    std::memset(&m, 0, sizeof m);
    std::strncpy(m.vehicle_id, vid.c_str(), sizeof m.vehicle_id - 1);
    m.seq = b.seq;
    m.end_of_stream = b.end_of_stream;
    std::vector<rtfgo_dds_ImuSample> s(b.imu.size());
    for (std::size_t i = 0; i < b.imu.size(); ++i) {
      s[i].t_ns = b.imu[i].t_ns;
      s[i].f_b = {b.imu[i].f_b.x(), b.imu[i].f_b.y(), b.imu[i].f_b.z()};
      s[i].w_b = {b.imu[i].w_b.x(), b.imu[i].w_b.y(), b.imu[i].w_b.z()};
    }
    m.samples._length = m.samples._maximum = static_cast<std::uint32_t>(s.size());
    m.samples._buffer = s.data();
    m.samples._release = false;
    ASSERT_EQ(dds_write(imu_w, &m), DDS_RETCODE_OK);
  }
  void sendGnss(const std::string& vid, std::uint64_t seq, const std::vector<GnssFix>& fixes) {
    rtfgo_dds_GnssBatch m;
    std::memset(&m, 0, sizeof m);
    std::strncpy(m.vehicle_id, vid.c_str(), sizeof m.vehicle_id - 1);
    m.seq = seq;
    std::vector<rtfgo_dds_GnssFix> f(fixes.size());
    std::memset(f.data(), 0, f.size() * sizeof(rtfgo_dds_GnssFix));
    for (std::size_t i = 0; i < fixes.size(); ++i) {
      f[i].t_ns = fixes[i].t_ns;
      f[i].lat_deg = fixes[i].lat_deg;
      f[i].lon_deg = fixes[i].lon_deg;
      f[i].h_m = fixes[i].h_m;
      for (int r = 0; r < 3; ++r) {
        for (int k = 0; k < 3; ++k) f[i].cov_enu_m2[3 * r + k] = fixes[i].cov_enu_m2(r, k);
      }
      f[i].quality = fixes[i].quality;
      f[i].num_sats = fixes[i].num_sats;
    }
    m.fixes._length = m.fixes._maximum = static_cast<std::uint32_t>(f.size());
    m.fixes._buffer = f.data();
    m.fixes._release = false;
    ASSERT_EQ(dds_write(gnss_w, &m), DDS_RETCODE_OK);
  }
  // Takes everything available into acks/smoothed.
  void drain() {
    dds_wire::takeAll<rtfgo_dds_IngestAck>(ack_r, [this](const rtfgo_dds_IngestAck& a) { acks.push_back(a); });
    dds_wire::takeAll<rtfgo_dds_Estimate>(sm_r, [this](const rtfgo_dds_Estimate& e) { smoothed.push_back(e); });
  }
  bool waitAcks(std::size_t n) {
    return waitFor(
        [&] {
          drain();
          return acks.size() >= n;
        },
        30.0);
  }
  dds_entity_t participant, imu_w, gnss_w, ack_r, sm_r;
  std::vector<rtfgo_dds_IngestAck> acks;
  std::vector<rtfgo_dds_Estimate> smoothed;
};

TEST(ServerDds, StreamOverDdsMatchesInProcessEstimator) {
  ServerConfig c;
  c.workers = 2;
  c.dds = true;
  c.dds_domain = testDomain();
  c.late_tolerance_s = 0.2;  // IMU and GNSS topics are read in any order
  c.create_on_first_data = false;
  Service svc(c, nullptr);
  Result<std::unique_ptr<DdsAdapter>> dds = DdsAdapter::create(&svc);
  ASSERT_TRUE(dds.ok()) << dds.status().toString();
  const sim::SimData d = sim::simulate(testing::urbanSim(40, 30.0));
  const EstimatorOptions o = testing::matchedOptions(d);
  SessionSpec spec;
  spec.vehicle_id = "dds-1";
  spec.options_json = io::estimatorOptionsToJson(o);
  ASSERT_TRUE(svc.createSession(spec).ok());

  Client cl(c.dds_domain);
  ASSERT_TRUE(cl.waitMatched(cl.imu_w));
  ASSERT_TRUE(cl.waitMatched(cl.gnss_w));
  std::vector<IngestBatch> batches = testing::makeBatches(d, 10);
  std::uint64_t seq = 0, last_imu_seq = 0;
  std::size_t sent = 0;
  for (IngestBatch& b : batches) {
    IngestBatch imu = b;
    imu.gnss.clear();
    imu.seq = ++seq;
    last_imu_seq = seq;
    cl.sendImu("dds-1", imu);
    ++sent;
    if (!b.gnss.empty()) {
      cl.sendGnss("dds-1", ++seq, b.gnss);
      ++sent;
    }
    if (sent % 20 == 0) {
      ASSERT_TRUE(cl.waitAcks(sent - 10));  // keep the stream near real time
    }
  }
  ASSERT_TRUE(cl.waitAcks(sent));
  // A retry of the last IMU batch is acknowledged as a duplicate, not applied.
  IngestBatch retry = batches.back();
  retry.gnss.clear();
  retry.seq = last_imu_seq;
  cl.sendImu("dds-1", retry);
  IngestBatch end;
  end.seq = ++seq;
  end.end_of_stream = true;
  cl.sendImu("dds-1", end);
  ASSERT_TRUE(cl.waitAcks(sent + 2));
  std::map<std::uint64_t, rtfgo_dds_IngestAck> by_seq;
  for (const auto& a : cl.acks) by_seq[a.seq] = a;
  for (const auto& [s, a] : by_seq) {
    EXPECT_EQ(a.status, 200) << "seq " << s << ": " << a.message;
    if (s != end.seq) {
      EXPECT_EQ(a.rejected, 0u) << "seq " << s << ": " << a.message;
    }
  }
  bool saw_dup = false;
  for (const auto& a : cl.acks) saw_dup = saw_dup || (a.seq == last_imu_seq && a.duplicate);
  EXPECT_TRUE(saw_dup);
  EXPECT_EQ(svc.getSession("dds-1")->imu_accepted, d.imu.size());

  const std::vector<Estimate> ref = testing::referenceSmoothed(d, o);
  Outcome<std::vector<EstimateOut>> got =
      svc.trajectory("dds-1", TrajectoryKind::kSmoothed, std::numeric_limits<TimeNs>::min(),
                     std::numeric_limits<TimeNs>::max());
  ASSERT_TRUE(got.ok());
  ASSERT_EQ(got->size(), ref.size());
  ASSERT_GT(ref.size(), 10u);
  for (std::size_t i = 0; i < ref.size(); ++i) {
    EXPECT_EQ(got.value()[i].estimate.t_ns, ref[i].t_ns);
    EXPECT_LT((got.value()[i].estimate.p_w_b - ref[i].p_w_b).norm(), 1e-6) << i;  // round-off level (Eigen kernels depend on buffer alignment)
  }
  // Sent over DDS, read over HTTP: the same session.
  HttpServer http(&svc);
  Result<int> port = http.start(0);
  ASSERT_TRUE(port.ok());
  httplib::Client hc("127.0.0.1", port.value());
  auto tr = hc.Get("/v1/sessions/dds-1/trajectory?kind=smoothed");
  ASSERT_TRUE(tr && tr->status == 200);
  const nlohmann::json tj = nlohmann::json::parse(tr->body, nullptr, false);
  ASSERT_EQ(tj["estimates"].size(), ref.size());
  EXPECT_EQ(tj["estimates"][0]["t_ns"].get<TimeNs>(), ref[0].t_ns);
  http.stop();
  // The same smoothed estimates came out over DDS, with latency metadata.
  waitFor(
      [&] {
        cl.drain();
        return cl.smoothed.size() >= ref.size();
      },
      30.0);
  ASSERT_EQ(cl.smoothed.size(), ref.size());
  for (std::size_t i = 0; i < ref.size(); ++i) {
    EXPECT_EQ(cl.smoothed[i].t_ns, ref[i].t_ns);
    EXPECT_NEAR(cl.smoothed[i].p_w_b_enu_m.x, ref[i].p_w_b.x(), 1e-6);
    EXPECT_GT(cl.smoothed[i].latency.produced_utc_ns, 0);
    EXPECT_GE(cl.smoothed[i].latency.queue_s, 0.0);
  }
}

}  // namespace
}  // namespace rtfgo::server

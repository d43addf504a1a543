// Raw GNSS through the server (issue 17 item 4): the /measurements JSON of
// observation epochs, ephemerides and ionosphere (json_codec_raw.h) round-trips and
// refuses bad fields by name; the stored batch form keeps them bit for bit (and still
// reads version 1); and a session fed the UrbanNav M8T raw observations in 1 s
// batches gives the in-process estimator's smoothed trajectory exactly.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "gnss/geodetic.h"
#include "gnss/rinex_nav.h"
#include "gnss/rinex_obs.h"
#include "gnss/satellite_epoch_builder.h"
#include "rtfgo/io/config_json.h"
#include "rtfgo/io/imu_csv.h"
#include "server/batch_codec.h"
#include "server/json_codec.h"
#include "server/service.h"
#include "tests/support/test_files.h"
#include "tools/replay/replay.h"

namespace rtfgo::server {
namespace {

gnss::ObservationEpoch epoch(TimeNs t_ns) {
  gnss::ObservationEpoch e;
  e.t_ns = t_ns;
  gnss::SatelliteObservation a;
  a.sat = {gnss::System::kGps, 5};
  a.pseudorange_m = 21'234'567.891;
  a.doppler_hz = -1234.5;
  a.cn0_dbhz = 41.0;
  gnss::SatelliteObservation b;
  b.sat = {gnss::System::kBeidou, 13};
  b.pseudorange_m = 38'000'000.125;
  b.carrier_cycles = 1.9e8;
  b.lli = 1;
  e.sats = {a, b};
  return e;
}

gnss::KeplerEphemeris ephemeris() {
  gnss::KeplerEphemeris k;
  k.sat = {gnss::System::kGps, 5};
  k.toc_ns = k.toe_ns = 1'305'252'000'000'000'000;
  k.toe_sow_s = 86400.0;
  k.sqrt_a = 5153.7;
  k.e = 0.0123;
  k.i0 = 0.97;
  k.m0 = 1.2345678901234567;
  k.af0_s = -1.234e-5;
  k.tgd_s = {-1.1e-8, 0.0};
  k.ura_m = 2.0;
  k.iode = 33;
  return k;
}

IngestBatch rawBatch() {
  IngestBatch b;
  b.seq = 7;
  b.observations = {epoch(1'305'254'000'000'000'000), epoch(1'305'254'001'000'000'000)};
  b.navigation.ephemerides = {ephemeris()};
  b.navigation.gps_iono.valid = true;
  b.navigation.gps_iono.alpha = {1.1e-8, 2.2e-8, -5.96e-8, -1.19e-7};
  b.navigation.gps_iono.beta = {90112.0, 0.0, -196608.0, 65536.0};
  return b;
}

void expectSameRaw(const IngestBatch& a, const IngestBatch& b) {
  ASSERT_EQ(a.observations.size(), b.observations.size());
  for (std::size_t i = 0; i < a.observations.size(); ++i) {
    EXPECT_EQ(a.observations[i].t_ns, b.observations[i].t_ns);
    ASSERT_EQ(a.observations[i].sats.size(), b.observations[i].sats.size());
    for (std::size_t k = 0; k < a.observations[i].sats.size(); ++k) {
      const auto& x = a.observations[i].sats[k];
      const auto& y = b.observations[i].sats[k];
      EXPECT_TRUE(x.sat == y.sat);
      EXPECT_EQ(x.pseudorange_m, y.pseudorange_m);  // bit for bit
      EXPECT_TRUE(x.doppler_hz == y.doppler_hz || (std::isnan(x.doppler_hz) && std::isnan(y.doppler_hz)));
      EXPECT_TRUE(x.cn0_dbhz == y.cn0_dbhz || (std::isnan(x.cn0_dbhz) && std::isnan(y.cn0_dbhz)));
      EXPECT_EQ(x.lli, y.lli);
    }
  }
  ASSERT_EQ(a.navigation.ephemerides.size(), b.navigation.ephemerides.size());
  EXPECT_EQ(a.navigation.ephemerides[0].m0, b.navigation.ephemerides[0].m0);
  EXPECT_EQ(a.navigation.ephemerides[0].toe_ns, b.navigation.ephemerides[0].toe_ns);
  EXPECT_EQ(a.navigation.ephemerides[0].tgd_s, b.navigation.ephemerides[0].tgd_s);
  EXPECT_EQ(a.navigation.gps_iono.alpha, b.navigation.gps_iono.alpha);
  EXPECT_EQ(a.navigation.gps_iono.valid, b.navigation.gps_iono.valid);
  EXPECT_EQ(a.navigation.bds_iono.valid, b.navigation.bds_iono.valid);
}

TEST(RawGnssJson, RoundTripsThroughTheMeasurementsRoute) {
  const IngestBatch b = rawBatch();
  const std::string body = json_codec::batchJson(b, json_codec::BatchShape::kMixed);
  Outcome<IngestBatch> back = json_codec::parseBatch(body, json_codec::BatchShape::kMixed);
  ASSERT_TRUE(back.ok()) << back.error().message;
  expectSameRaw(b, back.value());
  // The fix-only routes do not read them: refused by name, not dropped.
  Outcome<IngestBatch> gnss_route =
      json_codec::parseBatch(R"({"seq": 1, "fixes": [], "observations": []})", json_codec::BatchShape::kGnss);
  ASSERT_FALSE(gnss_route.ok());
  EXPECT_EQ(gnss_route.error().field, "observations");
}

TEST(RawGnssJson, BadFieldsAreRefusedByName) {
  struct Case {
    const char* body;
    const char* field;
  };
  const Case cases[] = {
      {R"({"seq":1,"observations":[{"t_s":1305254000,"sats":[{"sat":"X05","pseudorange_m":2.1e7}]}]})",
       "observations[0].sats[0].sat"},
      {R"({"seq":1,"observations":[{"t_s":1305254000,"sats":[{"sat":"G05"}]}]})",
       "observations[0].sats[0].pseudorange_m"},
      {R"({"seq":1,"observations":[{"t_s":1305254000,"sats":[{"sat":"G05","pseudorange_m":"NaN"}]}]})",
       "observations[0].sats[0].pseudorange_m"},
      {R"({"seq":1,"observations":[{"t_s":1305254000,"sats":[{"sat":"G05","pseudorange_m":12.0}]}]})",
       "observations[0].sats[0].pseudorange_m"},
      {R"({"seq":1,"observations":[{"t_s":1305254000,"sats":[{"sat":"G05","pseudorange_m":2.1e7},{"sat":"G05","pseudorange_m":2.2e7}]}]})",
       "observations[0].sats[1].sat"},
      {R"({"seq":1,"observations":[{"t_s":1305254000,"sats":[{"sat":"G05","pseudorange_m":2.1e7,"snr":40}]}]})",
       "observations[0].sats[0].snr"},
      {R"({"seq":1,"observations":[{"sats":[]}]})", "observations[0].t_ns"},
      {R"({"seq":1,"observations":{}})", "observations"},
      {R"({"seq":1,"ephemerides":[{"sat":"G05","toc_ns":1,"toe_ns":1}]})", "ephemerides[0].toe_sow_s"},
      {R"({"seq":1,"ionosphere":{"gps":{"alpha":[1,2,3],"beta":[1,2,3,4]}}})", "ionosphere.gps.alpha"},
      {R"({"seq":1,"ionosphere":{"glo":{}}})", "ionosphere.glo"},
  };
  for (const Case& c : cases) {
    Outcome<IngestBatch> r = json_codec::parseBatch(c.body, json_codec::BatchShape::kMixed);
    ASSERT_FALSE(r.ok()) << c.body;
    EXPECT_EQ(r.error().field, c.field) << c.body << ": " << r.error().message;
  }
  // An implausible orbit is an invalid value (422), like the RINEX reader's.
  std::string eph = json_codec::batchJson(rawBatch(), json_codec::BatchShape::kMixed);
  const std::size_t at = eph.find("\"sqrt_a\":");
  ASSERT_NE(at, std::string::npos);
  eph.replace(at, std::string("\"sqrt_a\":5153.7").size(), "\"sqrt_a\":10.0");
  Outcome<IngestBatch> r = json_codec::parseBatch(eph, json_codec::BatchShape::kMixed);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().kind, ErrorKind::kInvalidValue);
}

TEST(RawGnssBatchCodec, StoredFormKeepsThemAndReadsVersionOne) {
  IngestBatch b = rawBatch();
  b.imu.push_back(ImuSample{1'305'254'000'000'000'000, {0.1, 0.2, 9.8}, {0.0, 0.01, 0.0}});
  Result<IngestBatch> back = decodeBatch(encodeBatch(b));
  ASSERT_TRUE(back.ok()) << back.status().toString();
  expectSameRaw(b, back.value());
  EXPECT_EQ(batchDigest(b), batchDigest(back.value()));
  IngestBatch other = b;
  other.observations[1].sats[0].pseudorange_m += 0.001;
  EXPECT_NE(batchDigest(b), batchDigest(other));
  // Version 1 = version 2 of a batch without raw GNSS, minus its empty raw part.
  IngestBatch plain;
  plain.imu = b.imu;
  std::string v1 = encodeBatch(plain);
  v1.resize(v1.size() - 4);
  v1[0] = 1;
  Result<IngestBatch> old = decodeBatch(v1);
  ASSERT_TRUE(old.ok()) << old.status().toString();
  EXPECT_EQ(old.value().imu.size(), 1u);
  // Truncated or padded raw parts are errors, never a crash.
  std::string cut = encodeBatch(b);
  cut.resize(cut.size() - 3);
  EXPECT_FALSE(decodeBatch(cut).ok());
  EXPECT_FALSE(decodeBatch(encodeBatch(b) + "x").ok());
}

// The session and the in-process estimator see the same stream in the same order.
TEST(RawGnssSession, UrbanNavM8tGivesTheInProcessTrajectory) {
  const std::string u = test::sharedDataDir() + "/urbannav-hk-mu1";
  const std::string obs_path = u + "/rinex/UrbanNav-HK-Medium-Urban-1.ublox.m8t.GC.obs";
  if (!std::filesystem::exists(obs_path)) GTEST_SKIP() << "shared data not found at " << u;
  // The options replay derives from dataset.json + the default config.
  replay::ReplayConfig rc;
  rc.dataset_dir = u;
  rc.config_path = test::sourceDir() + "/config/estimator.json";
  rc.rinex_obs_path = obs_path;
  rc.rinex_nav_paths = {u + "/rinex/hksc137c.21n", u + "/rinex/hksc137c.21f"};
  rc.tau = 0;
  Result<replay::ReplayResult> rr = replay::runReplay(rc);
  ASSERT_TRUE(rr.ok()) << rr.status().toString();
  EstimatorOptions o = rr.value().options;
  o.max_solve_time_s = 10.0;  // no wall-time cap: both runs deterministic
  Result<std::vector<ImuSample>> imu = io::readImuCsv(u + "/imu.csv");
  Result<gnss::ObservationFile> obs = gnss::readRinexObs(obs_path);
  gnss::NavData nav;
  for (const std::string& p : rc.rinex_nav_paths) {
    Result<gnss::NavFile> f = gnss::readRinexNav(p);
    ASSERT_TRUE(f.ok());
    nav.merge(f.value().data);
  }
  ASSERT_TRUE(imu.ok() && obs.ok());
  const std::vector<ImuSample>& imu_v = imu.value();
  const std::vector<gnss::ObservationEpoch>& obs_v = obs.value().epochs;

  // In process, the order the session releases in: each IMU sample, then the epochs up to it.
  auto est = Estimator::create(o);
  ASSERT_TRUE(est.ok());
  gnss::SatelliteEpochBuilder builder(nav, gnss::SppOptions{});
  std::vector<Estimate> expected;
  std::size_t k = 0;
  for (const ImuSample& s : imu_v) {
    ASSERT_TRUE(est.value()->addImu(s).ok());
    for (; k < obs_v.size() && obs_v[k].t_ns <= s.t_ns; ++k) {
      const Estimate now = est.value()->current(obs_v[k].t_ns);
      std::optional<Eigen::Vector3d> p_e;
      if (now.status == EstimateStatus::kFused || now.status == EstimateStatus::kPropagating) {
        p_e = gnss::geodeticToEcef({now.lat_deg * M_PI / 180.0, now.lon_deg * M_PI / 180.0, now.h_m});
      }
      ASSERT_TRUE(est.value()->addSatellites(builder.build(obs_v[k], p_e)).ok());
    }
    for (Estimate& e : est.value()->takeSmoothed()) expected.push_back(e);
  }

  ServerConfig cfg;
  cfg.workers = 1;
  cfg.late_tolerance_s = 0.0;
  Service svc(cfg, nullptr);
  SessionSpec spec;
  spec.vehicle_id = "raw-m8t";
  spec.options_json = io::estimatorOptionsToJson(o);
  ASSERT_TRUE(svc.createSession(spec).ok());
  std::uint64_t seq = 1;
  std::size_t i = 0, j = 0;
  bool first = true;
  while (i < imu_v.size()) {
    IngestBatch b;
    b.seq = seq++;
    const TimeNs end = imu_v[i].t_ns + kNsPerS;
    for (; i < imu_v.size() && imu_v[i].t_ns < end; ++i) b.imu.push_back(imu_v[i]);
    for (; j < obs_v.size() && obs_v[j].t_ns < end; ++j) b.observations.push_back(obs_v[j]);
    if (first) b.navigation = nav;  // the whole day's navigation up front
    first = false;
    Outcome<IngestAck> ack = svc.ingest("raw-m8t", b);
    ASSERT_TRUE(ack.ok()) << ack.error().message;
  }
  Outcome<std::vector<EstimateOut>> got =
      svc.trajectory("raw-m8t", TrajectoryKind::kSmoothed, 0, std::numeric_limits<TimeNs>::max());
  ASSERT_TRUE(got.ok());
  ASSERT_GT(expected.size(), 500u);
  ASSERT_EQ(got.value().size(), expected.size());
  double worst = 0.0;
  for (std::size_t n = 0; n < expected.size(); ++n) {
    ASSERT_EQ(got.value()[n].estimate.t_ns, expected[n].t_ns);
    worst = std::max(worst, (got.value()[n].estimate.p_w_b - expected[n].p_w_b).norm());
  }
  std::printf("%zu smoothed states, largest difference %.3g m\n", expected.size(), worst);
  EXPECT_LT(worst, 1e-6);
}

}  // namespace
}  // namespace rtfgo::server

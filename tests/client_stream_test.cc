// The rtfgo-stream engine (tools/stream) in-process against an in-process
// rtfgo-server on 127.0.0.1, port 0: the shipped dataset tests/data/drive-0708
// with GNSS outages (gnss_coast.pos) streamed as fast as possible is scored
// like rtfgo-replay and gives rtfgo-replay's numbers (smoothed: the replay's
// tau = 2 table, RMSE to 1e-5 m; real time: close to the replay's tau = 0 outputs,
// which are sampled on a 10 Hz clock instead of at the batch ends); the
// trajectory files parse back and the figures are valid PNGs.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <unistd.h>

#include "rtfgo/io/rtklib_pos.h"
#include "server/http_server.h"
#include "server/service.h"
#include "server/test_http_server.h"
#include "tests/support/test_files.h"
#include "tools/plot/plot.h"
#include "tools/plot/png_header.h"
#include "tools/replay/replay.h"
#include "tools/stream/plots.h"
#include "tools/stream/stream.h"

namespace rtfgo {
namespace {

using test::sourceDir;
std::string datasetDir() { return sourceDir() + "/tests/data/drive-0708"; }

struct ServerFixture : server::testing::LoopbackHttpServer {
  ServerFixture() : LoopbackHttpServer(config()) {}
  static server::ServerConfig config() {
    server::ServerConfig c;
    c.workers = 2;
    c.http_threads = 4;
    return c;
  }
};

const eval::SegmentMetrics* segment(const std::vector<eval::SegmentMetrics>& ms, const std::string& name) {
  for (const eval::SegmentMetrics& m : ms) {
    if (m.segment == name) return &m;
  }
  return nullptr;
}

std::size_t dataLines(const std::string& path) {
  std::ifstream in(path);
  std::size_t n = 0;
  for (std::string l; std::getline(in, l);) n += l.empty() || l[0] == '%' ? 0 : 1;
  return n;
}

std::vector<Estimate> solutions(const std::vector<Estimate>& es) {
  std::vector<Estimate> out;
  for (const Estimate& e : es) {
    if (e.status == EstimateStatus::kFused || e.status == EstimateStatus::kPropagating) out.push_back(e);
  }
  return out;
}

// The demo's configuration with no wall-time cap on solves, so the server and
// the replay are deterministic whatever the load on the machine.
std::string writeConfig() {
  const std::string path = ::testing::TempDir() + "/client_stream_test_estimator.json";
  std::ifstream in(sourceDir() + "/config/estimator.json");
  nlohmann::json j = nlohmann::json::parse(in);
  j["max_solve_time_s"] = 10.0;
  std::ofstream(path) << j.dump(2);
  return path;
}

TEST(ClientStream, CoastDatasetOverHttpScoresLikeReplay) {
  const std::string dir = datasetDir();
  if (access((dir + "/imu.csv").c_str(), R_OK) != 0) GTEST_SKIP() << "no dataset at " << dir;
  const std::string cfg_path = writeConfig();
  const std::string tmp = ::testing::TempDir() + "/client_stream_test";
  std::filesystem::remove_all(tmp);
  std::filesystem::create_directories(tmp);
  ServerFixture f;
  stream::StreamConfig c;
  c.url = f.url();
  c.dataset_dir = dir;
  c.gnss_path = dir + "/gnss_coast.pos";
  c.config_path = cfg_path;
  c.max_propagation_s = 15.0;  // the README main job
  c.vehicle_id = "drive-0708";
  c.speed = 0.0;
  c.realtime_outputs = {tmp + "/rt.pos", tmp + "/rt.csv", tmp + "/rt.geojson"};
  c.smoothed_outputs = {tmp + "/sm.pos"};
  std::size_t progress_calls = 0;
  double max_live_error_m = 0.0;
  bool done = false;
  Result<stream::StreamResult> r = stream::runStream(c, [&](const stream::StreamProgress& p) {
    ++progress_calls;
    if (std::isfinite(p.error_m)) max_live_error_m = std::max(max_live_error_m, p.error_m);
    done = p.done;
  });
  ASSERT_TRUE(r.ok()) << r.status().toString();
  EXPECT_GT(r->batches, 5000u);  // ~549 s at 10 batches/s
  EXPECT_EQ(progress_calls, r->batches);
  EXPECT_TRUE(done);
  EXPECT_GT(max_live_error_m, 1.0);   // the live error sees the outage drift ...
  EXPECT_LT(max_live_error_m, 20.0);  // ... and is a distance from the truth, not from the origin
  EXPECT_EQ(r->imu_accepted, r->imu_sent);
  EXPECT_EQ(r->gnss_accepted, r->gnss_sent);
  EXPECT_EQ(r->imu_sent, 54858u);
  EXPECT_EQ(r->gnss_sent, r->gnss.size());
  EXPECT_EQ(r->rejected, 0u);
  EXPECT_EQ(r->retries, 0u);
  EXPECT_EQ(r->duplicates, 0u);
  EXPECT_EQ(r->options.max_propagation_s, 15.0);
  EXPECT_EQ(r->options.smoothing_latency, 2);
  EXPECT_EQ(r->ingest_latency_s.size(), r->batches);
  // The session is gone at the end.
  EXPECT_FALSE(f.svc.estimate("drive-0708", std::nullopt).ok());

  // Smoothed: rtfgo-replay in-process on the same data and options gives the same table.
  replay::ReplayConfig rc;
  rc.dataset_dir = dir;
  rc.gnss_path = c.gnss_path;
  rc.config_path = cfg_path;
  rc.max_propagation_s = 15.0;
  rc.tau = 2;
  Result<replay::ReplayResult> ref = replay::runReplay(rc);
  ASSERT_TRUE(ref.ok()) << ref.status().toString();
  ASSERT_EQ(ref->metrics.size(), r->smoothed_metrics.size());
  ASSERT_EQ(ref->metrics.size(), 2u);  // whole, coast
  for (std::size_t k = 0; k < ref->metrics.size(); ++k) {
    const eval::SegmentMetrics &a = r->smoothed_metrics[k], &b = ref->metrics[k];
    EXPECT_EQ(a.segment, b.segment);
    EXPECT_EQ(a.solved_epochs, b.solved_epochs) << b.segment;
    // 1e-5 m: far below the printed 0.01 m (the CLI test compares the printed
    // table exactly). It held to 1e-6 m up to revision 6649ed7; with the
    // estimator commits after it the server's run differs by ~2e-6 m RMSE.
    EXPECT_NEAR(a.rmse_3d_m, b.rmse_3d_m, 1e-5) << b.segment;
    EXPECT_NEAR(a.rmse_h_m, b.rmse_h_m, 1e-5) << b.segment;
    EXPECT_NEAR(a.rmse_v_m, b.rmse_v_m, 1e-5) << b.segment;
    EXPECT_EQ(a.availability_at_pct, b.availability_at_pct) << b.segment;
  }
  // Real time: the replay's tau = 0 outputs (10 Hz clock) vs the server's
  // current estimate after each batch. Same data and causality, different
  // sampling instants: within 0.15 m RMSE and 1 point of availability / A(theta)
  // (measured: coast 2.06 vs 2.02 m, 91.5 vs 91.5 %; whole 1.15 vs 1.12 m, 88.3 vs 88.5 %).
  rc.tau = 0;
  Result<replay::ReplayResult> rt_ref = replay::runReplay(rc);
  ASSERT_TRUE(rt_ref.ok()) << rt_ref.status().toString();
  ASSERT_EQ(rt_ref->metrics.size(), r->realtime_metrics.size());
  for (std::size_t k = 0; k < rt_ref->metrics.size(); ++k) {
    const eval::SegmentMetrics &a = r->realtime_metrics[k], &b = rt_ref->metrics[k];
    EXPECT_EQ(a.segment, b.segment);
    EXPECT_NEAR(a.rmse_3d_m, b.rmse_3d_m, 0.15) << b.segment;
    EXPECT_NEAR(a.availability_pct, b.availability_pct, 1.0) << b.segment;
    for (std::size_t t = 0; t < b.thresholds_m.size(); ++t) {
      if (b.thresholds_m[t] >= 5.0) {
        EXPECT_NEAR(a.availability_at_pct[t], b.availability_at_pct[t], 1.0) << b.segment;
      }
    }
  }
  const eval::SegmentMetrics* coast = segment(r->realtime_metrics, "coast");
  ASSERT_NE(coast, nullptr);
  EXPECT_EQ(coast->truth_epochs, 164);
  EXPECT_GT(coast->availability_pct, 85.0);  // the 15 s cap bridges most of each 16 s outage
  // The GNSS input has no fix inside the outages the coast segment scores.
  ASSERT_NE(segment(r->gnss_metrics, "coast"), nullptr);
  EXPECT_EQ(segment(r->gnss_metrics, "coast")->solved_epochs, 0);

  // The files parse back. .pos: one row per estimate with a solution, same positions.
  EXPECT_EQ(r->files_written.size(), 4u);
  for (const auto& [path, all] : {std::pair{c.realtime_outputs[0], &r->realtime}, std::pair{c.smoothed_outputs[0], &r->smoothed}}) {
    const std::vector<Estimate> want = solutions(*all);
    Result<std::vector<GnssFix>> back = io::readRtklibPos(path);
    ASSERT_TRUE(back.ok()) << path << ": " << back.status().toString();
    ASSERT_EQ(back->size(), want.size()) << path;
    ASSERT_GT(want.size(), 400u);
    for (std::size_t k = 0; k < want.size(); k += 97) {
      EXPECT_NEAR(nsToSeconds(back.value()[k].t_ns - want[k].t_ns), 0.0, 1e-3) << path << " row " << k;
      EXPECT_NEAR(back.value()[k].lat_deg, want[k].lat_deg, 1e-8) << path << " row " << k;
      EXPECT_NEAR(back.value()[k].lon_deg, want[k].lon_deg, 1e-8) << path << " row " << k;
      EXPECT_NEAR(back.value()[k].h_m, want[k].h_m, 1e-3) << path << " row " << k;
    }
  }
  // CSV: a header and one row per estimate, all statuses.
  EXPECT_EQ(dataLines(c.realtime_outputs[1]), r->realtime.size() + 1);
  {
    std::ifstream in(c.realtime_outputs[1]);
    std::string header;
    std::getline(in, header);
    EXPECT_EQ(header.rfind("t_gps_s,kind,status,", 0), 0u) << header;
  }
  // GeoJSON: every estimate with a solution, in parts broken at the outages the cap does not bridge.
  {
    std::ifstream in(c.realtime_outputs[2]);
    const nlohmann::json j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
    ASSERT_FALSE(j.is_discarded());
    const nlohmann::json& f = j["features"][0];
    EXPECT_EQ(f["properties"]["count"].get<std::size_t>(), solutions(r->realtime).size());
    std::size_t coords = 0;
    for (const auto& part : f["geometry"]["coordinates"]) coords += part.size();
    EXPECT_LE(coords, solutions(r->realtime).size());
    EXPECT_GE(coords + 20, solutions(r->realtime).size());  // only single-point pieces are dropped
    EXPECT_GE(f["geometry"]["coordinates"].size(), 2u);
  }

  // The figures' content: the availability figures on one 0-100 % scale, the outage
  // close-up marks the real-time points inside the outage, and the error figure says
  // when the GNSS input is the truth source (drive-0708's truth is its own RTK track).
  {
    const std::vector<stream::NamedFigure> figures = stream::streamFigures(r.value(), "drive-0708");
    int availability = 0;
    bool outage_marked = false, gnss_note = false;
    for (const stream::NamedFigure& f : figures) {
      if (f.file_name.rfind("availability_", 0) == 0) {
        ++availability;
        EXPECT_EQ(f.figure.y_min, 0.0) << f.file_name;
        EXPECT_EQ(f.figure.y_max, 100.0) << f.file_name;
      }
      for (const plot::Series& s : f.figure.series) {
        if (f.file_name == "trajectory_outage.png" && s.title == "real-time during the outage") {
          outage_marked = !s.x.empty();
        }
        if (f.file_name == "error_time.png" && s.title.rfind("GNSS input", 0) == 0) {
          gnss_note = s.title.find("truth source") != std::string::npos;
        }
      }
    }
    EXPECT_EQ(availability, 2);
    EXPECT_TRUE(outage_marked);
    EXPECT_TRUE(gnss_note);
  }
  // Figures: valid PNGs of the requested size.
  if (!plot::gnuplotAvailable()) GTEST_SKIP() << "gnuplot not on PATH: figures not checked";
  Result<std::vector<std::string>> figs = stream::writeStreamPlots(tmp + "/plots", r.value(), "drive-0708");
  ASSERT_TRUE(figs.ok()) << figs.status().toString();
  const std::vector<std::pair<std::string, plot::PngSize>> want = {{"trajectory_enu.png", {1100, 900}},
                                                                   {"trajectory_outage.png", {1100, 800}},
                                                                   {"error_time.png", {1400, 650}},
                                                                   {"availability_whole.png", {1000, 700}},
                                                                   {"availability_coast.png", {1000, 700}},
                                                                   {"integrity_gnss.png", {1000, 700}},
                                                                   {"integrity_realtime.png", {1000, 700}},
                                                                   {"integrity_smoothed.png", {1000, 700}}};
  ASSERT_EQ(figs->size(), want.size());
  for (const auto& [name, size] : want) {
    const std::string path = tmp + "/plots/" + name;
    Result<plot::PngSize> png = plot::readPngSize(path);
    ASSERT_TRUE(png.ok()) << png.status().toString();
    EXPECT_EQ(png->width_px, size.width_px) << name;
    EXPECT_EQ(png->height_px, size.height_px) << name;
    EXPECT_GT(std::filesystem::file_size(path), 10000u) << name;  // drawn, not an empty frame
  }
}

TEST(ClientStream, PacesInDataTimeAndReportsErrors) {
  const std::string dir = datasetDir();
  if (access((dir + "/imu.csv").c_str(), R_OK) != 0) GTEST_SKIP() << "no dataset at " << dir;
  ServerFixture f;
  stream::StreamConfig c;
  c.url = f.url();
  c.dataset_dir = dir;
  c.speed = 600.0;  // ~549 s of data -> at least ~0.91 s of wall time
  Result<stream::StreamResult> r = stream::runStream(c);
  ASSERT_TRUE(r.ok()) << r.status().toString();
  EXPECT_GE(r->wall_time_s, 0.85);  // a lower bound only: pacing sleeps, never hurries

  stream::StreamConfig bad = c;
  bad.dataset_dir = dir + "/missing";
  EXPECT_FALSE(stream::runStream(bad).ok());
  stream::StreamConfig no_server = c;
  no_server.url = "http://127.0.0.1:1";
  no_server.client.max_attempts = 2;
  no_server.client.backoff_initial_s = 0.01;
  no_server.client.retry_for_s = 0.0;
  Result<stream::StreamResult> down = stream::runStream(no_server);
  ASSERT_FALSE(down.ok());
  EXPECT_EQ(down.status().code(), StatusCode::kIoError) << down.status().toString();
}

TEST(ClientStream, BadOutputFailsBeforeAnythingIsSent) {
  ServerFixture f;
  stream::StreamConfig c;
  c.url = f.url();
  c.dataset_dir = datasetDir();
  c.vehicle_id = "never-created";
  c.realtime_outputs = {::testing::TempDir() + "/rt.txt"};
  Result<stream::StreamResult> r = stream::runStream(c);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("rt.txt"), std::string::npos) << r.status().message();
  EXPECT_FALSE(f.svc.estimate("never-created", std::nullopt).ok());  // no session was created
}

}  // namespace
}  // namespace rtfgo

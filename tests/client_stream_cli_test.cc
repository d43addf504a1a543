// The rtfgo-stream executable end to end (built next to this test, in the
// build root) against an in-process rtfgo-server on 127.0.0.1, port 0: the
// README main job's flags on the shipped dataset print rtfgo-replay's table
// (the smoothed one identical to rtfgo-replay --tau 2's), progress lines on a
// non-terminal stderr, --json, --quiet, exit codes.
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "eval/table.h"
#include "rtfgo/io/nmea.h"
#include "rtfgo/io/rtklib_pos.h"
#include "server/http_server.h"
#include "server/service.h"
#include "server/test_http_server.h"
#include "tests/support/test_files.h"
#include "tools/replay/replay.h"

extern char** environ;

namespace rtfgo {
namespace {

using test::sourceDir;

std::string streamExe() {
  return (std::filesystem::read_symlink("/proc/self/exe").parent_path() / "rtfgo-stream").string();
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct ExeRun {
  int exit_code = -1;
  std::string out, err;
};

// Runs rtfgo-stream with `args`, stdout and stderr into files (so stderr is not a terminal).
ExeRun runStream(const std::vector<std::string>& args) {
  const std::string base = ::testing::TempDir() + "/client_stream_cli_" + std::to_string(getpid());
  const std::string out_path = base + ".out", err_path = base + ".err";
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  posix_spawn_file_actions_addopen(&fa, STDERR_FILENO, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  std::vector<std::string> argv_s{streamExe()};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  ExeRun r;
  pid_t pid = 0;
  if (posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ) == 0) {
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  posix_spawn_file_actions_destroy(&fa);
  r.out = slurp(out_path);
  r.err = slurp(err_path);
  return r;
}

struct ServerFixture : server::testing::LoopbackHttpServer {
  ServerFixture() : LoopbackHttpServer(config()) {}
  static server::ServerConfig config() {
    server::ServerConfig c;
    c.workers = 2;
    c.http_threads = 4;
    return c;
  }
};

class StreamCli : public ::testing::Test {
 protected:
  void SetUp() override {
    if (access(streamExe().c_str(), X_OK) != 0) GTEST_SKIP() << "no " << streamExe() << " (build target rtfgo-stream)";
    dir_ = sourceDir() + "/tests/data/drive-0708";
    if (access((dir_ + "/imu.csv").c_str(), R_OK) != 0) GTEST_SKIP() << "no dataset at " << dir_;
    // config/estimator.json without the wall-time cap on solves (deterministic under load).
    cfg_ = ::testing::TempDir() + "/client_stream_cli_estimator.json";
    std::ifstream in(sourceDir() + "/config/estimator.json");
    nlohmann::json j = nlohmann::json::parse(in);
    j["max_solve_time_s"] = 10.0;
    std::ofstream(cfg_) << j.dump(2);
  }
  // The README main job's flags.
  std::vector<std::string> mainJob(const std::string& url) const {
    return {"--url", url, "--dataset", dir_, "--gnss", dir_ + "/gnss_coast.pos", "--config", cfg_, "--max-propagation", "15"};
  }
  Result<replay::ReplayResult> replaySmoothed() const {
    replay::ReplayConfig rc;
    rc.dataset_dir = dir_;
    rc.gnss_path = dir_ + "/gnss_coast.pos";
    rc.config_path = cfg_;
    rc.max_propagation_s = 15.0;
    rc.tau = 2;
    return replay::runReplay(rc);
  }
  std::string dir_, cfg_;
};

TEST_F(StreamCli, MainJobPrintsReplaysTableAndProgressLines) {
  ServerFixture f;
  const std::string geo = ::testing::TempDir() + "/client_stream_cli_rt.geojson";
  std::vector<std::string> args = mainJob(f.url());
  args.insert(args.end(), {"--out", geo, "--vehicle", "cli-car"});
  const ExeRun run = runStream(args);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  Result<replay::ReplayResult> ref = replaySmoothed();
  ASSERT_TRUE(ref.ok()) << ref.status().toString();
  // The smoothed table is rtfgo-replay's, to the printed digit.
  const std::string table = eval::formatMetricsTable(ref->metrics, dir_ + " (smoothed)");
  EXPECT_NE(run.out.find(table), std::string::npos) << "want:\n" << table << "\ngot:\n" << run.out;
  EXPECT_NE(run.out.find("## " + dir_ + " (real time)"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("| coast | 164 |"), std::string::npos) << run.out;
  // The integrity tables below the accuracy tables, the smoothed one replay's.
  EXPECT_NE(run.out.find("integrity (real time):\n| segment | epochs with sd | misleading %"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("integrity (GNSS input):"), std::string::npos) << run.out;
  const std::string integrity = eval::formatIntegrityTable(ref->metrics);
  ASSERT_FALSE(integrity.empty());
  EXPECT_NE(run.out.find("integrity (smoothed):\n" + integrity), std::string::npos) << "want:\n" << integrity << "\ngot:\n" << run.out;
  EXPECT_NE(run.out.find("wrote " + geo), std::string::npos) << run.out;
  EXPECT_TRUE(std::filesystem::file_size(geo) > 1000u);
  // stderr is a file: a plain progress line at every 10 %, no carriage returns.
  std::size_t lines = 0, pos = 0;
  while ((pos = run.err.find("rtfgo-stream: ", pos)) != std::string::npos) {
    ++lines;
    ++pos;
  }
  EXPECT_EQ(lines, 11u) << run.err;
  EXPECT_NE(run.err.find("100.0%  t 548.7/548.7 s"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find(" err "), std::string::npos) << run.err;  // the live error vs truth
  EXPECT_EQ(run.err.find('\r'), std::string::npos);
}

TEST_F(StreamCli, JsonAndQuiet) {
  ServerFixture f;
  std::vector<std::string> args = mainJob(f.url());
  const std::string nmea = ::testing::TempDir() + "/client_stream_cli_rt.txt";
  const std::string pos = ::testing::TempDir() + "/client_stream_cli_rt.pos";
  args.insert(args.end(), {"--json", "--quiet", "--nmea-out", nmea, "--out", pos});
  const ExeRun run = runStream(args);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_TRUE(run.err.empty()) << run.err;
  const nlohmann::json j = nlohmann::json::parse(run.out, nullptr, /*allow_exceptions=*/false);
  ASSERT_FALSE(j.is_discarded()) << run.out;
  EXPECT_EQ(j["imu_sent"], 54858);
  EXPECT_EQ(j["rejected"], 0);
  EXPECT_EQ(j["tau"], 2);
  EXPECT_EQ(j["max_propagation_s"], 15.0);
  for (const char* k : {"p50", "p90", "p99", "max"}) EXPECT_TRUE(j["ingest_latency_ms"][k].is_number()) << k;
  Result<replay::ReplayResult> ref = replaySmoothed();
  ASSERT_TRUE(ref.ok());
  ASSERT_EQ(j["smoothed_segments"].size(), ref->metrics.size());
  for (std::size_t k = 0; k < ref->metrics.size(); ++k) {
    EXPECT_EQ(j["smoothed_segments"][k]["segment"], ref->metrics[k].segment);
    EXPECT_NEAR(j["smoothed_segments"][k]["rmse_3d_m"].get<double>(), ref->metrics[k].rmse_3d_m, 1e-5);
    // Integrity figures from the sd the server sent (one epoch of 549 is 0.18 %).
    EXPECT_EQ(j["smoothed_segments"][k]["integrity_epochs"], ref->metrics[k].integrity_epochs);
    EXPECT_NEAR(j["smoothed_segments"][k]["misleading_pct"].get<double>(), ref->metrics[k].misleading_pct, 0.1);
    EXPECT_NEAR(j["smoothed_segments"][k]["hazardous_pct"].get<double>(), ref->metrics[k].hazardous_pct, 0.1);
    EXPECT_NEAR(j["smoothed_segments"][k]["median_error_to_sd"].get<double>(), ref->metrics[k].median_error_to_sd, 1e-3);
  }
  ASSERT_EQ(j["realtime_segments"].size(), 2u);
  EXPECT_GT(j["realtime_segments"][1]["availability_pct"].get<double>(), 85.0);
  ASSERT_EQ(j["gnss_segments"].size(), 2u);
  EXPECT_GT(j["realtime_segments"][0]["integrity_epochs"].get<int>(), 0);
  EXPECT_GT(j["gnss_segments"][0]["integrity_epochs"].get<int>(), 0);  // the .pos sd columns
  // A(theta) in ascending theta.
  const nlohmann::json& a = j["smoothed_segments"][0]["A_pct"];
  ASSERT_EQ(a.size(), 8u);
  for (std::size_t k = 1; k < a.size(); ++k) EXPECT_LT(a[k - 1]["theta_m"], a[k]["theta_m"]) << a.dump();
  // The real-time trajectory as NMEA (read back) and as .pos: the same epochs, the
  // class of the RTK-fixed input (.pos Q 1, GGA 4 which the reader maps to Q 1).
  Result<std::vector<GnssFix>> from_nmea = io::readNmea(nmea);
  Result<std::vector<GnssFix>> from_pos = io::readRtklibPos(pos);
  ASSERT_TRUE(from_nmea.ok()) << from_nmea.status().toString();
  ASSERT_TRUE(from_pos.ok()) << from_pos.status().toString();
  // Rows still initializing are Q 5 in the .pos and a no-position GGA in NMEA.
  std::vector<GnssFix> solved;
  for (const GnssFix& p : from_pos.value()) {
    if (p.quality != 5) solved.push_back(p);
  }
  ASSERT_GT(solved.size(), 1000u);
  ASSERT_EQ(from_nmea->size(), solved.size());
  for (std::size_t k = 0; k < solved.size(); k += 97) {
    const GnssFix& n = from_nmea.value()[k];
    const GnssFix& p = solved[k];
    EXPECT_LE(std::llabs(n.t_ns - p.t_ns), 5000000LL) << k;
    EXPECT_NEAR(n.lat_deg, p.lat_deg, 1e-8) << k;
    EXPECT_NEAR(n.lon_deg, p.lon_deg, 1e-8) << k;
    EXPECT_NEAR(n.h_m, p.h_m, 1e-3) << k;
    EXPECT_EQ(p.quality, 1) << k;
    EXPECT_EQ(n.quality, 1) << k;
    EXPECT_NEAR(std::sqrt(n.cov_enu_m2(2, 2)), std::sqrt(p.cov_enu_m2(2, 2)), 2e-4) << k;
  }
}

TEST_F(StreamCli, ExitCodes) {
  const ExeRun help = runStream({"--help"});
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_EQ(help.out.rfind("usage: rtfgo-stream", 0), 0u) << help.out;
  const ExeRun bad = runStream({"--dataset", dir_, "--speed", "fast"});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--speed"), std::string::npos) << bad.err;
  const ExeRun down = runStream({"--dataset", dir_, "--url", "http://127.0.0.1:1", "--quiet", "--retry-for", "0"});
  EXPECT_EQ(down.exit_code, 1);
  EXPECT_NE(down.err.find("rtfgo-stream: "), std::string::npos) << down.err;
}

}  // namespace
}  // namespace rtfgo

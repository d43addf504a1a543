// rtfgo-load end to end: the executable (built next to this test) runs a few
// vehicles for a few seconds against a spawned server, over HTTP and over DDS
// (inside a private network namespace; skipped when the kernel does not permit
// one), and its --json report is parsed: no error, no loss, every batch
// acknowledged, latency percentiles present and ordered. Also: a non-loopback
// target is refused, and the ramp mode finds the largest passing count.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <cstdio>
#include <string>

namespace {

std::string loadBinary() {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return "";
  const std::string self(buf, static_cast<std::size_t>(n));
  return self.substr(0, self.rfind('/')) + "/rtfgo-load";
}

struct ToolRun {
  int exit_code = -1;
  std::string out;
};

// Runs rtfgo-load with `args` (stderr discarded), returns its exit code and stdout.
ToolRun runTool(const std::string& args) {
  ToolRun r;
  const std::string cmd = "'" + loadBinary() + "' " + args + " 2>/dev/null";
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return r;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int st = pclose(p);
  r.exit_code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

void expectPercentiles(const nlohmann::json& j, const char* key) {
  ASSERT_TRUE(j.contains(key)) << key;
  const nlohmann::json& p = j[key];
  for (const char* f : {"p50", "p90", "p99", "max"}) ASSERT_TRUE(p.contains(f) && p[f].is_number()) << key << "." << f;
  EXPECT_GT(p["n"].get<int>(), 0) << key;
  EXPECT_GE(p["p50"].get<double>(), 0.0);
  EXPECT_LE(p["p50"].get<double>(), p["p90"].get<double>());
  EXPECT_LE(p["p90"].get<double>(), p["p99"].get<double>());
  EXPECT_LE(p["p99"].get<double>(), p["max"].get<double>());
}

// The report of a clean run: every field, nothing lost, nothing refused.
void expectClean(const nlohmann::json& j, int sessions, int min_batches) {
  for (const char* f : {"sessions", "batches_sent", "batches_acked", "errors", "lost", "lost_samples", "samples_sent",
                        "samples_accepted", "throughput", "errors_by_kind"}) {
    ASSERT_TRUE(j.contains(f)) << f;
  }
  EXPECT_EQ(j["sessions"].get<int>(), sessions);
  EXPECT_GE(j["batches_sent"].get<int>(), min_batches);
  EXPECT_EQ(j["batches_acked"], j["batches_sent"]);
  EXPECT_EQ(j["errors"].get<int>(), 0) << j["errors_by_kind"].dump() << " " << j["first_error"];
  EXPECT_EQ(j["lost"].get<int>(), 0);
  EXPECT_EQ(j["lost_samples"].get<int>(), 0);
  EXPECT_GT(j["samples_sent"].get<int>(), 0);
  // The spawned server's own count agrees with the acknowledgements.
  ASSERT_TRUE(j.contains("server"));
  EXPECT_EQ(j["server"]["samples_accepted"], j["samples_accepted"]);
  EXPECT_GT(j["throughput"]["batches_per_s"].get<double>(), 0.0);
  expectPercentiles(j, "ingest_latency_ms");
  expectPercentiles(j, "estimate_latency_ms");
}

class LoadTool : public ::testing::Test {
 protected:
  void SetUp() override {
    if (access(loadBinary().c_str(), X_OK) != 0) GTEST_SKIP() << "rtfgo-load not built next to the test";
  }
};

TEST_F(LoadTool, HttpFewSessionsNoLossNoErrors) {
  const ToolRun r = runTool("--sessions 4 --duration 3 --variants 2 --json");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out, nullptr, false);
  ASSERT_FALSE(j.is_discarded()) << r.out;
  EXPECT_EQ(j["transport"], "http");
  expectClean(j, 4, 4 * 30);  // 10 batches/s for 3 s each
  EXPECT_EQ(j["batches_sent"].get<int>(), 4 * 30);
  EXPECT_EQ(j["samples_sent"].get<int>(), 4 * 30 * 10 + 4 * 3);  // 10 IMU per batch + 1 Hz fixes
}

TEST_F(LoadTool, DdsFewSessionsNoLossNoErrorsInPrivateNetns) {
  const ToolRun r = runTool("--dds --require-netns --sessions 4 --duration 3 --variants 2 --json");
  if (r.exit_code == 3) GTEST_SKIP() << "no private network namespace permitted (unshare(CLONE_NEWNET)): DDS not run";
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out, nullptr, false);
  ASSERT_FALSE(j.is_discarded()) << r.out;
  EXPECT_EQ(j["transport"], "dds");
  EXPECT_TRUE(j["isolated_netns"].get<bool>());
  expectClean(j, 4, 4 * 30 + 4 * 3);  // IMU batches + one GNSS batch per fix
  // A current estimate per batch (the topic keeps the newest per vehicle, so
  // under load one may supersede an unread one: allow a few).
  EXPECT_GE(j["estimates"].get<double>(), 0.95 * j["batches_sent"].get<double>());
}

// The receive paths: by default acks/estimates are taken by listeners and the
// spawned server ingests from its readers' listener; the former paths (reader
// thread woken by a waitset, the adapter's own thread) still give a clean run.
TEST_F(LoadTool, DdsReceivePathsReportedAndBothClean) {
  const ToolRun def = runTool("--dds --require-netns --sessions 3 --duration 2 --variants 1 --json");
  if (def.exit_code == 3) GTEST_SKIP() << "no private network namespace permitted (unshare(CLONE_NEWNET)): DDS not run";
  ASSERT_EQ(def.exit_code, 0) << def.out;
  const nlohmann::json d = nlohmann::json::parse(def.out, nullptr, false);
  ASSERT_FALSE(d.is_discarded()) << def.out;
  EXPECT_EQ(d["dds_reader"], "listener");
  EXPECT_EQ(d["server_dds_ingest"], "on-receive");
  expectClean(d, 3, 3 * 20 + 3 * 2);
  const ToolRun old = runTool(
      "--dds --require-netns --sessions 3 --duration 2 --variants 1 --dds-reader waitset --server-dds-ingest thread --json");
  ASSERT_EQ(old.exit_code, 0) << old.out;
  const nlohmann::json o = nlohmann::json::parse(old.out, nullptr, false);
  ASSERT_FALSE(o.is_discarded()) << old.out;
  EXPECT_EQ(o["dds_reader"], "waitset");
  EXPECT_EQ(o["server_dds_ingest"], "thread");
  expectClean(o, 3, 3 * 20 + 3 * 2);
  EXPECT_EQ(runTool("--dds --dds-reader poll --sessions 1 --duration 1").exit_code, 2);
  EXPECT_EQ(runTool("--dds --server-dds-ingest inline --sessions 1 --duration 1").exit_code, 2);
}

TEST_F(LoadTool, RefusesNonLoopbackTargets) {
  EXPECT_EQ(runTool("--url http://10.1.2.3:8080 --sessions 1 --duration 1").exit_code, 2);
  EXPECT_EQ(runTool("--dds --dds-interface eth0 --sessions 1 --duration 1").exit_code, 2);
  EXPECT_EQ(runTool("--sessions 0").exit_code, 2);
}

TEST_F(LoadTool, RampFindsTheLargestPassingCount) {
  const ToolRun ok = runTool("--ramp --ramp-start 2 --ramp-max 3 --duration 2 --variants 1 --target-p99-ms 2000 --json");
  ASSERT_EQ(ok.exit_code, 0) << ok.out;
  const nlohmann::json j = nlohmann::json::parse(ok.out, nullptr, false);
  ASSERT_FALSE(j.is_discarded()) << ok.out;
  EXPECT_EQ(j["ramp"]["max_sessions_meeting_target"].get<int>(), 3);
  EXPECT_EQ(j["ramp"]["trials"].size(), 2u);
  EXPECT_EQ(j["sessions"].get<int>(), 3);
  // An impossible target: nothing passes, exit 1.
  const ToolRun no = runTool("--ramp --ramp-start 2 --ramp-max 3 --duration 1 --variants 1 --target-p99-ms 0.000001 --json");
  EXPECT_EQ(no.exit_code, 1);
  const nlohmann::json k = nlohmann::json::parse(no.out, nullptr, false);
  ASSERT_FALSE(k.is_discarded()) << no.out;
  EXPECT_EQ(k["ramp"]["max_sessions_meeting_target"].get<int>(), 0);
}

}  // namespace

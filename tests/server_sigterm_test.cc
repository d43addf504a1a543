// The rtfgo-server executable: starts on port 0, serves, and on SIGTERM
// finishes in-flight work and exits 0. Skipped if the binary is not built.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Core>
// clang-format off
#include <httplib.h>
// clang-format on

#include <chrono>
#include <cstdio>
#include <string>
#include <thread>

#include "server/json_codec.h"
#include "server/test_support.h"
#include "tests/support/wait.h"

namespace rtfgo::server {
namespace {

using rtfgo::test::waitFor;

std::string serverBinary() {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return "";
  std::string self(buf, static_cast<std::size_t>(n));
  return self.substr(0, self.rfind('/')) + "/rtfgo-server";
}

TEST(ServerSigterm, ServesThenExitsCleanlyOnSigterm) {
  const std::string bin = serverBinary();
  if (access(bin.c_str(), X_OK) != 0) GTEST_SKIP() << "rtfgo-server not built next to the test";
  int out[2];
  ASSERT_EQ(pipe(out), 0);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    dup2(out[1], STDOUT_FILENO);
    close(out[0]);
    execl(bin.c_str(), bin.c_str(), "--http-port", "0", "--log-level", "warn", "--workers", "1", "--data-dir",
          "none", static_cast<char*>(nullptr));
    _exit(127);
  }
  close(out[1]);
  FILE* f = fdopen(out[0], "r");
  char line[256] = {0};
  ASSERT_NE(fgets(line, sizeof line, f), nullptr);
  int port = 0;
  ASSERT_EQ(std::sscanf(line, "listening http://127.0.0.1:%d", &port), 1) << line;
  httplib::Client c("127.0.0.1", port);
  ASSERT_EQ(c.Post("/v1/sessions", R"({"vehicle_id": "sig"})", "application/json")->status, 201);
  const sim::SimData d = sim::simulate(testing::urbanSim(1, 2.0));
  const auto batches = testing::makeBatches(d, 10);
  for (const IngestBatch& b : batches) {
    auto r = c.Post("/v1/sessions/sig/measurements", json_codec::batchJson(b, json_codec::BatchShape::kMixed),
                    "application/json");
    ASSERT_TRUE(r && r->status == 200);
  }
  EXPECT_EQ(c.Get("/readyz")->status, 200);
  ASSERT_EQ(kill(pid, SIGTERM), 0);
  int status = 0;
  pid_t done = 0;
  // Generous: a sanitizer build drains and exits much slower than Release.
  waitFor([&] { return (done = waitpid(pid, &status, WNOHANG)) != 0; }, 30.0);
  if (done == 0) {
    kill(pid, SIGKILL);
    waitpid(pid, &status, 0);
    FAIL() << "rtfgo-server did not exit within 30 s of SIGTERM";
  }
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  fclose(f);
}

}  // namespace
}  // namespace rtfgo::server

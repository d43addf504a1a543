// The rtfgo-replay executable (built next to this test) on the shipped dataset:
// the options dump only with --verbose, the table headers with their units.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "tests/support/test_files.h"

namespace rtfgo {
namespace {

std::string replayExe() {
  return (std::filesystem::read_symlink("/proc/self/exe").parent_path() / "rtfgo-replay").string();
}

struct ExeRun {
  int exit_code = -1;
  std::string out, err;
};

ExeRun runReplay(const std::string& extra) {
  const std::string dir = test::sourceDir() + "/tests/data/drive-0708";
  const std::string out = test::tempPath("replay_cli", "out.txt"), err = test::tempPath("replay_cli", "err.txt");
  const std::string cmd =
      replayExe() + " --dataset " + dir + " --gnss " + dir + "/gnss_coast.pos " + extra + " > " + out + " 2> " + err;
  ExeRun r;
  const int status = std::system(cmd.c_str());
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  auto slurp = [](const std::string& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

class ReplayCli : public ::testing::Test {
 protected:
  void SetUp() override {
    if (access(replayExe().c_str(), X_OK) != 0) GTEST_SKIP() << "no " << replayExe() << " (build target rtfgo-replay)";
    if (access((test::sourceDir() + "/tests/data/drive-0708/imu.csv").c_str(), R_OK) != 0) GTEST_SKIP() << "no dataset";
  }
};

TEST_F(ReplayCli, OptionsOnlyWithVerbose) {
  const ExeRun plain = runReplay("");
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  EXPECT_EQ(plain.err.find("EstimatorOptions:"), std::string::npos) << plain.err;
  EXPECT_NE(plain.out.find("| segment | truth epochs | avail % | 3D RMSE m | H RMSE m |"), std::string::npos)
      << plain.out;
  const ExeRun verbose = runReplay("--verbose");
  ASSERT_EQ(verbose.exit_code, 0) << verbose.err;
  EXPECT_NE(verbose.err.find("EstimatorOptions:"), std::string::npos) << verbose.err;
  // The same tables (the lines before them carry wall times).
  EXPECT_EQ(verbose.out.substr(verbose.out.find("## ")), plain.out.substr(plain.out.find("## ")));
  // --quiet is still accepted (and prints no options either).
  const ExeRun quiet = runReplay("--quiet");
  ASSERT_EQ(quiet.exit_code, 0) << quiet.err;
  EXPECT_EQ(quiet.err.find("EstimatorOptions:"), std::string::npos) << quiet.err;
}

}  // namespace
}  // namespace rtfgo

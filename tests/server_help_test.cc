// The --help of rtfgo-server and of every tool is a manual: it exits 0, names
// its exit codes, and the server's lists every config field as a flag with its
// default (taken from ServerConfig{} here, independently of the help's own
// code) and points to no source-tree contract file. Runs the executables built
// next to this test (tests/CMakeLists.txt builds them with it).
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "server/server_config.h"

namespace rtfgo::server {
namespace {

std::string besideTest(const std::string& name) {
  std::array<char, 4096> buf{};
  const ssize_t n = readlink("/proc/self/exe", buf.data(), buf.size() - 1);
  if (n <= 0) return "";
  const std::string self(buf.data(), static_cast<std::size_t>(n));
  return self.substr(0, self.rfind('/')) + "/" + name;
}

// stdout of `exe --help`; *rc its exit status.
std::string help(const std::string& exe, int* rc) {
  std::string out;
  FILE* p = popen(("'" + exe + "' --help 2>&1").c_str(), "r");
  if (p == nullptr) return out;
  std::array<char, 4096> buf{};
  for (std::size_t n; (n = std::fread(buf.data(), 1, buf.size(), p)) > 0;) out.append(buf.data(), n);
  const int status = pclose(p);
  *rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return out;
}

TEST(ServerHelp, ListsEveryConfigFieldWithItsDefaultAndTheExitCodes) {
  const std::string exe = besideTest("rtfgo-server");
  ASSERT_EQ(access(exe.c_str(), X_OK), 0) << exe;
  int rc = -1;
  const std::string text = help(exe, &rc);
  EXPECT_EQ(rc, 0);
  EXPECT_NE(text.find("Exit codes: 0 "), std::string::npos) << text;
  EXPECT_EQ(text.find("openapi.yaml"), std::string::npos);
  EXPECT_EQ(text.find("proto/"), std::string::npos) << "names a source-tree file";
  const std::size_t table = text.find("Every config field is also a flag");  // the generated section
  ASSERT_NE(table, std::string::npos) << text;
  const nlohmann::json defaults = nlohmann::json::parse(serverConfigToJson(ServerConfig{}, false));
  int fields = 0;
  for (const auto& [key, value] : defaults.items()) {
    if (key[0] == '_' || value.is_object()) continue;
    std::string flag = "--" + key;
    for (char& c : flag) c = c == '_' ? '-' : c;
    const std::size_t at = text.find("\n  " + flag + " ", table);
    ASSERT_NE(at, std::string::npos) << flag;
    const std::size_t eol = text.find('\n', at + 1);
    EXPECT_NE(text.substr(at, eol - at).find(" " + value.dump()), std::string::npos)
        << flag << " default " << value.dump() << ": " << text.substr(at, eol - at);
    ++fields;
  }
  EXPECT_GT(fields, 40);
}

TEST(ServerHelp, EveryToolHasAManual) {
  for (const char* tool : {"rtfgo-stream", "rtfgo-replay", "rtfgo-load", "rtfgo-experiments", "rtfgo-allan", "rtfgo-spp"}) {
    const std::string exe = besideTest(tool);
    ASSERT_EQ(access(exe.c_str(), X_OK), 0) << exe;
    int rc = -1;
    const std::string text = help(exe, &rc);
    EXPECT_EQ(rc, 0) << tool;
    EXPECT_NE(text.find(std::string("usage: ") + tool), std::string::npos) << tool << ":\n" << text;
    EXPECT_NE(text.find("Exit codes: 0 "), std::string::npos) << tool << ":\n" << text;
    EXPECT_NE(text.find("--help"), std::string::npos) << tool;
  }
}

}  // namespace
}  // namespace rtfgo::server

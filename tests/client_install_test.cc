// The client is installable: `cmake --install <build> --component rtfgo_client`
// into a temporary prefix gives the shared library, the public headers and a
// CMake package; a tiny consumer project finds it with find_package(rtfgo),
// links rtfgo::client, builds and runs. The installed headers include only
// standard, Eigen and rtfgo/ headers (no Ceres, httplib, JSON or DDS).
// Needs the client built (it is: this binary links it) and cmake on PATH.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;

// Runs a shell command, output to `log`; the exit status.
int run(const std::string& cmd, const fs::path& log) {
  const int rc = std::system((cmd + " >" + log.string() + " 2>&1").c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(ClientInstall, FindPackageGivesAWorkingClientWithoutTransportHeaders) {
  const fs::path build = fs::read_symlink("/proc/self/exe").parent_path();  // tests land in the build root
  ASSERT_TRUE(fs::exists(build / "CMakeCache.txt")) << build;
  char tmpl[] = "/tmp/rtfgo-install-XXXXXX";
  ASSERT_NE(mkdtemp(tmpl), nullptr);
  const fs::path tmp = tmpl, prefix = tmp / "prefix", consumer = tmp / "consumer";

  ASSERT_EQ(run("cmake --install '" + build.string() + "' --component rtfgo_client --prefix '" + prefix.string() + "'",
                tmp / "install.log"),
            0)
      << slurp(tmp / "install.log");
  int headers = 0;
  for (const auto& f : fs::recursive_directory_iterator(prefix / "include")) {
    if (!f.is_regular_file()) continue;
    ++headers;
    std::ifstream in(f.path());
    for (std::string line; std::getline(in, line);) {
      if (line.rfind("#include", 0) != 0) continue;
      const bool ours = line.find("\"rtfgo/") != std::string::npos;
      const bool eigen = line.find("<Eigen/") != std::string::npos;
      const bool standard = line.find('<') != std::string::npos && line.find('.') == std::string::npos;
      EXPECT_TRUE(ours || eigen || standard) << f.path() << ": " << line;
      for (const char* banned : {"ceres", "httplib", "nlohmann", "dds"}) {
        EXPECT_EQ(line.find(banned), std::string::npos) << f.path() << ": " << line;
      }
    }
  }
  EXPECT_GE(headers, 5);
  EXPECT_TRUE(fs::exists(prefix / "lib" / "cmake" / "rtfgo" / "rtfgoConfig.cmake") ||
              fs::exists(prefix / "lib64" / "cmake" / "rtfgo" / "rtfgoConfig.cmake"));

  fs::create_directories(consumer);
  std::ofstream(consumer / "CMakeLists.txt") << R"(cmake_minimum_required(VERSION 3.20)
project(rtfgo_consumer CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(rtfgo 0.1 REQUIRED)
add_executable(consumer main.cc)
target_link_libraries(consumer PRIVATE rtfgo::client)
)";
  std::ofstream(consumer / "main.cc") << R"(#include <rtfgo/buffered_sender.h>
#include <rtfgo/client.h>
#include <cstdio>
int main() {
  rtfgo::Client bad("dds://999");        // malformed: an error value, no throw
  rtfgo::Client http("http://127.0.0.1:1");
  std::printf("%s|%d\n", bad.initStatus().toString().c_str(), http.transport() == rtfgo::TransportKind::kHttp);
  return bad.initStatus().code() == rtfgo::StatusCode::kInvalidArgument ? 0 : 3;
}
)";
  // Only the prefix: Ceres, httplib, DDS and JSON are not needed to consume it.
  // A sanitized library needs its sanitizer runtime linked into the program too.
  std::string link_flags;
#ifdef RTFGO_TEST_SANITIZERS
  link_flags = " '-DCMAKE_EXE_LINKER_FLAGS=-fsanitize=" RTFGO_TEST_SANITIZERS "'";
#endif
  ASSERT_EQ(run("cmake -S '" + consumer.string() + "' -B '" + (consumer / "b").string() +
                    "' -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH='" + prefix.string() + "'" + link_flags,
                tmp / "configure.log"),
            0)
      << slurp(tmp / "configure.log");
  ASSERT_EQ(run("cmake --build '" + (consumer / "b").string() + "'", tmp / "build.log"), 0) << slurp(tmp / "build.log");
  ASSERT_EQ(run("'" + (consumer / "b" / "consumer").string() + "'", tmp / "run.log"), 0) << slurp(tmp / "run.log");
  const std::string out = slurp(tmp / "run.log");
  EXPECT_NE(out.find("invalid_argument: client: malformed URL 'dds://999'"), std::string::npos) << out;
  EXPECT_NE(out.find("|1"), std::string::npos) << out;
  std::error_code ec;
  fs::remove_all(tmp, ec);
}

// The README's example is client/example.cc verbatim (which the build compiles).
TEST(ClientInstall, ReadmeExampleIsTheCompiledOne) {
  const char* env = std::getenv("RTFGO_SOURCE_DIR");
  const std::string file = __FILE__;
  const fs::path root = env != nullptr ? env : file.substr(0, file.rfind("/tests/"));
  const std::string example = slurp(root / "client" / "example.cc");
  const std::size_t body = example.find("\n\n");
  ASSERT_NE(body, std::string::npos);
  ASSERT_GT(example.size() - body, 500u);
  EXPECT_NE(slurp(root / "README.md").find(example.substr(body + 2)), std::string::npos)
      << "README.md lacks the current client/example.cc";
}

}  // namespace

// The client is installable: `cmake --install <build>` of the components client,
// client_dds and client_dev into a temporary prefix gives the shared libraries,
// the public headers and a CMake package; a consumer project finds it with
// find_package(rtfgo), links rtfgo::client and rtfgo::io, builds and runs: it
// reads the bundled dataset's IMU CSV and RTKLIB .pos and an NMEA log with the
// installed readers, round-trips typed EstimatorOptions through JSON, and shows
// that an HTTP client maps no Cyclone DDS while a dds:// client loads the plugin.
// The installed headers include only standard, Eigen and rtfgo/ headers (no
// Ceres, httplib, JSON or DDS), and librtfgo_client.so needs no DDS library.
// Needs the client built (it is: this binary links it) and cmake on PATH.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "rtfgo/io/imu_csv.h"
#include "rtfgo/io/rtklib_pos.h"

namespace rtfgo {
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

  for (const char* component : {"client", "client_dds", "client_dev"}) {
    ASSERT_EQ(
        run("cmake --install '" + build.string() + "' --component " + component + " --prefix '" + prefix.string() + "'",
            tmp / "install.log"),
        0)
        << slurp(tmp / "install.log");
  }
  const fs::path lib = fs::exists(prefix / "lib64") ? prefix / "lib64" : prefix / "lib";
  ASSERT_TRUE(fs::exists(lib / "rtfgo" / "librtfgo_client_dds.so")) << lib;
  // The HTTP client library itself needs no DDS (nor iceoryx): only the plugin does.
  ASSERT_EQ(run("readelf -d '" + (lib / "librtfgo_client.so").string() + "'", tmp / "needed.log"), 0);
  const std::string needed = slurp(tmp / "needed.log");
  EXPECT_NE(needed.find("libcpp-httplib"), std::string::npos) << needed;
  for (const char* dds : {"libddsc", "iceoryx"}) EXPECT_EQ(needed.find(dds), std::string::npos) << needed;
  ASSERT_EQ(run("readelf -d '" + (lib / "rtfgo" / "librtfgo_client_dds.so").string() + "'", tmp / "needed.log"), 0);
  EXPECT_NE(slurp(tmp / "needed.log").find("libddsc"), std::string::npos);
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
  EXPECT_GE(headers, 12);
  for (const char* h : {"rtfgo/options.h", "rtfgo/io/imu_csv.h", "rtfgo/io/rtklib_pos.h", "rtfgo/io/nmea.h",
                        "rtfgo/io/gnss_file.h", "rtfgo/io/config_json.h", "rtfgo/io/read_report.h"}) {
    EXPECT_TRUE(fs::exists(prefix / "include" / h)) << h;
  }
  EXPECT_TRUE(fs::exists(prefix / "lib" / "cmake" / "rtfgo" / "rtfgoConfig.cmake") ||
              fs::exists(prefix / "lib64" / "cmake" / "rtfgo" / "rtfgoConfig.cmake"));

  // The outside project: tests/install_consumer (also built by .ci/package-check
  // against the extracted Debian packages).
  const char* env = std::getenv("RTFGO_SOURCE_DIR");
  const std::string file = __FILE__;
  const fs::path root = env != nullptr ? env : file.substr(0, file.rfind("/tests/"));
  const fs::path consumer_src = root / "tests" / "install_consumer";
  // Only the prefix: Ceres, httplib, DDS and JSON are not needed to consume it.
  // A sanitized library needs its sanitizer runtime linked into the program too.
  std::string link_flags;
#ifdef RTFGO_TEST_SANITIZERS
  link_flags = " '-DCMAKE_EXE_LINKER_FLAGS=-fsanitize=" RTFGO_TEST_SANITIZERS "'";
#endif
  ASSERT_EQ(run("cmake -S '" + consumer_src.string() + "' -B '" + (consumer / "b").string() +
                    "' -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH='" + prefix.string() + "'" + link_flags,
                tmp / "configure.log"),
            0)
      << slurp(tmp / "configure.log");
  ASSERT_EQ(run("cmake --build '" + (consumer / "b").string() + "'", tmp / "build.log"), 0) << slurp(tmp / "build.log");
  const fs::path data = root / "tests" / "data" / "drive-0708";
  const fs::path nmea = root / "tests" / "fuzz" / "corpus" / "nmea" / "rmc_gga_gst.nmea";
  ASSERT_EQ(run("'" + (consumer / "b" / "consumer").string() + "' '" + data.string() + "' '" + nmea.string() + "'",
                tmp / "run.log"),
            0)
      << slurp(tmp / "run.log");
  const std::string out = slurp(tmp / "run.log");
  EXPECT_NE(out.find("invalid_argument: client: malformed URL 'dds://999'"), std::string::npos) << out;
  EXPECT_NE(out.find("|http 1|"), std::string::npos) << out;
  // The bundled dataset as the in-tree readers see it.
  const Result<std::vector<ImuSample>> imu = io::readImuCsv((data / "imu.csv").string());
  const Result<std::vector<GnssFix>> pos = io::readRtklibPos((data / "gnss.pos").string());
  ASSERT_TRUE(imu.ok() && pos.ok());
  int q1 = 0;
  for (const GnssFix& f : pos.value()) q1 += f.quality == 1;
  ASSERT_GT(q1, 100);
  EXPECT_NE(out.find("|imu " + std::to_string(imu->size()) + " skipped 0|"), std::string::npos) << out;
  EXPECT_NE(out.find("|pos " + std::to_string(pos->size()) + " q1 " + std::to_string(q1) + "|"), std::string::npos)
      << out;
  EXPECT_NE(out.find("|nmea 1 sd_e 2.50 sd_n 1.50 sd_u 3.50|"), std::string::npos) << out;
  EXPECT_NE(out.find("|options lag_s 5.0 cauchy 1 bad 'invalid_argument: "), std::string::npos) << out;
  EXPECT_NE(out.find("|unset covariance refused: invalid_argument: client: gnss[0].cov_enu_m2 not set"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("|dds mapped before 0 after 1|"), std::string::npos) << out;
  // An HTTP-only program needs no DDS at run time either.
  ASSERT_EQ(run("ldd '" + (consumer / "b" / "consumer").string() + "'", tmp / "ldd.log"), 0);
  const std::string ldd = slurp(tmp / "ldd.log");
  EXPECT_NE(ldd.find("librtfgo_client_io.so.0"), std::string::npos) << ldd;
  for (const char* dds : {"libddsc", "iceoryx", "not found"}) EXPECT_EQ(ldd.find(dds), std::string::npos) << ldd;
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
}  // namespace rtfgo

// Layering of the design card, enforced on the sources: the estimator core and
// public headers include no transport, JSON, DDS or io/ header (the installed io
// headers, include/rtfgo/io/, only public ones); the service layer
// (session, manager, worker pool, service API) includes no HTTP or DDS header.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

std::string root() {
  const char* env = std::getenv("RTFGO_SOURCE_DIR");
  const std::string file = __FILE__;
  return env != nullptr ? env : file.substr(0, file.rfind("/tests/"));
}

// Every "#include" line of the file that mentions one of the needles.
std::vector<std::string> offending(const fs::path& p, const std::vector<std::string>& needles) {
  std::vector<std::string> out;
  std::ifstream in(p);
  std::string line;
  while (std::getline(in, line)) {
    if (line.find("#include") == std::string::npos) continue;
    for (const std::string& n : needles) {
      if (line.find(n) != std::string::npos) out.push_back(p.string() + ": " + line);
    }
  }
  return out;
}

TEST(ServerLayering, EstimatorCoreHasNoTransportJsonOrDds) {
  const std::vector<std::string> banned = {"httplib", "nlohmann", "dds/", "dds.h", "server/", "io/"};
  int files = 0;
  for (const char* dir : {"estimator", "include/rtfgo"}) {
    const fs::path d = fs::path(root()) / dir;
    ASSERT_TRUE(fs::exists(d)) << d;
    for (const auto& e : fs::recursive_directory_iterator(d)) {
      const std::string ext = e.path().extension().string();
      if (ext != ".cc" && ext != ".h") continue;
      if (e.path().parent_path().filename() == "io") continue;  // the io layer's public headers: below
      ++files;
      for (const std::string& o : offending(e.path(), banned)) ADD_FAILURE() << o;
    }
  }
  EXPECT_GT(files, 10);
}

// The io layer's installed headers (include/rtfgo/io/, rtfgo::io of the client
// package) build on the public types only: no JSON, transport or DDS header,
// and none of io/'s private ones.
TEST(ServerLayering, PublicIoHeadersIncludeOnlyPublicHeaders) {
  const std::vector<std::string> banned = {"httplib", "nlohmann", "dds", "server/", "\"io/", "estimator/"};
  int files = 0;
  for (const auto& e : fs::directory_iterator(fs::path(root()) / "include" / "rtfgo" / "io")) {
    ++files;
    for (const std::string& o : offending(e.path(), banned)) ADD_FAILURE() << o;
  }
  EXPECT_GE(files, 6);
}

TEST(ServerLayering, ServiceLayerHasNoHttpOrDds) {
  const std::vector<std::string> banned = {"httplib", "dds/", "dds.h", "rtfgo.h\"", "http_server", "dds_adapter",
                                           "json_codec"};
  for (const char* f : {"service.h", "service.cc", "service_ingest.cc", "session.h", "session.cc",
                        "session_manager.h", "session_manager.cc", "worker_pool.h", "worker_pool.cc",
                        "service_types.h", "metrics.h"}) {
    const fs::path p = fs::path(root()) / "server" / f;
    ASSERT_TRUE(fs::exists(p)) << p;
    for (const std::string& o : offending(p, banned)) ADD_FAILURE() << o;
  }
}

}  // namespace

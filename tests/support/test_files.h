// Shared helpers of the tests that read files: per-process temporary files
// (removed when the test binary exits) and the source / shared-data folders.
// Header-only; include as "tests/support/test_files.h".
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <set>
#include <string>

namespace rtfgo::test {

// <TempDir>/rtfgo_<prefix>_<pid>_<name>: unique per process (the test binaries
// of several build trees may run at once); the files are removed when the
// binary exits.
inline std::string tempPath(const std::string& prefix, const std::string& name) {
  struct Cleanup {
    std::set<std::string> paths;
    ~Cleanup() {
      for (const std::string& p : paths) std::remove(p.c_str());
    }
  };
  static Cleanup cleanup;
  const std::string path =
      ::testing::TempDir() + "/rtfgo_" + prefix + "_" + std::to_string(::getpid()) + "_" + name;
  cleanup.paths.insert(path);
  return path;
}

// Writes text (binary, truncating) to tempPath(prefix, name) and returns the path.
inline std::string writeTemp(const std::string& prefix, const std::string& name, const std::string& text) {
  const std::string path = tempPath(prefix, name);
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

// RTFGO_SOURCE_DIR (set by CTest), else the source tree this header sits in (a test
// binary run by hand).
inline std::string sourceDir() {
  if (const char* src = std::getenv("RTFGO_SOURCE_DIR")) return src;
  const std::string here = __FILE__;  // <source>/tests/support/test_files.h
  const std::size_t cut = here.rfind("/tests/support/");
  return cut == std::string::npos ? std::string(".") : here.substr(0, cut);
}

// RTFGO_SHARED_DATA (set by CTest), else <sourceDir()>/../shared/data.
inline std::string sharedDataDir() {
  if (const char* env = std::getenv("RTFGO_SHARED_DATA")) return env;
  return sourceDir() + "/../shared/data";
}

}  // namespace rtfgo::test

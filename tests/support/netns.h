// Private network namespace for DDS tests: a GoogleTest environment that moves
// the test process (before any test, so before any thread) into a namespace
// with only `lo` (tools/common/netns.h, linked as rtfgo::netns), and a macro
// that skips a test, with the reason, where that is not permitted.
#pragma once

#include <gtest/gtest.h>

#include <cstdio>

#include "tools/common/netns.h"

namespace rtfgo::test {

class PrivateNetns : public ::testing::Environment {
 public:
  void SetUp() override {
    isolated = tools::enterPrivateNetworkNamespace();
    std::printf("[ netns    ] %s\n", isolated ? "private network namespace (lo only)"
                                              : "unshare(CLONE_NEWNET) not permitted: host loopback (isolation-only tests skip)");
  }
  static inline bool isolated = false;
};

inline const ::testing::Environment* const kPrivateNetnsEnvironment =
    ::testing::AddGlobalTestEnvironment(new PrivateNetns);

}  // namespace rtfgo::test

#define REQUIRE_NETNS()                   \
  if (!::rtfgo::test::PrivateNetns::isolated) \
  GTEST_SKIP() << "no private network namespace (unshare(CLONE_NEWNET) not permitted)"

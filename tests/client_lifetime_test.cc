// rtfgo::Client destroyed from inside its own subscription callback (issue
// 15, finding 12): the thread running the callback must not touch the client
// after it was freed - it finishes its round (here a second subscription is
// polled after the first one's callback deleted the client) and exits. Without
// ASan in CI the child process frees with glibc's M_PERTURB (freed bytes
// overwritten), so a use after free reads garbage - a crash, a hang, or an
// exception - and the check is that the callback's thread exits cleanly,
// within a bound, and the client called nobody after its destruction.
#include <gtest/gtest.h>

#include <malloc.h>

#include <atomic>
#include <cstdlib>

#include "rtfgo/client.h"
#include "rtfgo/io/config_json.h"
#include "server/test_http_server.h"
#include "server/test_support.h"
#include "tests/support/wait.h"

namespace rtfgo {
namespace {

namespace st = server::testing;

std::atomic<bool> g_thread_exited{false};
std::atomic<int> g_calls_after_delete{0};

// Constructed on the callback's thread; its destructor runs when that thread exits.
struct ThreadExitFlag {
  ~ThreadExitFlag() { g_thread_exited = true; }
};

// Runs in the death test's child: exits 0 only if the callback's thread exited.
void destroyFromOwnCallback() {
  mallopt(M_PERTURB, 0xa5);
  st::LoopbackHttpServer f(st::httpTestConfig(4));
  const sim::SimData d = sim::simulate(st::urbanSim(63, 6.0));
  ClientOptions o;
  o.poll_rate_hz = 100.0;
  auto* c = new Client(f.url(), o);
  if (!c->createSession("life", io::estimatorOptionsToJson(st::matchedOptions(d))).ok()) std::_Exit(2);
  for (const server::IngestBatch& b : st::makeBatches(d, 10)) {
    if (!c->sendMeasurements("life", b.imu, b.gnss).ok()) std::_Exit(3);
  }
  std::atomic<bool> deleted{false}, subscribed{false};
  std::atomic<Client*> client{c};
  auto cb = [&](const std::string&, const Estimate&) {
    if (deleted.load()) {
      ++g_calls_after_delete;
      return;
    }
    // This thread owns the client from here: the test thread stopped using it.
    if (!test::waitFor([&] { return subscribed.load(); }, 10.0)) std::_Exit(6);
    thread_local ThreadExitFlag flag;
    (void)flag;
    deleted = true;
    delete client.exchange(nullptr);
  };
  // Two subscriptions: the poller goes on to the second after the first's
  // callback destroyed the client.
  if (!c->subscribe("life", EstimateKind::kCurrent, cb).ok()) std::_Exit(4);
  if (!c->subscribe("life", EstimateKind::kCurrent, cb).ok()) std::_Exit(5);
  subscribed = true;  // c is not used here any more
  const bool exited = test::waitFor([] { return g_thread_exited.load(); }, 10.0);
  std::_Exit(exited && deleted.load() && g_calls_after_delete.load() == 0 ? 0 : 1);
}

TEST(ClientLifetime, DestroyedFromItsOwnCallbackItsThreadExitsCleanly) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(destroyFromOwnCallback(), ::testing::ExitedWithCode(0), "");
}

// The same from outside, while callbacks run: the destructor waits for them.
TEST(ClientLifetime, DestroyedFromAnotherThreadWhileCallbacksRun) {
  st::LoopbackHttpServer f(st::httpTestConfig(4));
  const sim::SimData d = sim::simulate(st::urbanSim(64, 6.0));
  ClientOptions o;
  o.poll_rate_hz = 200.0;
  std::atomic<int> calls{0};
  std::atomic<bool> destroyed{false};
  std::atomic<int> after{0};
  {
    Client c(f.url(), o);
    ASSERT_TRUE(c.createSession("out", io::estimatorOptionsToJson(st::matchedOptions(d))).ok());
    for (const server::IngestBatch& b : st::makeBatches(d, 10)) ASSERT_TRUE(c.sendMeasurements("out", b.imu, b.gnss).ok());
    ASSERT_TRUE(c.subscribe("out", EstimateKind::kCurrent, [&](const std::string&, const Estimate&) {
                   if (destroyed.load()) ++after;
                   ++calls;
                 }).ok());
    ASSERT_TRUE(test::waitFor([&] { return calls.load() > 0; }, 10.0));
  }
  destroyed = true;
  EXPECT_EQ(after.load(), 0);
}

}  // namespace
}  // namespace rtfgo

// A task that throws (issue 15, finding 12) neither terminates the process nor
// wedges its session: the worker pool catches it (counted), the session's
// next task runs, runInline leaves the session idle, stop() returns. And a
// delete the worker queue cannot take leaves its session in place (503), to be
// deleted - flushed and finished - later.
#include <gtest/gtest.h>

#include <chrono>
#include <future>
#include <stdexcept>

#include "server/service.h"
#include "server/test_support.h"
#include "server/worker_pool.h"

namespace rtfgo::server {
namespace {

int keyA, keyB;

TEST(ServerTaskGuard, ThrowingTaskDoesNotKillTheWorkerNorWedgeItsSession) {
  WorkerPool pool(1, 16);
  std::promise<void> after;
  ASSERT_TRUE(pool.submit(0, &keyA, [] { throw std::runtime_error("bug"); }));
  ASSERT_TRUE(pool.submit(0, &keyA, [] { throw 42; }));  // not even a std::exception
  ASSERT_TRUE(pool.submit(0, &keyA, [&] { after.set_value(); }));
  after.get_future().get();  // the same session's next task ran on the same worker
  EXPECT_EQ(pool.tasksFailed(), 2u);
  // Inline: the exception stays inside, the session is idle again afterwards.
  EXPECT_TRUE(pool.runInline(0, &keyB, [] { throw std::runtime_error("inline bug"); }));
  EXPECT_EQ(pool.tasksFailed(), 3u);
  bool ran = false;
  EXPECT_TRUE(pool.runInline(0, &keyB, [&] { ran = true; }));  // not "busy" for ever
  EXPECT_TRUE(ran);
  std::promise<void> queued;
  ASSERT_TRUE(pool.submit(0, &keyB, [&] { queued.set_value(); }));
  queued.get_future().get();
  pool.stop();  // returns: nothing wedged
}

// Holds the service's only worker inside an ingest callback until released.
struct Gate {
  std::promise<void> entered, release;
  std::shared_future<void> released{release.get_future().share()};
};

TEST(ServerTaskGuard, DeleteRefusedByAFullQueueLeavesTheSessionInPlace) {
  const sim::SimData d = sim::simulate(testing::urbanSim(3, 2.0));
  const std::vector<IngestBatch> b = testing::makeBatches(d, 10);
  ServerConfig c;
  c.workers = 1;
  c.late_tolerance_s = 0.0;
  c.max_queued_tasks = 1;
  Service svc(c, nullptr);
  SessionSpec spec;
  spec.vehicle_id = "v";
  ASSERT_TRUE(svc.createSession(spec).ok());
  Gate gate;
  std::promise<void> first_done;
  svc.ingestAsync("v", b[0], [&](const Outcome<IngestAck>&) {
    gate.entered.set_value();
    gate.released.wait();
    first_done.set_value();
  });
  gate.entered.get_future().wait();  // the only worker is busy
  std::promise<bool> second;
  svc.ingestAsync("v", b[1], [&](const Outcome<IngestAck>& a) { second.set_value(a.ok()); });  // fills the queue
  // The delete cannot be queued: 503 at once, and the session stays.
  auto del = std::async(std::launch::async, [&] { return svc.deleteSession("v"); });
  const bool answered = del.wait_for(std::chrono::seconds(10)) == std::future_status::ready;
  EXPECT_TRUE(answered) << "delete waited behind a full queue";
  gate.release.set_value();
  first_done.get_future().wait();
  EXPECT_TRUE(second.get_future().get());
  Outcome<SessionInfo> r = del.get();
  if (answered) {
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(httpStatus(r.error().kind), 503);
  }
  Outcome<SessionInfo> still = svc.getSession("v");
  ASSERT_TRUE(still.ok()) << "the session was dropped by a refused delete";
  EXPECT_FALSE(still->finished);
  EXPECT_EQ(still->imu_accepted, 20u);
  // Deleting now works: flushed and finished, then gone.
  Outcome<SessionInfo> gone = svc.deleteSession("v");
  ASSERT_TRUE(gone.ok());
  EXPECT_TRUE(gone->finished);
  EXPECT_FALSE(svc.getSession("v").ok());
  EXPECT_FALSE(svc.deleteSession("v").ok());
}

}  // namespace
}  // namespace rtfgo::server

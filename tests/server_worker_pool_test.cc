// WorkerPool scheduling (server/worker_pool.h): per-session FIFO order, cheap
// tasks of other sessions ahead of queued expensive ones, sessions taking
// turns, the per-shard bound (-> 503), draining on stop, and runInline (a
// request thread running a cheap task of an idle session itself). The single worker
// is held inside a first task so the queue is built deterministically.
#include <gtest/gtest.h>

#include <future>
#include <mutex>
#include <string>
#include <vector>

#include "server/worker_pool.h"

namespace rtfgo::server {
namespace {

// Holds the pool's only worker until released.
struct Hold {
  std::promise<void> entered, release;
  std::shared_future<void> released{release.get_future().share()};
  void submitTo(WorkerPool* pool) {
    // The worker waits on its own copy of `released`: it may wake after the
    // Hold (a test's local) is gone.
    ASSERT_TRUE(pool->submit(0, this, [this, released = released] {
      entered.set_value();
      released.wait();
    }));
    entered.get_future().wait();
  }
};

struct Trace {
  std::mutex mu;
  std::vector<std::string> order;
  WorkerPool::Task add(const std::string& name) {
    return [this, name] {
      std::lock_guard<std::mutex> l(mu);
      order.push_back(name);
    };
  }
};

int keyA, keyB, keyC;  // distinct session identities

TEST(ServerWorkerPool, CheapTasksOfOtherSessionsGoBeforeQueuedSolves) {
  WorkerPool pool(1, 100);
  Hold hold;
  hold.submitTo(&pool);
  Trace t;
  ASSERT_TRUE(pool.submit(0, &keyA, t.add("A1-solve"), TaskCost::kExpensive));
  ASSERT_TRUE(pool.submit(0, &keyA, t.add("A2-cheap"), TaskCost::kCheap));  // behind its own solve
  ASSERT_TRUE(pool.submit(0, &keyB, t.add("B1-solve"), TaskCost::kExpensive));
  ASSERT_TRUE(pool.submit(0, &keyC, t.add("C1-cheap"), TaskCost::kCheap));
  ASSERT_TRUE(pool.submit(0, &keyC, t.add("C2-cheap"), TaskCost::kCheap));
  EXPECT_EQ(pool.queued(0), 5u);
  hold.release.set_value();
  pool.stop();  // drains
  // C's cheap tasks first (submitted last); A2 waits for its own A1, then,
  // being cheap, goes before B's queued solve.
  const std::vector<std::string> want = {"C1-cheap", "C2-cheap", "A1-solve", "A2-cheap", "B1-solve"};
  EXPECT_EQ(t.order, want);
}

TEST(ServerWorkerPool, SessionsTakeTurnsAndKeepTheirOrder) {
  WorkerPool pool(1, 100);
  Hold hold;
  hold.submitTo(&pool);
  Trace t;
  for (int i = 1; i <= 3; ++i) ASSERT_TRUE(pool.submit(0, &keyA, t.add("A" + std::to_string(i))));
  for (int i = 1; i <= 2; ++i) ASSERT_TRUE(pool.submit(0, &keyB, t.add("B" + std::to_string(i))));
  hold.release.set_value();
  pool.stop();
  const std::vector<std::string> want = {"A1", "B1", "A2", "B2", "A3"};
  EXPECT_EQ(t.order, want);
}

TEST(ServerWorkerPool, FullShardRefusesUnlessForcedAndStopRunsEverything) {
  WorkerPool pool(1, 2);
  Hold hold;
  hold.submitTo(&pool);  // running, not queued
  Trace t;
  EXPECT_TRUE(pool.submit(0, &keyA, t.add("a")));
  EXPECT_TRUE(pool.submit(0, &keyB, t.add("b"), TaskCost::kExpensive));
  EXPECT_FALSE(pool.submit(0, &keyC, t.add("refused")));                 // 2 queued: full
  EXPECT_TRUE(pool.submit(0, &keyC, t.add("forced"), TaskCost::kCheap, /*force=*/true));
  EXPECT_EQ(pool.queuedTotal(), 3u);
  hold.release.set_value();
  pool.stop();
  EXPECT_EQ(t.order.size(), 3u);
  EXPECT_EQ(pool.queuedTotal(), 0u);
  EXPECT_FALSE(pool.submit(0, &keyA, t.add("after stop")));
}

TEST(ServerWorkerPool, RunInlineOnlyForAnIdleSessionAndKeepsItsOrder) {
  WorkerPool pool(1, 100);
  Hold hold;
  hold.submitTo(&pool);
  Trace t;
  // The worker is busy with another session: an idle session runs here, now.
  EXPECT_TRUE(pool.runInline(0, &keyA, t.add("A-inline")));
  ASSERT_EQ(t.order.size(), 1u);
  // A session with a queued task does not: order would break.
  ASSERT_TRUE(pool.submit(0, &keyB, t.add("B1")));
  EXPECT_FALSE(pool.runInline(0, &keyB, t.add("B2-inline")));
  // Nor does the held session itself (running).
  EXPECT_FALSE(pool.runInline(0, &hold, t.add("hold-inline")));
  // A task submitted while its session runs inline waits for it, then runs on the worker.
  std::promise<void> inner_done;
  EXPECT_TRUE(pool.runInline(0, &keyC, [&] {
    EXPECT_TRUE(pool.submit(0, &keyC, [&, add = t.add("C2")] {
      add();
      inner_done.set_value();
    }));
    t.add("C1-inline")();
  }));
  hold.release.set_value();
  EXPECT_EQ(inner_done.get_future().wait_for(std::chrono::seconds(10)), std::future_status::ready);
  pool.stop();
  const std::vector<std::string> want = {"A-inline", "C1-inline", "B1", "C2"};
  EXPECT_EQ(t.order, want);
  EXPECT_FALSE(pool.runInline(0, &keyA, t.add("after stop")));
}

TEST(ServerWorkerPool, ShardsRunInParallel) {
  WorkerPool pool(2, 10);
  Hold hold;  // blocks shard 0 only
  hold.submitTo(&pool);
  std::promise<void> ran;
  ASSERT_TRUE(pool.submit(1, &keyB, [&ran] { ran.set_value(); }));
  EXPECT_EQ(ran.get_future().wait_for(std::chrono::seconds(10)), std::future_status::ready);
  hold.release.set_value();
}

}  // namespace
}  // namespace rtfgo::server

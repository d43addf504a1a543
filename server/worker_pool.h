// Sharded worker pool: N threads, each draining its own bounded set of
// per-session FIFOs. A session (key) is pinned to one shard for its life, so
// its tasks run one at a time and in submission order (no locks inside a
// session), and a busy vehicle only delays vehicles on the same shard.
//
// Scheduling inside a shard: sessions take turns (round-robin: after one task
// a session goes to the back of the line), and a session whose next task is
// cheap (an IMU batch answered with the propagated estimate, a read) goes
// before sessions whose next task is expensive (a smoother update at a GNSS
// epoch). So a cheap request waits for at most the task running now, not for
// every other vehicle's solve queued before it. Per-session order is never
// changed: a cheap task behind its own session's expensive one waits for it.
// Submitting to a full shard (max_queued tasks not yet started) fails (-> 503).
// A task that throws is counted (tasksFailed()) and dropped; the worker and
// the task's session carry on.
//
// runInline() lets a caller that would only wait for the result (an HTTP
// request thread) run a cheap task itself when its session has nothing queued
// or running: no hand-over to the worker and back (two context switches and a
// future), same exclusivity and order (the session is marked running under
// the shard's mutex, which also orders its memory with the worker's).
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <cstddef>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <unordered_map>
#include <vector>

namespace rtfgo::server {

enum class TaskCost { kCheap = 0, kExpensive = 1 };

class WorkerPool {
 public:
  using Task = std::function<void()>;
  // workers >= 1; max_queued tasks per shard.
  WorkerPool(int workers, std::size_t max_queued);
  ~WorkerPool();  // drains every queue, then joins
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  // Queues task behind key's earlier tasks (key: the session's identity, e.g.
  // its Slot address). false if the shard is full (unless force) or the pool
  // is stopping (the task is not run).
  bool submit(int shard, const void* key, Task task, TaskCost cost = TaskCost::kCheap, bool force = false);
  // Runs task now on the calling thread if key has no task queued or running
  // (and the pool is not stopping); false otherwise (nothing run).
  bool runInline(int shard, const void* key, const Task& task);
  // Shard with the fewest sessions assigned so far (call once per new session).
  int assignShard();
  void releaseShard(int shard);
  int size() const { return static_cast<int>(shards_.size()); }
  std::size_t queued(int shard) const;  // tasks not yet started
  std::size_t queuedTotal() const;
  std::uint64_t tasksFailed() const { return tasks_failed_.load(); }  // tasks that threw
  // Stops accepting, runs what is queued, joins. Idempotent.
  void stop();

 private:
  struct Entry {
    Task task;
    TaskCost cost;
  };
  struct KeyQueue {
    std::deque<Entry> tasks;
    bool running = false;  // its head was taken and is running now
  };
  struct Shard {
    mutable std::mutex mu;
    std::condition_variable cv;
    std::unordered_map<const void*, KeyQueue> keys;
    std::deque<const void*> ready[2];  // keys whose head task is cheap / expensive, in turn order
    std::size_t queued = 0;            // tasks not yet started
    std::size_t inline_running = 0;    // runInline() tasks running now (stop waits for them)
    bool stopping = false;
    std::thread thread;
    std::size_t sessions = 0;  // guarded by assign_mu_
  };
  void run(Shard* shard);
  void runGuarded(const Task& task);

  std::vector<std::unique_ptr<Shard>> shards_;
  std::size_t max_queued_;
  std::mutex assign_mu_;
  bool stopped_ = false;  // guarded by assign_mu_
  std::atomic<std::uint64_t> tasks_failed_{0};
};

}  // namespace rtfgo::server

#include "server/worker_pool.h"

#include <cassert>

namespace rtfgo::server {

// Runs a task; an exception escaping it is counted and dropped. Escaping a
// worker thread it would terminate the process; escaping runInline it would
// leave the session marked running (wedged, and stop() waiting for it).
// Tasks that answer a caller catch their own errors first (service.cc).
void WorkerPool::runGuarded(const Task& task) {
  try {
    task();
  } catch (...) {
    tasks_failed_.fetch_add(1);
  }
}

WorkerPool::WorkerPool(int workers, std::size_t max_queued) : max_queued_(max_queued) {
  assert(workers >= 1 && max_queued >= 1);
  for (int i = 0; i < workers; ++i) shards_.push_back(std::make_unique<Shard>());
  for (auto& s : shards_) s->thread = std::thread([this, p = s.get()] { run(p); });
}

WorkerPool::~WorkerPool() { stop(); }

bool WorkerPool::submit(int shard, const void* key, Task task, TaskCost cost, bool force) {
  assert(shard >= 0 && shard < size());
  Shard& s = *shards_[static_cast<std::size_t>(shard)];
  {
    std::lock_guard<std::mutex> lock(s.mu);
    if (s.stopping || (!force && s.queued >= max_queued_)) return false;
    KeyQueue& q = s.keys[key];
    q.tasks.push_back({std::move(task), cost});
    ++s.queued;
    // A key is in a ready line iff it has tasks and none of them is running.
    if (q.tasks.size() == 1 && !q.running) s.ready[static_cast<int>(cost)].push_back(key);
  }
  s.cv.notify_one();
  return true;
}

bool WorkerPool::runInline(int shard, const void* key, const Task& task) {
  assert(shard >= 0 && shard < size());
  Shard& s = *shards_[static_cast<std::size_t>(shard)];
  {
    std::lock_guard<std::mutex> lock(s.mu);
    if (s.stopping || s.keys.count(key) != 0) return false;
    s.keys[key].running = true;
    ++s.inline_running;
  }
  runGuarded(task);
  {
    std::lock_guard<std::mutex> lock(s.mu);
    auto it = s.keys.find(key);
    assert(it != s.keys.end() && it->second.running);
    it->second.running = false;
    --s.inline_running;
    if (it->second.tasks.empty()) {
      s.keys.erase(it);
    } else {  // submitted meanwhile: now the worker's
      s.ready[static_cast<int>(it->second.tasks.front().cost)].push_back(key);
    }
  }
  s.cv.notify_all();  // the worker may be waiting for work, or for us before stopping
  return true;
}

int WorkerPool::assignShard() {
  std::lock_guard<std::mutex> lock(assign_mu_);
  std::size_t best = 0;
  for (std::size_t i = 1; i < shards_.size(); ++i) {
    if (shards_[i]->sessions < shards_[best]->sessions) best = i;
  }
  ++shards_[best]->sessions;
  return static_cast<int>(best);
}

void WorkerPool::releaseShard(int shard) {
  std::lock_guard<std::mutex> lock(assign_mu_);
  Shard& s = *shards_[static_cast<std::size_t>(shard)];
  if (s.sessions > 0) --s.sessions;
}

std::size_t WorkerPool::queued(int shard) const {
  const Shard& s = *shards_[static_cast<std::size_t>(shard)];
  std::lock_guard<std::mutex> lock(s.mu);
  return s.queued;
}

std::size_t WorkerPool::queuedTotal() const {
  std::size_t n = 0;
  for (int i = 0; i < size(); ++i) n += queued(i);
  return n;
}

void WorkerPool::run(Shard* s) {
  for (;;) {
    Task task;
    const void* key = nullptr;
    {
      std::unique_lock<std::mutex> lock(s->mu);
      // Stopping: drain, and wait for inline tasks (their session may queue more).
      s->cv.wait(lock, [s] {
        return !s->ready[0].empty() || !s->ready[1].empty() || (s->stopping && s->inline_running == 0);
      });
      std::deque<const void*>* line = !s->ready[0].empty() ? &s->ready[0] : !s->ready[1].empty() ? &s->ready[1] : nullptr;
      if (line == nullptr) return;  // stopping and drained
      key = line->front();
      line->pop_front();
      KeyQueue& q = s->keys[key];
      assert(!q.tasks.empty() && !q.running);
      task = std::move(q.tasks.front().task);
      q.tasks.pop_front();
      q.running = true;
      --s->queued;
    }
    runGuarded(task);
    {
      std::lock_guard<std::mutex> lock(s->mu);
      auto it = s->keys.find(key);
      assert(it != s->keys.end());
      it->second.running = false;
      if (it->second.tasks.empty()) {
        s->keys.erase(it);
      } else {
        // Back of its line: sessions take turns.
        s->ready[static_cast<int>(it->second.tasks.front().cost)].push_back(key);
      }
    }
  }
}

void WorkerPool::stop() {
  {
    std::lock_guard<std::mutex> lock(assign_mu_);
    if (stopped_) return;
    stopped_ = true;
  }
  for (auto& s : shards_) {
    std::lock_guard<std::mutex> lock(s->mu);
    s->stopping = true;
  }
  for (auto& s : shards_) s->cv.notify_all();
  for (auto& s : shards_) {
    if (s->thread.joinable()) s->thread.join();
  }
}

}  // namespace rtfgo::server

// TrajectoryBudget: the server-wide cap on stored estimates (realtime + smoothed
// trajectories of all sessions), so that max_sessions x max_trajectory_points can
// never outgrow the machine. Each session counts what it stores here; while the
// total is above the cap, a session that stores a point drops its own oldest ones
// down to its fair share (cap / sessions alive), so a busy vehicle cannot starve
// the others and the total stays within cap + one point per session.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>

namespace rtfgo::server {

class TrajectoryBudget {
 public:
  explicit TrajectoryBudget(std::size_t max_total_points) : cap_(max_total_points) {}

  void sessionOpened() { sessions_.fetch_add(1, std::memory_order_relaxed); }
  void sessionClosed() { sessions_.fetch_sub(1, std::memory_order_relaxed); }
  void added(std::size_t n) { total_.fetch_add(n, std::memory_order_relaxed); }
  void removed(std::size_t n) { total_.fetch_sub(n, std::memory_order_relaxed); }

  bool over() const { return total_.load(std::memory_order_relaxed) > cap_; }
  // Points one session may keep (over both kinds) while the budget is exceeded.
  std::size_t fairShare() const {
    const std::size_t n = sessions_.load(std::memory_order_relaxed);
    const std::size_t share = cap_ / (n > 0 ? n : 1);
    return share > 2 ? share : 2;
  }
  std::size_t total() const { return total_.load(std::memory_order_relaxed); }
  std::size_t cap() const { return cap_; }

 private:
  const std::size_t cap_;
  std::atomic<std::size_t> total_{0};
  std::atomic<std::size_t> sessions_{0};
};

}  // namespace rtfgo::server

// SessionManager: the registry of sessions keyed by vehicle_id (no globals;
// one instance per server). It only guards the map; a session's contents are
// touched solely on its worker shard (see worker_pool.h), reached through Slot.
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "server/session.h"

namespace rtfgo::server {

struct Slot {
  std::unique_ptr<Session> session;     // only dereferenced on `shard`'s worker
  int shard = 0;
  std::atomic<std::size_t> queued_samples{0};   // submitted, not yet processed
  std::atomic<std::int64_t> last_activity_mono_ns{0};
  std::atomic<bool> closed{false};      // removed from the manager; tasks answer 404
  std::atomic<std::size_t> held_fixes{0};  // fixes in its reorder window after its last batch
  double idle_timeout_s = 300.0;
  std::int64_t store_key = 0;           // the session store's id (0 = not stored)
};

class SessionManager {
 public:
  explicit SessionManager(std::size_t max_sessions) : max_sessions_(max_sessions) {}

  // Inserts a new session; kConflict if the id exists, kUnavailable at max_sessions.
  Outcome<std::shared_ptr<Slot>> insert(const std::string& vehicle_id, std::shared_ptr<Slot> slot);
  std::shared_ptr<Slot> find(const std::string& vehicle_id) const;
  // Removes and returns the slot (nullptr if unknown); marks it closed.
  std::shared_ptr<Slot> remove(const std::string& vehicle_id);
  // Removes vehicle_id only if it is still `slot` (marks it closed); false if
  // another removal came first.
  bool removeIf(const std::string& vehicle_id, const std::shared_ptr<Slot>& slot);
  std::vector<std::string> ids() const;
  // Sessions whose last activity is older than their idle timeout.
  std::vector<std::string> idle(std::int64_t now_mono_ns) const;
  std::size_t size() const;
  std::size_t queuedSamples() const;

 private:
  std::size_t max_sessions_;
  mutable std::mutex mu_;
  std::map<std::string, std::shared_ptr<Slot>> slots_;
};

}  // namespace rtfgo::server

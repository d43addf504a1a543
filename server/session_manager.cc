#include "server/session_manager.h"

namespace rtfgo::server {

Outcome<std::shared_ptr<Slot>> SessionManager::insert(const std::string& vehicle_id, std::shared_ptr<Slot> slot) {
  std::lock_guard<std::mutex> lock(mu_);
  if (slots_.count(vehicle_id) != 0) {
    return makeError(ErrorKind::kConflict, "session '" + vehicle_id + "' exists", "vehicle_id");
  }
  if (slots_.size() >= max_sessions_) {
    return makeError(ErrorKind::kUnavailable, "session limit reached (max_sessions " +
                                                  std::to_string(max_sessions_) + ")");
  }
  slots_.emplace(vehicle_id, slot);
  return slot;
}

std::shared_ptr<Slot> SessionManager::find(const std::string& vehicle_id) const {
  std::lock_guard<std::mutex> lock(mu_);
  const auto it = slots_.find(vehicle_id);
  return it == slots_.end() ? nullptr : it->second;
}

std::shared_ptr<Slot> SessionManager::remove(const std::string& vehicle_id) {
  std::lock_guard<std::mutex> lock(mu_);
  const auto it = slots_.find(vehicle_id);
  if (it == slots_.end()) return nullptr;
  std::shared_ptr<Slot> slot = it->second;
  slot->closed = true;
  slots_.erase(it);
  return slot;
}

bool SessionManager::removeIf(const std::string& vehicle_id, const std::shared_ptr<Slot>& slot) {
  std::lock_guard<std::mutex> lock(mu_);
  const auto it = slots_.find(vehicle_id);
  if (it == slots_.end() || it->second != slot) return false;
  slot->closed = true;
  slots_.erase(it);
  return true;
}

std::vector<std::string> SessionManager::ids() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<std::string> out;
  out.reserve(slots_.size());
  for (const auto& kv : slots_) out.push_back(kv.first);
  return out;
}

std::vector<std::string> SessionManager::idle(std::int64_t now_mono_ns) const {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<std::string> out;
  for (const auto& [id, slot] : slots_) {
    const double idle_s = static_cast<double>(now_mono_ns - slot->last_activity_mono_ns.load()) * 1e-9;
    if (idle_s > slot->idle_timeout_s) out.push_back(id);
  }
  return out;
}

std::size_t SessionManager::size() const {
  std::lock_guard<std::mutex> lock(mu_);
  return slots_.size();
}

std::size_t SessionManager::queuedSamples() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::size_t n = 0;
  for (const auto& kv : slots_) n += kv.second->queued_samples.load();
  return n;
}

}  // namespace rtfgo::server

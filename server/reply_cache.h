// The DDS adapter's reply cache: the last reply per client id, so a retried
// request (same client id and request id) is answered again without running it
// twice. Bounded at `capacity` clients, least recently used evicted first (a
// client retrying keeps its entry; the 4097th client used to wipe the whole
// cache, so every in-flight retry ran its request again: issue 15 finding 12).
#pragma once

#include <cstddef>
#include <list>
#include <string>
#include <unordered_map>
#include <utility>

namespace rtfgo::server {

template <class V>
class ReplyCache {
 public:
  explicit ReplyCache(std::size_t capacity) : capacity_(capacity < 1 ? 1 : capacity) {}

  // The entry of `key` (now the most recently used), or nullptr.
  V* find(const std::string& key) {
    const auto it = index_.find(key);
    if (it == index_.end()) return nullptr;
    order_.splice(order_.begin(), order_, it->second);
    return &it->second->second;
  }
  // A fresh (value-initialized) entry for `key`, replacing its old one; evicts
  // beyond the capacity.
  V& insert(const std::string& key) {
    auto it = index_.find(key);
    if (it != index_.end()) {
      order_.splice(order_.begin(), order_, it->second);
    } else {
      if (index_.size() >= capacity_) {
        index_.erase(order_.back().first);
        order_.pop_back();
      }
      order_.emplace_front(key, V{});
      it = index_.emplace(key, order_.begin()).first;
    }
    it->second->second = V{};
    return it->second->second;
  }
  bool contains(const std::string& key) const { return index_.count(key) != 0; }
  std::size_t size() const { return index_.size(); }

 private:
  using Entry = std::pair<std::string, V>;
  std::size_t capacity_;
  std::list<Entry> order_;  // most recently used first
  std::unordered_map<std::string, typename std::list<Entry>::iterator> index_;
};

}  // namespace rtfgo::server

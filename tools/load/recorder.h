// What rtfgo-load measured while sending: per batch (vehicle, seq) its
// schedule and fate, latencies, errors by kind. Shared by the sending and
// receiving threads of a driver (http_load.cc, dds_load.cc).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "tools/load/load.h"

namespace rtfgo::load {

inline std::int64_t monoNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

struct BatchRecord {
  enum State : int { kUnsent = 0, kSent = 1, kAcked = 2, kRefused = 3 };
  std::atomic<std::int64_t> due_ns{0};   // scheduled send, steady clock
  std::atomic<std::int64_t> send_ns{0};  // actual send, steady clock
  std::atomic<int> state{kUnsent};
  std::atomic<bool> estimated{false};    // a current estimate for it arrived
};

class Recorder {
 public:
  Recorder(std::size_t vehicles, std::size_t records_per_vehicle)
      : per_(records_per_vehicle), records_(new BatchRecord[vehicles * records_per_vehicle]) {}
  BatchRecord* at(std::size_t vehicle, std::size_t index) {
    return index < per_ ? &records_[vehicle * per_ + index] : nullptr;
  }

  void sent(BatchRecord* r, std::int64_t due_ns, std::int64_t send_ns, std::size_t samples) {
    r->due_ns.store(due_ns, std::memory_order_relaxed);
    r->send_ns.store(send_ns, std::memory_order_relaxed);
    r->state.store(BatchRecord::kSent, std::memory_order_release);
    batches_sent.fetch_add(1);
    samples_sent.fetch_add(samples);
    std::lock_guard<std::mutex> l(mu_);
    send_lag_.push_back(1e-9 * static_cast<double>(send_ns - due_ns));
    if (send_ns - due_ns > 10000000) ++sends_late;
  }
  // An acknowledgement (200) at now_ns.
  void acked(BatchRecord* r, std::int64_t now_ns, std::size_t accepted, std::size_t rejected, bool duplicate) {
    int expect = BatchRecord::kSent;
    if (!r->state.compare_exchange_strong(expect, BatchRecord::kAcked)) return;  // twice: ignore
    batches_acked.fetch_add(1);
    samples_accepted.fetch_add(accepted);
    samples_rejected.fetch_add(rejected);
    if (duplicate) duplicates.fetch_add(1);
    std::lock_guard<std::mutex> l(mu_);
    ingest_.push_back(1e-9 * static_cast<double>(now_ns - r->send_ns.load(std::memory_order_relaxed)));
  }
  // The current estimate produced by this batch arrived at now_ns; queue_s /
  // process_s: the server's own figures carried by the estimate (< 0 unknown).
  // with_fix: the batch carried a GNSS fix (its estimate waited for a smoother update).
  void estimated(BatchRecord* r, std::int64_t now_ns, double queue_s = -1.0, double process_s = -1.0,
                 bool with_fix = false) {
    if (r->estimated.exchange(true)) return;
    estimates.fetch_add(1);
    const std::int64_t due = r->due_ns.load(std::memory_order_relaxed);
    std::lock_guard<std::mutex> l(mu_);
    estimate_.push_back(1e-9 * static_cast<double>(now_ns - due));
    parts_.push_back(
        {1e-9 * static_cast<double>(r->send_ns.load(std::memory_order_relaxed) - due), queue_s, process_s, with_fix});
  }
  // A refusal or failure of a sent batch (r may be nullptr for errors not tied to one).
  void error(BatchRecord* r, const std::string& kind, const std::string& message) {
    if (r != nullptr) {
      int expect = BatchRecord::kSent;
      if (!r->state.compare_exchange_strong(expect, BatchRecord::kRefused)) return;
      batches_refused.fetch_add(1);
    }
    std::lock_guard<std::mutex> l(mu_);
    ++errors_by_kind_[kind];
    if (first_error_.empty()) first_error_ = kind + ": " + message;
  }

  void fill(LoadResult* out) const {
    std::lock_guard<std::mutex> l(mu_);
    out->batches_sent = batches_sent.load();
    out->batches_acked = batches_acked.load();
    out->batches_refused = batches_refused.load();
    out->lost = out->batches_sent - out->batches_acked - out->batches_refused;
    out->samples_sent = samples_sent.load();
    out->samples_accepted = samples_accepted.load();
    out->samples_rejected = samples_rejected.load();
    out->duplicates = duplicates.load();
    out->estimates = estimates.load();
    out->errors_by_kind = errors_by_kind_;
    out->errors = 0;
    for (const auto& [k, n] : errors_by_kind_) out->errors += n;
    out->first_error = first_error_;
    out->ingest = percentiles(ingest_);
    out->estimate = percentiles(estimate_);
    out->send_lag = percentiles(send_lag_);
    out->sends_late = sends_late;
    out->estimate_tail = tailBreakdown(estimate_, parts_);
  }
  bool allAnswered() const { return batches_acked.load() + batches_refused.load() >= batches_sent.load(); }

  std::atomic<std::uint64_t> batches_sent{0}, batches_acked{0}, batches_refused{0};
  std::atomic<std::uint64_t> samples_sent{0}, samples_accepted{0}, samples_rejected{0}, duplicates{0}, estimates{0};

 private:
  std::size_t per_;
  std::unique_ptr<BatchRecord[]> records_;
  mutable std::mutex mu_;
  std::vector<double> ingest_, estimate_, send_lag_;  // s
  std::vector<LatencyParts> parts_;                   // beside estimate_
  std::uint64_t sends_late = 0;
  std::map<std::string, std::uint64_t> errors_by_kind_;
  std::string first_error_;
};

}  // namespace rtfgo::load

#include "rtfgo/buffered_sender.h"

#include <algorithm>
#include <chrono>

namespace rtfgo {
namespace {
std::int64_t monoNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}
}  // namespace

BufferedSender::BufferedSender(Client& client, std::string vehicle_id, BufferedSenderOptions options)
    : client_(client), vehicle_id_(std::move(vehicle_id)), options_(options) {
  options_.max_batch_samples = std::max<std::size_t>(1, options_.max_batch_samples);
  if (options_.flush_rate_hz > 0.0) timer_ = std::thread([this] { timerLoop(); });
}

BufferedSender::~BufferedSender() {
  {
    std::lock_guard<std::mutex> l(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  if (timer_.joinable()) timer_.join();
  (void)send(false, Why::kExplicit);
}

Status BufferedSender::addImu(const ImuSample& sample) { return add(&sample, nullptr); }
Status BufferedSender::addGnss(const GnssFix& fix) { return add(nullptr, &fix); }

Status BufferedSender::add(const ImuSample* imu, const GnssFix* gnss) {
  bool full = false;
  {
    std::lock_guard<std::mutex> l(mu_);
    if (!pending_error_.ok()) {
      Status e = pending_error_;
      pending_error_ = Status::Ok();
      return e;
    }
    if (imu_.empty() && gnss_.empty()) {
      first_mono_ns_ = monoNs();
      cv_.notify_all();  // the timer starts counting for this batch
    }
    if (imu != nullptr) imu_.push_back(*imu);
    if (gnss != nullptr) gnss_.push_back(*gnss);
    full = imu_.size() + gnss_.size() >= options_.max_batch_samples;
  }
  if (!full) return Status::Ok();
  Result<IngestReply> r = send(false, Why::kSize);
  return r.ok() ? Status::Ok() : r.status();
}

Status BufferedSender::flush() {
  {
    std::lock_guard<std::mutex> l(mu_);
    if (!pending_error_.ok()) {
      Status e = pending_error_;
      pending_error_ = Status::Ok();
      return e;
    }
  }
  Result<IngestReply> r = send(false, Why::kExplicit);
  return r.ok() ? Status::Ok() : r.status();
}

Result<IngestReply> BufferedSender::finish() {
  {
    std::lock_guard<std::mutex> l(mu_);
    if (!pending_error_.ok()) {
      Status e = pending_error_;
      pending_error_ = Status::Ok();
      return e;
    }
  }
  return send(true, Why::kExplicit);
}

// Takes the whole buffer and sends it as one batch (an empty buffer sends
// nothing unless end_of_stream). send_mu_ keeps batches in order: the buffer is
// taken under it, so a later batch can never overtake an earlier one.
Result<IngestReply> BufferedSender::send(bool end_of_stream, Why why) {
  std::lock_guard<std::mutex> sl(send_mu_);
  std::vector<ImuSample> imu;
  std::vector<GnssFix> gnss;
  {
    std::lock_guard<std::mutex> l(mu_);
    imu.swap(imu_);
    gnss.swap(gnss_);
  }
  const std::size_t n = imu.size() + gnss.size();
  if (n == 0 && !end_of_stream) return IngestReply{};
  Result<IngestReply> r = client_.sendMeasurements(vehicle_id_, imu, gnss, end_of_stream);
  std::lock_guard<std::mutex> l(mu_);
  if (r.ok()) {
    ++stats_.batches_sent;
    stats_.samples_sent += n;
    if (r->duplicate) ++stats_.duplicates;
    if (why == Why::kTimer) ++stats_.timer_flushes;
    if (why == Why::kSize) ++stats_.size_flushes;
  } else {
    ++stats_.errors;
  }
  return r;
}

void BufferedSender::timerLoop() {
  const auto period_ns = static_cast<std::int64_t>(1e9 / options_.flush_rate_hz);
  std::unique_lock<std::mutex> l(mu_);
  while (!stop_) {
    if (imu_.empty() && gnss_.empty()) {
      cv_.wait(l, [&] { return stop_ || !imu_.empty() || !gnss_.empty(); });
      continue;
    }
    // The oldest buffered sample is due period_ns after it was added.
    const std::int64_t due = first_mono_ns_ + period_ns;
    const std::int64_t now = monoNs();
    if (now < due) {
      cv_.wait_for(l, std::chrono::nanoseconds(due - now));
      continue;
    }
    l.unlock();
    Result<IngestReply> r = send(false, Why::kTimer);
    l.lock();
    if (!r.ok()) pending_error_ = r.status();
  }
}

BufferedSenderStats BufferedSender::stats() const {
  std::lock_guard<std::mutex> l(mu_);
  BufferedSenderStats s = stats_;
  s.buffered = imu_.size() + gnss_.size();
  return s;
}

}  // namespace rtfgo

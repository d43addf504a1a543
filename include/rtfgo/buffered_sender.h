// rtfgo::BufferedSender: batching and pacing over rtfgo::Client.
//
// Samples are added one at a time (addImu / addGnss) and sent as mixed
// batches (Client::sendMeasurements: one sequence number per batch, retries
// without double-applying). A batch is sent when
//  * it holds max_batch_samples samples (IMU + GNSS), at once on the adding
//    thread, or
//  * its first sample has waited 1 / flush_rate_hz seconds, by the sender's
//    timer thread (so no sample waits longer than that; 0 = no timer), or
//  * flush() / finish() is called.
// Batches go out in order, one at a time, each with the session's next
// sequence number. An error of a timer flush is kept and returned by the next
// add/flush/finish call, which then does nothing else (its sample is not
// added); the samples of a failed batch are not re-sent (the client already
// retried them). Thread-safe.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "rtfgo/client.h"

namespace rtfgo {

struct BufferedSenderOptions {
  double flush_rate_hz = 10.0;         // timer flushes per second at most; 0 = by size / explicitly only
  std::size_t max_batch_samples = 500; // send as soon as a batch holds this many (>= 1)
};

struct BufferedSenderStats {
  std::uint64_t batches_sent = 0;     // acknowledged batches
  std::uint64_t samples_sent = 0;     // samples in them
  std::uint64_t duplicates = 0;       // batches the server had already (retries)
  std::uint64_t errors = 0;           // batches that failed
  std::uint64_t size_flushes = 0;     // batches sent because they were full
  std::uint64_t timer_flushes = 0;    // batches sent because their first sample had waited 1 / rate
  std::size_t buffered = 0;           // samples waiting now
};

class BufferedSender {
 public:
  // The client must outlive the sender. The session must exist.
  BufferedSender(Client& client, std::string vehicle_id, BufferedSenderOptions options = {});
  ~BufferedSender();  // flushes what is left (without end_of_stream), stops the timer
  BufferedSender(const BufferedSender&) = delete;
  BufferedSender& operator=(const BufferedSender&) = delete;

  Status addImu(const ImuSample& sample);
  Status addGnss(const GnssFix& fix);
  // Sends the buffer now (nothing if empty).
  Status flush();
  // Sends the rest with end_of_stream (the server flushes the smoother).
  Result<IngestReply> finish();

  BufferedSenderStats stats() const;

 private:
  enum class Why { kSize, kTimer, kExplicit };
  Status add(const ImuSample* imu, const GnssFix* gnss);
  Result<IngestReply> send(bool end_of_stream, Why why);
  void timerLoop();

  Client& client_;
  std::string vehicle_id_;
  BufferedSenderOptions options_;
  mutable std::mutex mu_;  // buffer, stats, pending error
  std::condition_variable cv_;
  std::vector<ImuSample> imu_;
  std::vector<GnssFix> gnss_;
  std::int64_t first_mono_ns_ = 0;  // when the oldest buffered sample was added
  bool stop_ = false;
  Status pending_error_;
  BufferedSenderStats stats_;
  std::mutex send_mu_;  // one batch in flight, in order
  std::thread timer_;
};

}  // namespace rtfgo

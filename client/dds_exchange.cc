// DdsTransport (dds_transport.h), the request/answer protocol: wait for
// discovery, write, await the matching ack or reply (filled in by the reader
// thread, dds_reader.cc), re-publish with a doubling wait, back off on 429/503.
#include "client/dds_transport.h"

#include <algorithm>
#include <chrono>
#include <thread>

#include "client/wire.h"

namespace rtfgo::client_internal {
namespace {

Status replyError(int status, const char* code, const char* message) {
  std::string m = code;
  if (*message != '\0') m += std::string(m.empty() ? "" : ": ") + message;
  return client_wire::statusFromHttp(status, m);
}

}  // namespace

// Discovery of the server's side of both directions before the first write
// (outputs are VOLATILE: an answer to an unmatched reader is lost).
Status DdsTransport::matched(dds_entity_t writer, dds_entity_t reader) {
  if (dds_wire::waitPublicationMatched(writer, options_.dds_match_timeout_s) &&
      dds_wire::waitSubscriptionMatched(reader, options_.dds_match_timeout_s)) {
    return Status::Ok();
  }
  return Status(StatusCode::kIoError, "no rtfgo-server on DDS domain " + std::to_string(participant_->domainId()) +
                                          " within " + std::to_string(options_.dds_match_timeout_s) + " s");
}

// Writes `sample` until a matching ack (or reply) arrives: the wait starts
// at dds_reply_timeout_s and doubles (cap read_timeout_s); 429/503 answers
// back off (backoff_*) and re-send. `wait(timeout)` returns the answer if any.
template <class T, class Wait>
Result<T> DdsTransport::exchange(dds_entity_t writer, const void* sample, Wait wait, const std::string& what) {
  const int attempts = std::max(1, options_.max_attempts);
  double timeout_s = options_.dds_reply_timeout_s, backoff_s = options_.backoff_initial_s;
  std::string last = "no answer";
  for (int a = 1; a <= attempts; ++a) {
    if (a > 1) retries_.fetch_add(1);
    const dds_return_t rc = dds_write(writer, sample);
    if (rc != DDS_RETCODE_OK) {
      last = std::string("dds_write: ") + dds_strretcode(rc);
    } else if (std::optional<T> got = wait(timeout_s)) {
      if (got->status != 429 && got->status != 503) {
        got->attempts = a;
        return std::move(*got);
      }
      last = "HTTP " + std::to_string(got->status) + " " + got->message;
      std::this_thread::sleep_for(std::chrono::duration<double>(backoff_s));
      backoff_s = std::min(options_.backoff_max_s, 2.0 * backoff_s);
      continue;
    } else {
      last = "no answer within " + std::to_string(timeout_s) + " s";
    }
    timeout_s = std::min(std::max(options_.read_timeout_s, options_.dds_reply_timeout_s), 2.0 * timeout_s);
  }
  return Status(StatusCode::kIoError, "gave up after " + std::to_string(attempts) + " attempts (" + what + "): " + last);
}

// exchange() with an answer slot: `key` gets an empty slot in `slots` (acks_ or
// replies_, under mu_) that the reader thread fills; the wait takes what arrived
// and clears the slot for a re-send; the slot goes when the exchange ends.
template <class Map>
Result<typename Map::mapped_type::value_type> DdsTransport::exchangeFor(Map* slots, const typename Map::key_type& key,
                                                                        dds_entity_t writer, const void* sample,
                                                                        const std::string& what) {
  using T = typename Map::mapped_type::value_type;
  {
    std::lock_guard<std::mutex> l(mu_);
    (*slots)[key].reset();
  }
  auto wait = [&](double timeout_s) -> std::optional<T> {
    std::unique_lock<std::mutex> l(mu_);
    cv_.wait_for(l, std::chrono::duration<double>(timeout_s), [&] { return (*slots)[key].has_value() || stop_; });
    std::optional<T> got = std::move((*slots)[key]);
    (*slots)[key].reset();
    return got;
  };
  Result<T> r = exchange<T>(writer, sample, wait, what);
  {
    std::lock_guard<std::mutex> l(mu_);
    slots->erase(key);
  }
  return r;
}

Result<DdsTransport::Ack> DdsTransport::publish(dds_entity_t writer, const void* sample, const std::string& vid,
                                                std::uint64_t seq) {
  if (Status s = matched(writer, ack_r_); !s.ok()) return s;
  Result<Ack> r = exchangeFor(&acks_, AckKey{vid, seq}, writer, sample, vid + " seq " + std::to_string(seq));
  if (!r.ok()) return r;
  if (r->status != 200) return replyError(r->status, r->error_code.c_str(), r->message.c_str());
  return r;
}

Result<DdsTransport::Reply> DdsTransport::call(rtfgo_dds_SessionRequest* q, const std::string& vid) {
  if (vid.empty() || vid.size() > 64) return Status(StatusCode::kInvalidArgument, "vehicle id: 1..64 characters");
  if (Status s = matched(req_w_, rep_r_); !s.ok()) return s;
  Result<Answer> r = exchangeFor(&replies_, q->request_id, req_w_, q, std::string(q->op) + " " + q->vehicle_id);
  if (!r.ok()) return r.status();
  if (r->status < 200 || r->status >= 300) return replyError(r->status, r->code.c_str(), r->message.c_str());
  return Reply{r->status, r->message, std::move(r.value().estimates), r->last_seq};
}

}  // namespace rtfgo::client_internal

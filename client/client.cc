// rtfgo::Client: picks the transport from the URL (client/transport.h), owns
// the per-session sequence numbers and the estimate subscriptions (DDS: the
// transport's estimate stream, handed to a dispatcher thread so callbacks may
// call the client; HTTP: a poller thread with its own connection).
#include "rtfgo/client.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <map>
#include <mutex>
#include <thread>

#include "client/transport.h"
#include "client/wire.h"

namespace rtfgo {

using client_internal::Route;
using client_internal::Transport;

namespace {
constexpr std::size_t kMaxQueuedEstimates = 65536;  // DDS dispatcher backlog (then the oldest are dropped)

// "dds://N" -> N (0..232); false if malformed.
bool parseDdsUrl(const std::string& url, int* domain) {
  const std::string scheme = "dds://";
  if (url.compare(0, scheme.size(), scheme) != 0) return false;
  std::string rest = url.substr(scheme.size());
  while (!rest.empty() && rest.back() == '/') rest.pop_back();
  if (rest.empty() || rest.size() > 3 || rest.find_first_not_of("0123456789") != std::string::npos) return false;
  *domain = std::stoi(rest);
  return *domain <= 232;
}

// A fix's covariance has no default (rtfgo/types.h): refuse an unset one here,
// before a sequence number is taken or anything is sent, on every transport.
Status checkCovariances(const std::vector<GnssFix>& fixes) {
  for (std::size_t i = 0; i < fixes.size(); ++i) {
    const GnssFix& f = fixes[i];
    const std::string at = "client: gnss[" + std::to_string(i) + "].";
    if (!f.hasCovariance()) {
      return Status(StatusCode::kInvalidArgument,
                    at + "cov_enu_m2 not set or non-finite: a GnssFix has no default covariance (set it from the "
                         "receiver's sigmas, m^2)");
    }
    if (f.has_velocity && !f.cov_v_enu_m2ps2.allFinite()) {
      return Status(StatusCode::kInvalidArgument, at + "cov_v_enu_m2ps2 not set or non-finite (has_velocity is true)");
    }
  }
  return Status::Ok();
}
}  // namespace

// Shared by the Client and its threads: a thread running a callback keeps the
// Impl alive until it has returned from its loop, so destroying the Client
// from inside its own callback frees nothing that thread still uses (the Impl
// then dies on that thread, after its loop ended).
class Client::Impl : public std::enable_shared_from_this<Client::Impl> {
 public:
  Impl(const std::string& url, ClientOptions o) : url_(url), options_(std::move(o)) {
    int domain = 0;
    if (url.compare(0, 6, "dds://") == 0) {
      kind_ = TransportKind::kDds;
      if (!parseDdsUrl(url, &domain)) {
        init_ = Status(StatusCode::kInvalidArgument, "client: malformed URL '" + url + "' (want dds://DOMAIN, 0..232)");
        return;
      }
      std::unique_ptr<Transport> http;
      if (!options_.http_url.empty()) http = client_internal::makeHttpTransport(options_.http_url, options_);
      Result<std::unique_ptr<Transport>> t = client_internal::makeDdsTransport(domain, options_, std::move(http));
      if (!t.ok()) {
        init_ = t.status();
        return;
      }
      transport_ = std::move(t.value());
      transport_->setEstimateSink([this](const std::string& vid, const Estimate& e) { enqueue(vid, e); });
    } else {
      transport_ = client_internal::makeHttpTransport(url, options_);
      init_ = transport_->initStatus();  // a malformed URL
    }
  }

  ~Impl() {
    shutdown();
    joinThreads(true);
    if (transport_) transport_->setEstimateSink(nullptr);
  }

  Status usable() const {
    if (closed_.load()) return Status(StatusCode::kFailedPrecondition, "client: shut down");
    return init_;
  }
  Transport& transport() { return *transport_; }
  TransportKind kind() const { return kind_; }
  const Status& initStatus() const { return init_; }
  std::uint64_t retries() const { return transport_ ? transport_->retries() : 0; }

  std::uint64_t nextSeq(const std::string& vehicle_id) {
    std::lock_guard<std::mutex> l(seq_mu_);
    return ++seq_[vehicle_id];
  }
  void resetSeq(const std::string& vehicle_id, std::uint64_t last = 0) {
    std::lock_guard<std::mutex> l(seq_mu_);
    seq_[vehicle_id] = last;
  }

  Result<SubscriptionId> subscribe(const std::string& vehicle_id, EstimateKind kind, EstimateCallback cb) {
    if (Status s = usable(); !s.ok()) return s;
    if (kind == EstimateKind::kFinal) return Status(StatusCode::kInvalidArgument, "subscribe: kCurrent or kSmoothed");
    if (!cb) return Status(StatusCode::kInvalidArgument, "subscribe: empty callback");
    auto sub = std::make_shared<Sub>();
    sub->vehicle_id = vehicle_id;
    sub->kind = kind;
    sub->cb = std::move(cb);
    std::lock_guard<std::mutex> l(subs_mu_);
    sub->id = ++last_sub_id_;
    subs_[sub->id] = sub;
    if (kind_ == TransportKind::kDds && !dispatcher_.joinable()) {
      dispatcher_ = std::thread([self = shared_from_this()] { self->dispatchLoop(); });
    }
    if (kind_ == TransportKind::kHttp && !poller_.joinable()) {
      ClientOptions po = options_;
      po.max_attempts = 1;  // the next poll is the retry
      po.retry_for_s = 0.0;
      poll_transport_ = client_internal::makeHttpTransport(url_, po);
      poller_ = std::thread([self = shared_from_this()] { self->pollLoop(); });
    }
    return sub->id;
  }

  Status unsubscribe(SubscriptionId id) {
    std::shared_ptr<Sub> sub;
    {
      std::lock_guard<std::mutex> l(subs_mu_);
      const auto it = subs_.find(id);
      if (it == subs_.end()) return Status(StatusCode::kNotFound, "no subscription " + std::to_string(id));
      sub = it->second;
      subs_.erase(it);
    }
    // Waits out a callback running on another thread (re-entrant from inside one).
    std::lock_guard<std::recursive_mutex> l(cb_mu_);
    sub->active = false;
    return Status::Ok();
  }

  void shutdown() {
    closed_ = true;
    {
      std::lock_guard<std::mutex> l(subs_mu_);
      subs_.clear();
      stop_ = true;
    }
    wake_.notify_all();
    joinThreads(false);
  }

  // From inside a callback the calling thread cannot join itself: it ends
  // after the callback returns (stop_ is set). The destructor runs on that
  // thread only when the thread's own reference was the last one, i.e. after
  // its loop returned: detaching it then leaves nothing of the Impl in use.
  void joinThreads(bool destructor) {
    for (std::thread* t : {&dispatcher_, &poller_}) {
      if (!t->joinable()) continue;
      if (t->get_id() != std::this_thread::get_id()) t->join();
      else if (destructor) t->detach();
    }
  }

 private:
  struct Sub {
    SubscriptionId id = 0;
    std::string vehicle_id;
    EstimateKind kind = EstimateKind::kCurrent;
    EstimateCallback cb;
    bool active = true;                 // guarded by cb_mu_
    std::optional<TimeNs> last_t_ns;    // HTTP polling: newest delivered
  };

  std::vector<std::shared_ptr<Sub>> matching(const std::string& vid, EstimateKind kind) {
    std::vector<std::shared_ptr<Sub>> out;
    std::lock_guard<std::mutex> l(subs_mu_);
    for (const auto& [id, s] : subs_) {
      if (s->vehicle_id == vid && s->kind == kind) out.push_back(s);
    }
    return out;
  }

  void call(const std::shared_ptr<Sub>& s, const Estimate& e) {
    std::lock_guard<std::recursive_mutex> l(cb_mu_);
    if (s->active && !closed_.load()) s->cb(s->vehicle_id, e);
  }

  // DDS reader thread -> queue (never calls back on that thread: a callback
  // calling the client would wait for answers only that thread can take).
  void enqueue(const std::string& vid, const Estimate& e) {
    std::lock_guard<std::mutex> l(subs_mu_);
    if (subs_.empty() || stop_) return;
    if (queue_.size() >= kMaxQueuedEstimates) queue_.pop_front();
    queue_.emplace_back(vid, e);
    wake_.notify_all();
  }

  void dispatchLoop() {
    for (;;) {
      std::pair<std::string, Estimate> item;
      {
        std::unique_lock<std::mutex> l(subs_mu_);
        wake_.wait(l, [&] { return stop_ || !queue_.empty(); });
        if (stop_) return;
        item = std::move(queue_.front());
        queue_.pop_front();
      }
      for (const auto& s : matching(item.first, item.second.kind)) call(s, item.second);
    }
  }

  void pollLoop() {
    const auto period = std::chrono::duration<double>(1.0 / std::max(1e-3, options_.poll_rate_hz));
    auto next = std::chrono::steady_clock::now();
    for (;;) {
      std::vector<std::shared_ptr<Sub>> subs;
      {
        std::unique_lock<std::mutex> l(subs_mu_);
        wake_.wait_until(l, next, [&] { return stop_; });
        if (stop_) return;
        for (const auto& [id, s] : subs_) subs.push_back(s);
      }
      next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
      next = std::max(next, std::chrono::steady_clock::now());  // no burst after a slow round
      for (const auto& s : subs) poll(s);
    }
  }

  // One poll of one subscription; delivers what is newer than last_t_ns.
  void poll(const std::shared_ptr<Sub>& s) {
    if (s->kind == EstimateKind::kCurrent) {
      Result<Estimate> e = poll_transport_->estimate(s->vehicle_id, std::nullopt);
      if (!e.ok() || (s->last_t_ns && e->t_ns <= *s->last_t_ns)) return;
      s->last_t_ns = e->t_ns;
      call(s, e.value());
      return;
    }
    std::optional<TimeNs> from;
    if (s->last_t_ns) from = *s->last_t_ns + 1;
    Result<std::vector<Estimate>> tr = poll_transport_->trajectory(s->vehicle_id, TrajectoryKind::kSmoothed, from, std::nullopt);
    if (!tr.ok()) return;
    for (const Estimate& e : tr.value()) {
      if (s->last_t_ns && e.t_ns <= *s->last_t_ns) continue;
      s->last_t_ns = e.t_ns;
      call(s, e);
    }
  }

  std::string url_;
  ClientOptions options_;
  TransportKind kind_ = TransportKind::kHttp;
  Status init_;
  std::unique_ptr<Transport> transport_;
  std::unique_ptr<Transport> poll_transport_;
  std::atomic<bool> closed_{false};

  std::mutex seq_mu_;
  std::map<std::string, std::uint64_t> seq_;  // last seq used per vehicle

  std::mutex subs_mu_;  // subs_, queue_, stop_
  std::condition_variable wake_;
  std::map<SubscriptionId, std::shared_ptr<Sub>> subs_;
  SubscriptionId last_sub_id_ = 0;
  std::deque<std::pair<std::string, Estimate>> queue_;
  bool stop_ = false;
  std::recursive_mutex cb_mu_;  // held while a callback runs
  std::thread dispatcher_, poller_;
};

Client::Client(const std::string& url, ClientOptions options) : impl_(std::make_shared<Impl>(url, std::move(options))) {}
// Stops the threads first (they hold the Impl too); from inside a callback the
// calling thread finishes its round on the still living Impl and frees it.
Client::~Client() {
  if (impl_) impl_->shutdown();
}

Status Client::createSession(const std::string& vehicle_id, const std::string& options_json) {
  if (Status s = impl_->usable(); !s.ok()) return s;
  Result<std::string> body = client_wire::sessionBody(vehicle_id, options_json);
  if (!body.ok()) return body.status();
  Status s = impl_->transport().createSession(vehicle_id, body.value());
  if (s.ok()) impl_->resetSeq(vehicle_id);
  return s;
}

Result<std::uint64_t> Client::resumeSession(const std::string& vehicle_id) {
  if (Status s = impl_->usable(); !s.ok()) return s;
  Result<std::uint64_t> last = impl_->transport().lastSeq(vehicle_id);
  if (last.ok()) impl_->resetSeq(vehicle_id, last.value());
  return last;
}

Status Client::deleteSession(const std::string& vehicle_id) {
  if (Status s = impl_->usable(); !s.ok()) return s;
  return impl_->transport().deleteSession(vehicle_id);
}

Result<IngestReply> Client::sendImu(const std::string& vehicle_id, const std::vector<ImuSample>& samples) {
  if (Status s = impl_->usable(); !s.ok()) return s;
  return impl_->transport().ingest(vehicle_id, Route::kImu, [&] { return impl_->nextSeq(vehicle_id); }, samples, {},
                                   false);
}

Result<IngestReply> Client::sendGnss(const std::string& vehicle_id, const std::vector<GnssFix>& fixes) {
  if (Status s = impl_->usable(); !s.ok()) return s;
  if (Status s = checkCovariances(fixes); !s.ok()) return s;
  return impl_->transport().ingest(vehicle_id, Route::kGnss, [&] { return impl_->nextSeq(vehicle_id); }, {}, fixes,
                                   false);
}

Result<IngestReply> Client::sendMeasurements(const std::string& vehicle_id, const std::vector<ImuSample>& imu,
                                             const std::vector<GnssFix>& gnss, bool end_of_stream) {
  if (Status s = impl_->usable(); !s.ok()) return s;
  if (Status s = checkCovariances(gnss); !s.ok()) return s;
  return impl_->transport().ingest(vehicle_id, Route::kMixed, [&] { return impl_->nextSeq(vehicle_id); }, imu, gnss,
                                   end_of_stream);
}

Result<IngestReply> Client::finish(const std::string& vehicle_id) { return sendMeasurements(vehicle_id, {}, {}, true); }

Result<Estimate> Client::estimate(const std::string& vehicle_id, std::optional<TimeNs> t_ns) {
  if (Status s = impl_->usable(); !s.ok()) return s;
  return impl_->transport().estimate(vehicle_id, t_ns);
}

Result<std::vector<Estimate>> Client::trajectory(const std::string& vehicle_id, TrajectoryKind kind,
                                                 std::optional<TimeNs> from_ns, std::optional<TimeNs> to_ns) {
  if (Status s = impl_->usable(); !s.ok()) return s;
  return impl_->transport().trajectory(vehicle_id, kind, from_ns, to_ns);
}

Result<std::string> Client::trajectoryText(const std::string& vehicle_id, TrajectoryKind kind, TrajectoryFormat format,
                                           std::optional<TimeNs> from_ns, std::optional<TimeNs> to_ns) {
  if (Status s = impl_->usable(); !s.ok()) return s;
  return impl_->transport().trajectoryText(vehicle_id, kind, format, from_ns, to_ns);
}

Result<SubscriptionId> Client::subscribe(const std::string& vehicle_id, EstimateKind kind, EstimateCallback callback) {
  return impl_->subscribe(vehicle_id, kind, std::move(callback));
}
Status Client::unsubscribe(SubscriptionId id) { return impl_->unsubscribe(id); }
void Client::shutdown() { impl_->shutdown(); }
TransportKind Client::transport() const { return impl_->kind(); }
Status Client::initStatus() const { return impl_->initStatus(); }
std::uint64_t Client::retries() const { return impl_->retries(); }

}  // namespace rtfgo

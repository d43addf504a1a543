// The server's overhead per batch (issue 3: <= 50 us median): the same batches
// of one vehicle fed to a bare Estimator and through Service::ingest (no
// transport: validation, digest, queue hop to the worker, reorder window,
// idempotency cache, trajectory storage, metrics, future wake-up). The
// overhead is the difference of the medians.
#include <algorithm>
#include <chrono>

#include "rtfgo/estimator.h"
#include "rtfgo/io/config_json.h"
#include "server/service.h"
#include "tools/load/load.h"
#include "tools/load/workload.h"

namespace rtfgo::load {
namespace {

double medianUs(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return 1e6 * v[v.size() / 2];
}

}  // namespace

Result<OverheadResult> measureOverhead(const LoadConfig& config) {
  using Clock = std::chrono::steady_clock;
  LoadConfig c = config;
  c.sessions = 1;
  c.vehicle_prefix = "overhead";
  Result<Workload> wl = makeWorkload(c);
  if (!wl.ok()) return wl.status();
  const Workload& w = wl.value();
  const EstimatorOptions& options = w.streams.front().options;
  std::vector<server::IngestBatch> batches(w.batches_per_vehicle);
  for (std::size_t j = 0; j < batches.size(); ++j) {
    w.batch(0, j, &batches[j].imu, &batches[j].gnss);
    batches[j].seq = j + 1;
  }
  std::vector<double> direct, service;
  {
    Result<std::unique_ptr<Estimator>> est = Estimator::create(options);
    if (!est.ok()) return est.status();
    for (const server::IngestBatch& b : batches) {
      const auto t0 = Clock::now();
      for (const ImuSample& s : b.imu) (void)est.value()->addImu(s);
      for (const GnssFix& f : b.gnss) (void)est.value()->addGnss(f);
      (void)est.value()->takeSmoothed();
      (void)est.value()->current();
      direct.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    }
  }
  {
    server::ServerConfig sc;
    sc.workers = 1;
    sc.late_tolerance_s = 0.0;
    server::Service svc(sc, nullptr);
    server::SessionSpec spec;
    spec.vehicle_id = "overhead";
    spec.options_json = io::estimatorOptionsToJson(options);
    if (!svc.createSession(spec).ok()) return Status(StatusCode::kInternal, "cannot create the session");
    for (const server::IngestBatch& b : batches) {
      const auto t0 = Clock::now();
      (void)svc.ingest("overhead", b);
      service.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    }
  }
  OverheadResult r;
  r.batches = batches.size();
  r.direct_median_us = medianUs(direct);
  r.service_median_us = medianUs(service);
  return r;
}

}  // namespace rtfgo::load

// Ramp mode: the largest session count meeting a p99 latency target with no
// error and no loss. Grows the count geometrically until a trial fails (or the
// maximum; shrinks instead if the start fails), then bisects between the last pass and the first failure until the
// gap is under ~10 %. Each trial is a full run (fresh sessions; a fresh
// spawned server when spawning).
#include <cmath>
#include <cstdio>

#include "tools/load/load.h"

namespace rtfgo::load {
namespace {

bool passes(const LoadResult& r, const RampConfig& ramp) {
  const double p99 = ramp.use_estimate ? r.estimate.p99_ms : r.ingest.p99_ms;
  return r.errors == 0 && r.lost == 0 && r.lostSamples() == 0 && p99 <= ramp.target_p99_ms;
}

}  // namespace

Result<RampResult> runRamp(const LoadConfig& base, const RampConfig& ramp, bool progress) {
  if (ramp.start_sessions < 1 || ramp.max_sessions < ramp.start_sessions || !(ramp.factor > 1.0) ||
      !(ramp.target_p99_ms > 0.0)) {
    return Status(StatusCode::kInvalidArgument, "ramp: need 1 <= start <= max, factor > 1, target > 0");
  }
  RampResult out;
  auto trial = [&](int n) -> Result<bool> {
    LoadConfig c = base;
    c.sessions = n;
    c.vehicle_prefix = base.vehicle_prefix.empty() ? "" : base.vehicle_prefix + "r" + std::to_string(out.trials.size());
    Result<LoadResult> r = runLoad(c);
    if (!r.ok()) return r.status();
    const bool ok = passes(r.value(), ramp);
    if (progress) {
      std::fprintf(stderr, "ramp: %d sessions -> p99 ingest %.2f ms, estimate %.2f ms, errors %llu, lost %llu: %s\n",
                   n, r.value().ingest.p99_ms, r.value().estimate.p99_ms,
                   static_cast<unsigned long long>(r.value().errors), static_cast<unsigned long long>(r.value().lost),
                   ok ? "pass" : "fail");
    }
    out.trials.push_back(std::move(r.value()));
    out.passed.push_back(ok);
    if (ok && n > out.best_sessions) {
      out.best_sessions = n;
      out.best_trial = static_cast<int>(out.trials.size()) - 1;
    }
    return ok;
  };
  int good = 0, bad = 0;
  for (int n = ramp.start_sessions;;) {
    Result<bool> ok = trial(n);
    if (!ok.ok()) return ok.status();
    if (!ok.value()) {
      bad = n;
      break;
    }
    good = n;
    if (n >= ramp.max_sessions) break;
    n = std::min(ramp.max_sessions, std::max(n + 1, static_cast<int>(std::lround(n * ramp.factor))));
  }
  // The start already failed: shrink until a count passes (or 1 fails too).
  while (good == 0 && bad > 1) {
    const int n = std::max(1, static_cast<int>(std::lround(bad / ramp.factor)));
    Result<bool> ok = trial(n);
    if (!ok.ok()) return ok.status();
    (ok.value() ? good : bad) = n;
    if (!ok.value() && n == 1) break;
  }
  while (bad > 0 && good > 0 && bad - good > std::max(1, good / 10)) {
    const int mid = (good + bad) / 2;
    Result<bool> ok = trial(mid);
    if (!ok.ok()) return ok.status();
    (ok.value() ? good : bad) = mid;
  }
  return out;
}

}  // namespace rtfgo::load

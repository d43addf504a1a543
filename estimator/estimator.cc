// Estimator: input validation, the stream end and the accessors, and the loop that
// hands buffered fixes to Estimator::Impl (estimator_impl.h: cold start, chi^2
// gating, outage nodes and the real-time (IMU-propagated) output around the
// FixedLagSmoother).
#include "rtfgo/estimator.h"

#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "estimator/estimator_impl.h"
#include "estimator/sample_checks.h"

namespace rtfgo {

void Estimator::Impl::process(std::vector<UpdateSummary>* out) {
  // Fixes and satellite epochs in time order, each once the IMU has reached it.
  for (;;) {
    const TimeNs t_fix = pending.empty() ? std::numeric_limits<TimeNs>::max() : pending.front().t_ns;
    const TimeNs t_sat =
        pending_satellites.empty() ? std::numeric_limits<TimeNs>::max() : pending_satellites.front().t_ns;
    const TimeNs t = std::min(t_fix, t_sat);
    if (t == std::numeric_limits<TimeNs>::max() || imu.empty() || imu.newest() < t) break;
    if (t_fix <= t_sat) {
      const GnssFix fix = pending.front();
      pending.pop_front();
      processFix(fix, out);
    } else {
      const gnss::SatelliteEpoch epoch = std::move(pending_satellites.front());
      pending_satellites.pop_front();
      processSatellites(epoch, out);
    }
  }
  // Outage nodes only when no GNSS epoch is waiting and the IMU is well past the next epoch.
  if (pending.empty() && pending_satellites.empty() && !imu.empty()) addOutageNodes(imu.newest(), out);
}

Estimator::Estimator(const EstimatorOptions& options) : impl_(std::make_unique<Impl>(options)) {}
Estimator::~Estimator() = default;

Result<std::unique_ptr<Estimator>> Estimator::create(const EstimatorOptions& options) {
  Status s = options.validate();
  if (!s.ok()) return s;
  return std::unique_ptr<Estimator>(new Estimator(options));
}

Result<std::vector<UpdateSummary>> Estimator::addImu(const ImuSample& s) {
  Impl& m = *impl_;
  Status bad = checkImuSample(s, !m.imu.empty(), m.imu.empty() ? 0 : m.imu.newest());
  if (!bad.ok()) {
    ++m.counters.imu_rejected;
    return bad;
  }
  m.finished_at.reset();  // data after finish() starts the stream again
  std::vector<UpdateSummary> out;
  if (!m.imu.empty() && nsToSeconds(s.t_ns - m.imu.newest()) > m.options.max_imu_gap_s && m.smoother &&
      m.smoother->initialized()) {
    // The IMU chain is broken: nothing can be propagated across; start over from GNSS.
    UpdateSummary r;
    r.t_ns = s.t_ns;
    m.reset("IMU gap of " + std::to_string(nsToSeconds(s.t_ns - m.imu.newest())) + " s", &r);
    out.push_back(r);
  }
  const TimeNs prev_t = m.imu.empty() ? s.t_ns : m.imu.newest();
  const ImuSample prev = m.imu.empty() ? s : m.imu.back();
  m.imu.push(s);
  ++m.counters.imu_accepted;
  if (m.init) m.init->observeImu(m.imu);
  if (m.prop && s.t_ns > prev_t) {
    m.prop->integrate(nsToSeconds(s.t_ns - prev_t), 0.5 * (prev.f_b + s.f_b), 0.5 * (prev.w_b + s.w_b));
  }
  m.process(&out);
  return out;
}

Result<std::vector<UpdateSummary>> Estimator::addGnss(const GnssFix& fix) {
  Impl& m = *impl_;
  Status bad = checkGnssFix(fix, m.last_fix_t_ns != std::numeric_limits<TimeNs>::min(), m.last_fix_t_ns);
  if (!bad.ok()) {
    ++m.counters.gnss_rejected_input;
    return bad;
  }
  m.finished_at.reset();
  m.last_fix_t_ns = fix.t_ns;
  m.pending.push_back(fix);
  std::vector<UpdateSummary> out;
  m.process(&out);
  return out;
}

Result<std::vector<UpdateSummary>> Estimator::addSatellites(const gnss::SatelliteEpoch& epoch) {
  Impl& m = *impl_;
  Status bad = checkSatelliteEpoch(epoch, m.last_satellite_t_ns != std::numeric_limits<TimeNs>::min(),
                                   m.last_satellite_t_ns);
  if (!bad.ok()) {
    ++m.counters.gnss_rejected_input;
    return bad;
  }
  m.finished_at.reset();
  m.last_satellite_t_ns = epoch.t_ns;
  m.pending_satellites.push_back(epoch);
  std::vector<UpdateSummary> out;
  m.process(&out);
  return out;
}

std::vector<Estimate> Estimator::takeSmoothed() {
  std::vector<Estimate> out;
  out.swap(impl_->smoothed_out);
  return out;
}

void Estimator::finish() {
  Impl& m = *impl_;
  if (m.smoother && m.smoother->initialized()) {
    m.finished_at = current();
    m.releaseWindow();
  }
}

const std::vector<Estimate>& Estimator::finalStates() const { return impl_->finals; }
bool Estimator::hasOrigin() const { return impl_->frame.valid(); }
void Estimator::origin(double* lat_deg, double* lon_deg, double* h_m) const {
  *lat_deg = impl_->frame.lat0_deg();
  *lon_deg = impl_->frame.lon0_deg();
  *h_m = impl_->frame.h0_m();
}
const EstimatorOptions& Estimator::options() const { return impl_->options; }
Estimator::Counters Estimator::counters() const { return impl_->counters; }
Eigen::Vector3d Estimator::mountCorrection() const { return impl_->mount.correction(); }

Eigen::Vector3d Estimator::nhcPoint() const { return impl_->mount.l_b_nhc(); }

double Estimator::timeOffset() const {
  return impl_->smoother ? impl_->smoother->timeOffset() : impl_->options.time_offset_s;
}

Eigen::Vector3d Estimator::antennaLeverArm() const {
  return impl_->smoother ? impl_->smoother->leverArm() : impl_->options.l_b_ant_m;
}

}  // namespace rtfgo

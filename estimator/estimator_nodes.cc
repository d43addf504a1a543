// Estimator::Impl: nodes of the window (GNSS epochs, outage nodes) and the IMU
// propagation from the newest node (the running preintegration of the real-time
// output, the Earth rate, the antenna position a fix sees).
#include <algorithm>
#include <memory>
#include <optional>
#include <vector>

#include "estimator/estimator_impl.h"
#include "estimator/zupt_decision.h"

namespace rtfgo {

// Adds a node at t (GNSS epoch with an optional accepted fix, or an outage node).
// `pre` is the preintegration from the newest node to t_ns when the caller has it
// already (the gate of a GNSS epoch); otherwise it is computed here.
void Estimator::Impl::addNode(TimeNs t_ns, const std::optional<GnssMeasurement>& gnss, bool is_gnss_epoch,
                              UpdateSummary* summary, std::shared_ptr<Preintegration> pre,
                              std::shared_ptr<const SatelliteRows> satellites) {
  NodeInput in;
  in.satellites = std::move(satellites);
  in.t_ns = t_ns;
  in.pre = pre ? std::move(pre) : preintegrate(t_ns);
  in.gnss = gnss;
  in.is_gnss_epoch = is_gnss_epoch;
  in.w_b_radps = imu.at(t_ns).w_b - smoother->newest().b_g;
  in.zupt = options.zupt && stationaryAt(*smoother, imu, options, g_w, t_ns, in.pre);
  const NavState x_pred = smoother->predictState(*in.pre);
  smoother->addNode(in, summary);
  ++counters.nodes;
  if (summary->robust_window) ++counters.robust_window_updates;
  newest_node_fused = gnss.has_value() || (in.satellites && !in.satellites->empty());
  summary->t_ns = t_ns;
  summary->from_gnss = is_gnss_epoch;
  last_summary = *summary;
  newest_state_cost = smoother->initialized() ? smoother->newestStateCost() : 0.0;
  const NavState& x = smoother->newest();
  const bool finite = x.p_w_b.allFinite() && x.v_w.allFinite() && x.q_w_b.coeffs().allFinite();
  if (!summary->solver_usable || !finite) {
    reset(!finite ? "non-finite state" : "solver failure: " + summary->termination, summary);
    return;
  }
  consensus.correct(t_ns, x.p_w_b - x_pred.p_w_b, x.v_w - x_pred.v_w);
  collectOutputs();
  resetPropagation();
  imu.dropBefore(t_ns - secondsToNs(std::max(2.0, 2.0 * options.init_static_s)));
}

// Outage nodes keep preintegration intervals bounded during GNSS outages (until
// the outage is so long that the next fix will re-anchor anyway).
void Estimator::Impl::addOutageNodes(TimeNs until_ns, std::vector<UpdateSummary>* out) {
  const TimeNs step = secondsToNs(options.max_node_interval_s);
  while (smoother && smoother->initialized() && until_ns - smoother->newestTime() >= step + step / 2 &&
         !silentTooLong(smoother->newestTime() + step)) {
    UpdateSummary s;
    addNode(smoother->newestTime() + step, std::nullopt, false, &s);
    s.status = EstimateStatus::kPropagating;
    out->push_back(s);
  }
}

bool Estimator::Impl::silentTooLong(TimeNs t_ns) const {
  return nsToSeconds(t_ns - last_accepted_fix_t_ns) > options.reanchor_outage_s;
}

// Earth rate seen by the gyro in the body frame of the newest state, the start of
// every preintegration from it (zero unless earth_rotation; earth_model.h).
Eigen::Vector3d Estimator::Impl::earthRateBody() const {
  if (!smoother || !smoother->initialized() || !smoother->earth().rotating()) return Eigen::Vector3d::Zero();
  return smoother->earth().earthRateBody(smoother->newest().q_w_b.toRotationMatrix());
}

// Antenna position the fix of the state's stamp sees (GnssPositionTimeOffsetFactor):
// p + R l + t_d (v + R (ω × l)), ω the body rate at the epoch.
Eigen::Vector3d Estimator::Impl::antennaAtFix(const NavState& x, const Eigen::Vector3d& w_b) const {
  const Eigen::Vector3d l = smoother->leverArm();
  return x.p_w_b + x.q_w_b * l + timeOffset() * (x.v_w + x.q_w_b * w_b.cross(l));
}

void Estimator::Impl::resetPropagation() {
  const NavState& x = smoother->newest();
  prop = std::make_shared<Preintegration>(x.b_a, x.b_g, options.imu);
  prop->setEarthRate(earthRateBody());
  if (!imu.empty() && imu.newest() > x.t_ns) imu.integrate(x.t_ns, imu.newest(), prop.get());
}

std::shared_ptr<Preintegration> Estimator::Impl::preintegrate(TimeNs t1_ns) const {
  const NavState& x = smoother->newest();
  auto pre = std::make_shared<Preintegration>(x.b_a, x.b_g, options.imu);
  pre->setEarthRate(earthRateBody());
  imu.integrate(x.t_ns, t1_ns, pre.get());
  return pre;
}

}  // namespace rtfgo

#include "gnss/satellite_epoch_builder.h"

namespace rtfgo::gnss {

SatelliteEpoch SatelliteEpochBuilder::build(const ObservationEpoch& obs,
                                            const std::optional<Eigen::Vector3d>& p_e_approx_m) {
  ++stats_.epochs;
  SatelliteEpoch out;
  out.t_ns = obs.t_ns;
  std::optional<Eigen::Vector3d> p = p_e_approx_m;
  if (p) {
    ++stats_.at_estimate;
  } else {
    // A converged solution is a good enough point for the receiver-side terms even when
    // its validation fails (the estimator's own screen judges the satellites).
    const SppSolution s = solveSinglePoint(obs, nav_, options_, last_spp_p_e_m_);
    const bool converged = s.outcome == SppOutcome::kOk || s.outcome == SppOutcome::kChiSquareRejected ||
                           s.outcome == SppOutcome::kGdopTooLarge;
    if (converged) {
      p = s.p_e_m;
      last_spp_p_e_m_ = s.p_e_m;
      ++stats_.at_single_point;
    }
  }
  if (!p) {
    ++stats_.without_position;
    return out;
  }
  Result<std::vector<SatelliteMeasurement>> m = buildSatelliteMeasurements(obs, nav_, *p, options_.measurement);
  if (m.ok()) {
    out.sats = std::move(m.value());
  } else {
    ++stats_.without_position;  // a position off the Earth's surface
  }
  return out;
}

}  // namespace rtfgo::gnss

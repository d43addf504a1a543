#include "gnss/satellite_epoch_builder.h"

#include <cmath>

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
    // A satellite whose broadcast record evaluates to a non-finite state is dropped here,
    // not left to make the estimator refuse the whole epoch.
    for (SatelliteMeasurement& s : m.value()) {
      const bool finite = s.p_e_sat_m.allFinite() && s.v_e_sat_mps.allFinite() && std::isfinite(s.sat_clock_m) &&
                          std::isfinite(s.sat_clock_drift_mps) && std::isfinite(s.sagnac_m) &&
                          std::isfinite(s.sagnac_rate_mps) && std::isfinite(s.iono_m) && std::isfinite(s.tropo_m) &&
                          std::isfinite(s.pseudorange_m) && !std::isinf(s.range_rate_mps) &&
                          std::isfinite(s.sigma_pr_m) && s.sigma_pr_m > 0.0 && std::isfinite(s.sigma_rr_mps) &&
                          s.sigma_rr_mps > 0.0;
      if (finite) out.sats.push_back(s);
    }
  } else {
    ++stats_.without_position;  // a position off the Earth's surface
  }
  return out;
}

}  // namespace rtfgo::gnss

// The raw-observation path into the estimator: each RINEX observation epoch becomes
// the SatelliteEpoch that Estimator::addSatellites takes (satellite_measurement.h),
// its receiver-side terms (elevation, Sagnac, ionosphere, troposphere, σ) evaluated
// at the receiver position the caller knows - the estimator's current estimate - or,
// without one (cold start, after a reset), at the epoch's own single-point solution.
// Shared by rtfgo-replay and the server's sessions.
#pragma once

#include <Eigen/Core>
#include <optional>

#include "gnss/nav_data.h"
#include "gnss/rinex_obs.h"
#include "gnss/single_point.h"
#include "rtfgo/satellite_measurement.h"

namespace rtfgo::gnss {

struct SatelliteEpochBuilderStats {
  int epochs = 0;
  int at_estimate = 0;        // built at the caller's position
  int at_single_point = 0;    // built at the epoch's single-point solution
  int without_position = 0;   // no position: an epoch with no satellite
};

class SatelliteEpochBuilder {
 public:
  // nav must outlive the builder; options are validated by the caller (SppOptions::validate).
  SatelliteEpochBuilder(const NavData& nav, const SppOptions& options) : nav_(nav), options_(options) {}

  // p_e_approx_m: the receiver's ECEF position (m) if known to a few hundred metres.
  SatelliteEpoch build(const ObservationEpoch& obs, const std::optional<Eigen::Vector3d>& p_e_approx_m);
  const SatelliteEpochBuilderStats& stats() const { return stats_; }

 private:
  const NavData& nav_;
  SppOptions options_;
  Eigen::Vector3d last_spp_p_e_m_ = Eigen::Vector3d::Zero();  // start of the next single-point iteration
  SatelliteEpochBuilderStats stats_;
};

}  // namespace rtfgo::gnss

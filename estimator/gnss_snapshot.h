// A single-epoch position from the satellites of one epoch (the tightly coupled
// path's cold start and re-anchor): Gauss-Newton on the antenna position with the
// receiver clocks profiled out exactly as in the smoother's factor
// (factors/pseudorange_factor.h), then a χ² test of the residuals with fault
// exclusion of the worst satellite while redundancy remains (RAIM FDE, as RTKLIB's
// valsol + the classic "exclude the largest normalised residual"). The covariances
// are scaled by the a-posteriori variance factor χ²/dof when it exceeds 1: urban
// pseudoranges scatter far beyond an open-sky σ model, and a cold start that took
// that scatter for motion would start on a wrong heading.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "rtfgo/satellite_measurement.h"

namespace rtfgo {

struct SnapshotOptions {
  int max_iterations = 10;       // Gauss-Newton iterations, 1
  double chi2_z = 3.09;          // the residual test passes below the χ²(dof) quantile at this normal quantile (3.09: p = 0.999), 1
  int min_redundancy = 0;        // residual rows beyond the 3 position unknowns (0: no χ² test at the minimum), 1
  double max_gdop = 30.0;        // larger: no solution, 1
};

struct SnapshotFix {
  Eigen::Vector3d p_e_m = Eigen::Vector3d::Zero();          // antenna, ECEF, m
  Eigen::Matrix3d cov_e_m2 = Eigen::Matrix3d::Identity();   // its covariance, ECEF, m²
  int satellites = 0;   // used
  int excluded = 0;     // excluded by the residual test
  double chi2 = 0.0;    // whitened residual sum of squares, 1
  // From the range rates at that position (velocity and one clock drift, least squares),
  // when at least 5 satellites have one.
  bool has_velocity = false;
  Eigen::Vector3d v_e_mps = Eigen::Vector3d::Zero();
  Eigen::Matrix3d cov_v_e_m2ps2 = Eigen::Matrix3d::Identity();
};

// Corrected pseudorange of a satellite (gnss/satellite_measurement.h): ρ − sagnac + c·dt_sat − I − T.
double correctedPseudorange(const gnss::SatelliteMeasurement& s);

// nullopt when the satellites give no position that passes the test.
std::optional<SnapshotFix> solveSnapshot(const std::vector<gnss::SatelliteMeasurement>& sats,
                                         const SnapshotOptions& options = {});

}  // namespace rtfgo

// Single-point positioning from one epoch's code pseudoranges (and Doppler):
// weighted Gauss-Newton over position + one receiver clock per constellation
// used, with RTKLIB's validation (pntpos.c estpos/valsol, 2.4.3):
//   * at least 3 + (number of constellations) satellites;
//   * iterate until |dx| < 1e-4 (m), at most 10 steps;
//   * chi-square test of the weighted residuals at the solution:
//     sum (v_i / sigma_i)^2 <= chi2_{0.999}(n - 3 - n_sys) when n > 3 + n_sys;
//   * GDOP (single-clock geometry of the used satellites) in (0, max_gdop].
// Velocity (optional, RTKLIB estvel): least squares of the range rates of the
// used satellites with a Doppler, over velocity + one clock drift, including
// the Sagnac rate, sigma = doppler_sigma_hz * lambda.
#pragma once

#include <Eigen/Core>
#include <array>
#include <limits>
#include <vector>

#include "gnss/measurement_builder.h"

namespace rtfgo::gnss {

struct SppOptions {
  MeasurementOptions measurement;
  double max_gdop = 30.0;
  bool chi_square_test = true;
  int max_iterations = 10;
  double convergence_m = 1e-4;
  bool estimate_velocity = true;

  Status validate() const;
};

enum class SppOutcome {
  kOk = 0,
  kTooFewSatellites,
  kNotConverged,
  kSingularGeometry,
  kChiSquareRejected,
  kGdopTooLarge,
};
const char* toString(SppOutcome o);

struct SppSolution {
  SppOutcome outcome = SppOutcome::kTooFewSatellites;
  TimeNs t_rx_ns = 0;  // receiver time tag of the epoch
  TimeNs t_ns = 0;     // t_rx - receiver clock bias (of the first constellation used)
  Eigen::Vector3d p_e_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d cov_p_e_m2 = Eigen::Matrix3d::Zero();  // ECEF
  std::array<double, kNumSystems> clock_bias_m;          // NaN: system not used
  bool has_velocity = false;
  Eigen::Vector3d v_e_mps = Eigen::Vector3d::Zero();
  Eigen::Matrix3d cov_v_e_m2ps2 = Eigen::Matrix3d::Zero();
  double clock_drift_mps = 0.0;
  int iterations = 0;
  double gdop = 0.0;
  double chi_square = 0.0;  // weighted residual sum of squares
  std::vector<SatelliteMeasurement> used;  // at the solution
  SppSolution() { clock_bias_m.fill(std::numeric_limits<double>::quiet_NaN()); }
};

// The chi-square 0.999 quantile of `dof` (1..100) degrees of freedom.
double chiSquare999(int dof);

// p_e_init_m: start of the iteration (the previous solution; zero when none:
// the first step then runs without masks and atmosphere, like RTKLIB).
// The solution's position fields hold the converged estimate also when the
// validation rejects it (outcome kChiSquareRejected / kGdopTooLarge).
SppSolution solveSinglePoint(const ObservationEpoch& epoch, const NavData& nav, const SppOptions& options,
                             const Eigen::Vector3d& p_e_init_m);

}  // namespace rtfgo::gnss

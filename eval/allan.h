// Allan deviation of a static IMU log, and the noise coefficients read off it
// (IEEE Std 952, Annex C): the white noise N on the -1/2 slope at tau = 1 s,
// the bias instability B at the curve's floor (sigma_min / 0.664), the rate
// random walk K on the +1/2 slope at tau = 3 s. These are the figures an
// "imu_datasheet" block wants (config/README.md, io/imu_presets.h).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "rtfgo/status.h"
#include "rtfgo/types.h"

namespace rtfgo::eval {

struct AllanPoint {
  double tau_s = 0.0;
  Eigen::Vector3d adev = Eigen::Vector3d::Zero();  // per axis, the sensor's unit (rad/s or m/s^2)
};

// Noise coefficients of one axis; 0 where the curve has no such region.
struct AllanCoefficients {
  double white = 0.0;             // N: unit/sqrt(Hz) (rad/s/sqrt(Hz), m/s^2/sqrt(Hz))
  double bias_instability = 0.0;  // B: unit (rad/s, m/s^2)
  double tau_floor_s = 0.0;       // where B was read, s
  double random_walk = 0.0;       // K: unit/s/sqrt(Hz) (rad/s^2/sqrt(Hz), m/s^3/sqrt(Hz))
};

struct AllanResult {
  double rate_hz = 0.0;  // mean sample rate
  double duration_s = 0.0;
  std::vector<AllanPoint> gyro, accel;  // ascending tau
  AllanCoefficients gyro_coeff[3], accel_coeff[3];
};

struct AllanOptions {
  int points_per_decade = 10;  // log-spaced cluster sizes
  int min_clusters = 9;        // the largest tau keeps at least this many clusters (its ADEV error ~ 1/sqrt(2 (n - 1)))
};

// Overlapping Allan deviation of w_b and f_b over the sample index (clusters of
// m samples are tau = m / rate long). Needs >= 100 samples without gaps
// (kInvalidArgument for a step above 1.5 mean steps or a non-increasing stamp:
// a gap makes a cluster span more time than its tau); stamp jitter is tolerated.
Result<AllanResult> allanDeviation(const std::vector<ImuSample>& imu, const AllanOptions& options = {});

// The coefficients of one axis of a curve (exposed for tests).
AllanCoefficients allanCoefficients(const std::vector<AllanPoint>& curve, int axis);

}  // namespace rtfgo::eval

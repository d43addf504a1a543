// A GNSS fix as the smoother's measurement: antenna position (and velocity) in the
// world frame with the covariance the estimator uses for it.
#pragma once

#include <Eigen/Core>

#include "estimator/geodesy.h"
#include "estimator/imu_buffer.h"
#include "estimator/smoother.h"
#include "rtfgo/options.h"
#include "rtfgo/types.h"

namespace rtfgo {

// The fix's position covariance in the world frame (receiver × gnss_cov_scale,
// floored per axis, × `scale`), m^2.
Eigen::Matrix3d fixCovariance(const GnssFix& fix, const LocalFrame& frame, const EstimatorOptions& options,
                              double scale);

// The fix in the world frame: position with fixCovariance(fix, noise_scale),
// velocity (if any) with gnss_velocity_cov_scale, and the IMU rate at the fix
// (the lever-arm term).
GnssMeasurement gnssMeasurement(const GnssFix& fix, const LocalFrame& frame, const EstimatorOptions& options,
                                double noise_scale, const ImuBuffer& imu);

}  // namespace rtfgo

// A GNSS fix in the world frame with its covariance (gnss_measurement.h).
#include "estimator/gnss_measurement.h"

#include <algorithm>

namespace rtfgo {

// The fix's position covariance in the world frame: receiver × gnss_cov_scale,
// floored per axis, × `scale` (the online noise scale, gnss_noise_scale.h, learnt
// against the floored covariance: the floor must not swallow it).
Eigen::Matrix3d fixCovariance(const GnssFix& fix, const LocalFrame& frame, const EstimatorOptions& options,
                              double scale) {
  const Eigen::Matrix3d R = frame.R_w_enuAt(fix.lat_deg, fix.lon_deg);
  Eigen::Matrix3d C = options.gnss_cov_scale * fix.cov_enu_m2;
  const double floor2 = options.gnss_min_sigma_m * options.gnss_min_sigma_m;
  for (int k = 0; k < 3; ++k) C(k, k) = std::max(C(k, k), floor2);
  return scale * (R * C * R.transpose());
}

GnssMeasurement gnssMeasurement(const GnssFix& fix, const LocalFrame& frame, const EstimatorOptions& options,
                                double noise_scale, const ImuBuffer& imu) {
  GnssMeasurement m;
  m.z_w = frame.toEnu(fix.lat_deg, fix.lon_deg, fix.h_m);
  const Eigen::Matrix3d R = frame.R_w_enuAt(fix.lat_deg, fix.lon_deg);
  m.cov_w_m2 = fixCovariance(fix, frame, options, noise_scale);
  m.noise_scale = noise_scale;
  m.quality = fix.quality;
  if (fix.has_velocity) {
    m.has_velocity = true;
    m.z_v_w = R * fix.v_enu_mps;
    m.cov_v_w = R * (options.gnss_velocity_cov_scale * fix.cov_v_enu_m2ps2) * R.transpose();
    m.cov_v_w.diagonal() = m.cov_v_w.diagonal().cwiseMax(1e-4);
  }
  m.w_b_radps = imu.at(fix.t_ns).w_b;
  return m;
}

}  // namespace rtfgo

// ImuBuffer: the recent IMU samples of a session, strictly increasing in time.
// Integrates arbitrary intervals [t0, t1] (boundaries need not be sample times)
// into a Preintegration, with measurements linearly interpolated at the
// boundaries and each sub-interval integrated with the midpoint average.
#pragma once

#include <deque>

#include <Eigen/Geometry>

#include "estimator/preintegration.h"
#include "rtfgo/status.h"
#include "rtfgo/types.h"

namespace rtfgo {

class ImuBuffer {
 public:
  // Appends a sample; it must be strictly after the newest one (checked by the caller).
  void push(const ImuSample& sample) { samples_.push_back(sample); }
  bool empty() const { return samples_.empty(); }
  TimeNs oldest() const { return samples_.front().t_ns; }
  TimeNs newest() const { return samples_.back().t_ns; }
  const ImuSample& back() const { return samples_.back(); }
  std::size_t size() const { return samples_.size(); }

  // Measurement at t (linear interpolation; held constant outside the buffer).
  ImuSample at(TimeNs t_ns) const;

  // Integrates [t0, t1] into `pre` (which applies its own Earth-rate correction,
  // Preintegration::setEarthRate). Returns the longest gap between the samples
  // used, s (0 if none). Requires t0 <= t1.
  double integrate(TimeNs t0_ns, TimeNs t1_ns, Preintegration* pre) const;

  // Mean specific force and rate over [t0, t1]; false if no sample inside.
  bool mean(TimeNs t0_ns, TimeNs t1_ns, Eigen::Vector3d* f_b, Eigen::Vector3d* w_b) const;

  // Stationary detector over [t - window, t]: rms gyro norm below the gyro threshold
  // and the std of |f| below the accel threshold, each threshold at least 3x the
  // white noise expected at the buffer's sample rate (noise densities given), so a
  // noisy IMU at rest is still recognized; and the mean rate less w_bias_b (the gyro
  // bias estimate, zero if none) below gyro_thr_radps (plus 3x the noise of the mean),
  // so a steady turn is not. False if the window holds too few samples.
  bool isStationary(TimeNs t_ns, double window_s, double gyro_thr_radps, double accel_thr_mps2,
                    double gyro_white_radps_sqrthz = 0.0, double accel_white_mps2_sqrthz = 0.0,
                    const Eigen::Vector3d& w_bias_b = Eigen::Vector3d::Zero()) const;

  // Horizontal acceleration over [t - window, t] seen through an attitude: the mean
  // specific force, bias-corrected, rotated to the world and plus gravity,
  //   a_w = R_w_b (mean f_b - b_a) + g_w   (R_w_b held fixed over the window),
  // returned as its horizontal (x, y) norm, m/s^2; negative if no sample is inside.
  // At rest a_w is only the attitude and bias error (g * tilt error + b_a error); a
  // horizontal acceleration a shows as itself, while |f_b| = sqrt(g^2 + a^2) ~ g + a^2/2g
  // hardly moves (5 mm/s^2 at a = 0.3 m/s^2), which is why isStationary misses it.
  double horizontalAccel(TimeNs t_ns, double window_s, const Eigen::Quaterniond& q_w_b, const Eigen::Vector3d& b_a,
                         const Eigen::Vector3d& g_w) const;

  // Drops samples strictly before t, keeping the last one at or before t.
  void dropBefore(TimeNs t_ns);

 private:
  std::deque<ImuSample> samples_;
};

}  // namespace rtfgo

// Cold start: the first state of a session from GNSS fixes and the IMU,
// without a given heading.
//  * roll/pitch from the mean specific force (gravity, corrected by the
//    GNSS-derived acceleration when the receiver reports velocity);
//  * yaw from the direction of travel once the speed over the recent fixes is
//    at least init_min_speed_mps (the vehicle's forward axis from R_v_b);
//  * gyro bias from the mean rate while the IMU is stationary.
// Until then the session is `initializing`. Works for static and moving starts.
#pragma once

#include <deque>
#include <optional>

#include "estimator/imu_buffer.h"
#include "estimator/math/nav_state.h"
#include "rtfgo/options.h"

namespace rtfgo {

struct InitFix {
  TimeNs t_ns = 0;
  Eigen::Vector3d z_w = Eigen::Vector3d::Zero();        // antenna, world, m
  Eigen::Matrix3d cov_w_m2 = Eigen::Matrix3d::Identity();
  bool has_velocity = false;
  Eigen::Vector3d v_w = Eigen::Vector3d::Zero();
};

struct InitResult {
  NavState x0;                                          // at the newest fix time
  Eigen::Matrix<double, 15, 15> P0;                      // [p θ v ba bg]
};

class Initializer {
 public:
  // w_ie_w: the Earth rate in the world frame (EarthModel::w_ie_w(); zero for
  // the flat model). A parked gyro reads its bias plus the Earth rate.
  Initializer(const EstimatorOptions& options, const Eigen::Vector3d& g_w, const Eigen::Vector3d& w_ie_w)
      : options_(options), g_w_(g_w), w_ie_w_(w_ie_w) {}
  void reset() {
    fixes_.clear();
    b_g_pending_sum_.setZero();
    b_g_pending_count_ = 0;
  }
  // Adds a fix; returns the initial state once yaw is known.
  std::optional<InitResult> addFix(const InitFix& fix, const ImuBuffer& imu);
  // Stationary IMU stretches refine the gyro bias estimate (call per IMU sample).
  void observeImu(const ImuBuffer& imu);
  std::size_t numFixes() const { return fixes_.size(); }

 private:
  EstimatorOptions options_;
  Eigen::Vector3d g_w_;
  Eigen::Vector3d w_ie_w_;
  std::deque<InitFix> fixes_;
  // Gyro means over quiet IMU stretches: pending until the next fix confirms (by a
  // displacement within its noise) that the vehicle really stood still.
  Eigen::Vector3d b_g_sum_ = Eigen::Vector3d::Zero(), b_g_pending_sum_ = Eigen::Vector3d::Zero();
  int b_g_count_ = 0, b_g_pending_count_ = 0;
};

}  // namespace rtfgo

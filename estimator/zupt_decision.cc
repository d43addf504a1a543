// The ZUPT decision of a new node (zupt_decision.h).
#include "estimator/zupt_decision.h"

#include <algorithm>
#include <cmath>

namespace rtfgo {
namespace {

constexpr double kZuptMaxSpeed_mps = 0.5;  // state speed below which a quiet IMU means standing still
// Horizontal acceleration (attitude-compensated, ImuBuffer::horizontalAccel) above
// which the vehicle is pulling away or braking, not standing: ~3 sigma of what the
// tilt and bias errors of a converged state show at rest (g * 0.3 deg = 0.05 m/s^2).
constexpr double kZuptMaxAccel_mps2 = 0.15;

}  // namespace

// The zero-velocity decision for a new node at t (`pre`: newest node -> t). All of:
//  * a slow newest state (< kZuptMaxSpeed_mps): constant-velocity driving on a
//    smooth road is as quiet as standing still for the IMU alone;
//  * a quiet IMU over init_static_s (ImuBuffer::isStationary: gyro rms and mean rate
//    less the estimated b_g, std of |f|);
//  * a slow IMU prediction at t (< kZuptMaxSpeed_mps);
//  * no horizontal acceleration through the predicted attitude and accel bias
//    (ImuBuffer::horizontalAccel over init_static_s below kZuptMaxAccel_mps2, or 3x
//    the white noise of the window mean if larger). A smooth pull-away keeps |f| ~ g
//    and the gyro quiet; once one ZUPT has pinned the state at rest the speed tests
//    pass as well (0.3 m/s^2 is 0.3 m/s after a 1 s node interval), so without this
//    test each node's ZUPT held the velocity down through the whole pull-away.
// Creeping at constant speed below kZuptMaxSpeed_mps stays invisible to the IMU.
bool stationaryAt(const FixedLagSmoother& smoother, const ImuBuffer& imu, const EstimatorOptions& options,
                  const Eigen::Vector3d& g_w, TimeNs t_ns, const std::shared_ptr<Preintegration>& pre) {
  const double window_s = options.init_static_s;
  if (smoother.newest().v_w.norm() >= kZuptMaxSpeed_mps ||
      !imu.isStationary(t_ns, window_s, options.stationary_gyro_radps, options.stationary_accel_mps2,
                        options.imu.gyro_white_radps_sqrthz, options.imu.accel_white_mps2_sqrthz,
                        smoother.newest().b_g)) {
    return false;
  }
  NavState x_pred;
  Matrix15d P_pred;
  smoother.predict(pre, &x_pred, &P_pred);
  if (x_pred.v_w.norm() >= kZuptMaxSpeed_mps) return false;
  const double a_h = imu.horizontalAccel(t_ns, window_s, x_pred.q_w_b, x_pred.b_a, g_w);
  const double a_thr =
      std::max(kZuptMaxAccel_mps2, 3.0 * options.imu.accel_white_mps2_sqrthz / std::sqrt(std::max(window_s, 1e-3)));
  return a_h >= 0.0 && a_h < a_thr;
}

}  // namespace rtfgo

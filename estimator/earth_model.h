// EarthModel: the physics of the world frame w, the ENU tangent plane at the
// session's origin (geodesy.h), for the IMU prediction and factor.
//
// w is fixed to the Earth, so it turns with it: the gyro measures the body rate
// against inertial space, w_ib = w_eb + R_w_bᵀ w_ie, and a velocity in w feels the
// Coriolis acceleration −2 w_ie × v (Groves, "Principles of GNSS, Inertial, and
// Multisensor Integrated Navigation Systems", 2nd ed., eq. 5.35 in an Earth-fixed
// frame). w_ie is one constant vector in w (the Earth turns about a fixed axis).
// Gravity (gravitation plus the centrifugal term) is WGS-84 normal gravity at the
// point itself: across a few kilometres its direction turns by ~1.6e-4 rad/km in
// w and its magnitude drops ~3.1e-6 m/s² per metre of height, which a
// tactical-grade IMU bridging an outage would otherwise integrate into metres.
//
// flat() is the model of a MEMS IMU, whose noise buries all of this: constant
// gravity at the origin, no rotation (EstimatorOptions::earth_rotation off).
#pragma once

#include <Eigen/Core>

#include "estimator/geodesy.h"

namespace rtfgo {

class EarthModel {
 public:
  // Constant gravity g_w, a world that does not turn.
  static EarthModel flat(const Eigen::Vector3d& g_w);
  // WGS-84 about the frame's origin (frame must be valid).
  static EarthModel wgs84(const LocalFrame& frame);

  bool rotating() const { return rotating_; }
  // Earth rate in w, rad/s (zero when flat).
  const Eigen::Vector3d& w_ie_w() const { return w_ie_w_; }
  // Gravity at p_w (world, m), m/s².
  Eigen::Vector3d gravityAt(const Eigen::Vector3d& p_w) const;
  // Mean gravity over an interval of dt_s from p_w at v_w: gravity at the midpoint
  // (at p_w alone, 20 m/s over 1 s nodes leaves 3 cm per minute).
  Eigen::Vector3d gravityOver(const Eigen::Vector3d& p_w, const Eigen::Vector3d& v_w, double dt_s) const {
    return rotating_ ? gravityAt(p_w + 0.5 * dt_s * v_w) : g_w_;
  }
  // Earth rate in the body frame of attitude R_w_b, rad/s.
  Eigen::Vector3d earthRateBody(const Eigen::Matrix3d& R_w_b) const { return R_w_b.transpose() * w_ie_w_; }

 private:
  EarthModel() = default;
  bool rotating_ = false;
  Eigen::Vector3d w_ie_w_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d g_w_ = Eigen::Vector3d(0.0, 0.0, -9.80665);  // flat
  Eigen::Vector3d origin_ecef_m_ = Eigen::Vector3d::Zero();    // wgs84: the origin, ECEF, m
  Eigen::Matrix3d R_ecef_w_ = Eigen::Matrix3d::Identity();     // wgs84: w -> ECEF
};

}  // namespace rtfgo

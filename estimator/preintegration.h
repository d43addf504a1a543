// IMU preintegration on SO(3) between two smoother nodes i and j.
//
// Reference: Forster, Carlone, Dellaert, Scaramuzza, "On-Manifold Preintegration
// for Real-Time Visual-Inertial Odometry", IEEE T-RO 2017 (below: [F]),
// sections V-VI (eqs. 26-45) and appendices A-B.
//
// Discretization ([F] eqs. 26, 35): over every interval k the bias-corrected
// specific force a_k = f_b,k − b_a_lin and rate w_k = w_b,k − b_g_lin are held
// constant and the deltas are propagated with the start-of-interval rotation
// (Euler):
//   Δp_{k+1} = Δp_k + Δv_k dt + ½ ΔR_k a_k dt²
//   Δv_{k+1} = Δv_k + ΔR_k a_k dt
//   ΔR_{k+1} = ΔR_k Exp(w_k dt)
// Rotation is exact for a constant rate; velocity/position carry the
// first-order error ½ dt ΔR hat(w) a per unit time of the Euler scheme (the
// bias Jacobians and the covariance below are the exact linearization of this
// discrete recursion).
//
// Tangent / covariance order is [δp, δθ, δv] (the node order of
// state_layout.h), NOT the [δφ, δv, δp] order of [F] eq. 63. Internally the
// rotation error is kept in the i-frame (see step() in the .cc), so
// covariance() and J_R_bg() return by value (a cheap conversion on read).
//
// Earth rotation (EstimatorOptions::earth_rotation, estimator/earth_model.h): the
// gyro measures the rate against inertial space, the world frame w turns with the
// Earth. setEarthRate() gives the Earth rate in the body frame at i; every sample is
// corrected by it rotated into the sample's body frame, w_k − ΔR_kᵀ w_ie_i (exact
// to first order in the rotation of the interval, unlike one constant
// correction). The Coriolis force is a function of the velocity, so it is in
// predict() and ImuFactor, not in the deltas (as GTSAM's omegaCoriolis).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "estimator/math/nav_state.h"
#include "rtfgo/options.h"

namespace rtfgo {

class Preintegration {
 public:
  using Matrix9d = Eigen::Matrix<double, 9, 9>;

  // b_a_lin / b_g_lin: bias linearization point. noise: continuous densities.
  Preintegration(const Eigen::Vector3d& b_a_lin, const Eigen::Vector3d& b_g_lin,
                 const ImuNoise& noise);

  // Earth rate in the body frame at the start of the interval, rad/s; set before
  // the first integrate() (the deltas integrated so far are not redone).
  void setEarthRate(const Eigen::Vector3d& w_ie_i_radps);
  const Eigen::Vector3d& earthRate() const { return w_ie_i_; }

  // Reserve storage for n raw samples (avoids regrowth in integrate()).
  void reserve(std::size_t n) { samples_.reserve(n); }

  // Integrate one interval dt_s with specific force f_b (m/s^2) and rate w_b
  // (rad/s) held constant over it (the caller chooses e.g. the midpoint
  // average of two samples). The raw sample is stored for reintegrate().
  // Discrete noise sigma_d = density / sqrt(dt_s). Irregular dt is allowed;
  // dt_s <= 0 or non-finite input is ignored (and asserts in debug builds).
  void integrate(double dt_s, const Eigen::Vector3d& f_b, const Eigen::Vector3d& w_b);

  // Re-integrate all stored samples with a new bias linearization point.
  void reintegrate(const Eigen::Vector3d& b_a_lin, const Eigen::Vector3d& b_g_lin);

  // Append the raw samples of `other` (an interval starting where this one
  // ends), integrated at THIS object's bias linearization point and noise.
  // Exact: the result equals integrating both sample sequences in one go.
  void append(const Preintegration& other);

  double dt_s() const { return dt_s_; }  // total integrated time, s
  std::size_t numSamples() const { return samples_.size(); }

  const Eigen::Matrix3d& dR() const { return dR_; }
  const Eigen::Vector3d& dV() const { return dV_; }
  const Eigen::Vector3d& dP() const { return dP_; }

  // 9x9 covariance of [δp, δθ, δv] ([F] eq. 63 reordered), δθ the body-frame
  // (right) rotation error. Returned by value: kept internally in the i-frame.
  Matrix9d covariance() const;

  // Bias Jacobians ([F] eq. 44 and appendix B, eqs. 69-70).
  Eigen::Matrix3d J_R_bg() const;  // by value (kept internally as ΔR J_R_bg)
  const Eigen::Matrix3d& J_v_ba() const { return J_v_ba_; }
  const Eigen::Matrix3d& J_v_bg() const { return J_v_bg_; }
  const Eigen::Matrix3d& J_p_ba() const { return J_p_ba_; }
  const Eigen::Matrix3d& J_p_bg() const { return J_p_bg_; }

  const Eigen::Vector3d& b_a_lin() const { return b_a_lin_; }
  const Eigen::Vector3d& b_g_lin() const { return b_g_lin_; }
  const ImuNoise& noise() const { return noise_; }

  // First-order bias-corrected deltas ([F] eq. 44):
  //   ΔR(b_g) = ΔR Exp(J_R_bg δb_g),  Δv(b) = Δv + J_v_ba δb_a + J_v_bg δb_g, ...
  Eigen::Matrix3d correctedDR(const Eigen::Vector3d& b_g) const;
  Eigen::Vector3d correctedDV(const Eigen::Vector3d& b_a, const Eigen::Vector3d& b_g) const;
  Eigen::Vector3d correctedDP(const Eigen::Vector3d& b_a, const Eigen::Vector3d& b_g) const;

  // State at the end of the interval from `i` (biases held from i) under
  // gravity g_w, e.g. (0, 0, -9.8) ([F] eq. 33 with the corrected deltas), and
  // in a world frame turning at w_ie_w the Coriolis acceleration −2 w_ie × v with
  // v linear over the interval (the model of ImuFactor):
  //   v_j = v_i + g T − T w_ie × (v_i + v_j) + R_i Δv
  //   p_j = p_i + v_i T + ½ g T² − T² w_ie × (2 v_i + v_j) / 3 + R_i Δp.
  // t_ns = i.t_ns + round(dt_s * 1e9).
  NavState predict(const NavState& i, const Eigen::Vector3d& g_w,
                   const Eigen::Vector3d& w_ie_w = Eigen::Vector3d::Zero()) const;

 private:
  struct Sample {
    double dt_s;
    Eigen::Vector3d f_b;
    Eigen::Vector3d w_b;
  };

  void resetDeltas();
  void step(double dt_s, const Eigen::Vector3d& f_b, const Eigen::Vector3d& w_b);

  Eigen::Vector3d b_a_lin_, b_g_lin_;
  Eigen::Vector3d w_ie_i_ = Eigen::Vector3d::Zero();  // Earth rate, body frame at i, rad/s
  bool earth_rate_ = false;
  ImuNoise noise_;
  // Noise variances per unit time (density^2), cached.
  double var_a_ = 0.0, var_g_ = 0.0;

  double dt_s_ = 0.0;
  Eigen::Matrix3d dR_;
  Eigen::Vector3d dV_, dP_;
  // Covariance with the rotation error in the i-frame, δφ = ΔR δθ (see step()).
  Matrix9d cov_;
  Eigen::Matrix3d L_;  // ΔR J_R_bg: the rotation's gyro-bias Jacobian in the i-frame
  Eigen::Matrix3d J_v_ba_, J_v_bg_, J_p_ba_, J_p_bg_;
  std::vector<Sample> samples_;
};

}  // namespace rtfgo

// Analytic vehicle trajectories with known truth for the simulator.
//
// A trajectory is a speed schedule v(t) plus a path geometry over arc length
// s(t) = ∫₀ᵗ v: heading ψ(s) = ψ0 + ∫₀ˢ κ, climb angle γ(s). κ = dψ/ds, γ and v
// are SmoothProfiles (C2), so position is C3 and attitude C2 in time.
//   direction  d(ψ,γ) = (cosγ cosψ, cosγ sinψ, sinγ)         (ENU, ψ from East CCW)
//   position   p_w_b(t) = ∫₀^{s(t)} d ds   (5-point Gauss-Legendre on 0.5 m cells:
//              p is ∫ v dt to ~1e-12 m; everything else is closed form)
//   velocity   v_w = v d
//   accel      a_w = v̇ d + v (ψ̇ ∂d/∂ψ + γ̇ ∂d/∂γ),  ψ̇ = κ v,  γ̇ = γ'(s) v
//   attitude   R_w_b = Rz(ψ) Ry(-γ) Rx(φ), body FLU (x forward, y left, z up):
//              the body x axis is the direction of travel (yaw = heading,
//              pitch = climb), roll φ = c·v²κ leans the body out of the turn
//              (left turn: φ > 0, right side down); φ̇ = c(2 v v̇ κ + v³ κ'(s)).
//   body rate  w_b = Rx(φ)ᵀ Ry(-γ)ᵀ ψ̇ e_z + Rx(φ)ᵀ (-γ̇ e_y) + φ̇ e_x
//              (R = R1 R2 R3 ⇒ Rᵀ Ṙ = hat(R3ᵀR2ᵀω1 + R3ᵀω2 + ω3)).
// The IMU sits at the body origin, so its velocity in the body frame is
// exactly (v, 0, 0): the non-holonomic constraint holds exactly.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "sim/smooth_profile.h"

namespace rtfgo::sim {

enum class Motion {
  kStatic,       // parked on a 2° slope (pitch 2°), yaw = yaw0, forever still
  kStraight,     // constant speed from t = 0, straight and level, heading yaw0
  kCircle,       // constant speed from t = 0 on a circle of turn_radius_m (left)
  kFigureEight,  // constant speed from t = 0: two loops of turn_radius_m (left
                 // then right, 270° each) joined by straights crossing at 90°;
                 // closed: repeats exactly every figureEightPeriod_m of arc
  kUrbanDrive,   // 120 s cycle, repeated (see kUrban* below)
};
const char* toString(Motion motion);

// Urban drive timeline (times relative to the start, s; V = speed_mps):
//   [0, 5) still · [5, 13) accelerate to V · left 90° at 16 s · up to 1.25 V at
//   [30, 36), back to V at [44, 50) · gentle left 30° at 33 s · right 90° at
//   51 s · brake [60, 66) · still [66, 76) · accelerate [76, 84) · right 90° at
//   86 s · left 90° at 100 s · brake [114, 120) to a stop. Hills: +2.5°/-2.5°
//   from 22 s, +1.5°/-1.5° from 88 s (net height 0). 90° turns use radius
//   V²/2.5 m/s² (≈ 2.5 m/s² lateral). The cycle repeats after 120 s.
constexpr double kUrbanCycle_s = 120.0;
constexpr double kUrbanStop1Begin_s = 0.0, kUrbanStop1End_s = 5.0;
constexpr double kUrbanStop2Begin_s = 66.0, kUrbanStop2End_s = 76.0;

struct TrajectoryOptions {
  Motion motion = Motion::kUrbanDrive;
  double duration_s = 120.0;         // span pre-tabulated (queries beyond still work), s
  double speed_mps = 8.0;            // cruise speed, m/s
  double yaw0_rad = 0.5;             // initial heading, ENU yaw from East CCW, rad
  double turn_radius_m = 30.0;       // circle / figure-eight loop radius, m
  double roll_per_lat_accel = 0.01;  // body roll per lateral accel, rad/(m/s^2)
};

// The exact kinematic state at one time.
struct Kinematics {
  double t_s = 0.0;                                       // time since the start, s
  double s_m = 0.0;                                       // arc length travelled, m
  double speed_mps = 0.0;                                 // v, m/s
  double yaw_rad = 0.0, pitch_rad = 0.0, roll_rad = 0.0;  // ψ, γ, φ (R = Rz Ry(-γ) Rx)
  Eigen::Vector3d p_w_b = Eigen::Vector3d::Zero();        // m
  Eigen::Vector3d v_w = Eigen::Vector3d::Zero();          // m/s
  Eigen::Vector3d a_w = Eigen::Vector3d::Zero();          // m/s^2 (kinematic, no gravity)
  Eigen::Matrix3d R_w_b = Eigen::Matrix3d::Identity();
  Eigen::Quaterniond q_w_b = Eigen::Quaterniond::Identity();
  Eigen::Vector3d w_b = Eigen::Vector3d::Zero();  // body rate w.r.t. world, body frame, rad/s
};

// Ideal IMU reading of a kinematic state.
//   f_b = R_w_bᵀ (a_w - g_w + 2 ω_ie × v_w),  w_b = w_b + R_w_bᵀ ω_ie
// with ω_ie_w the Earth rate in w (zero: non-rotating world, the default model
// f_b = R_w_bᵀ (a_w - g_w); the Coriolis term assumes w rigidly Earth-fixed and
// g_w the plumb gravity incl. centrifugal, i.e. normal gravity).
struct ImuReading {
  Eigen::Vector3d f_b = Eigen::Vector3d::Zero();  // m/s^2
  Eigen::Vector3d w_b = Eigen::Vector3d::Zero();  // rad/s
};
ImuReading idealImu(const Kinematics& k, const Eigen::Vector3d& g_w,
                    const Eigen::Vector3d& w_ie_w = Eigen::Vector3d::Zero());

class Trajectory {
 public:
  explicit Trajectory(const TrajectoryOptions& options);

  Kinematics at(double t_s) const;
  // Position after travelling arc length s_m (s_m >= 0 in practice).
  Eigen::Vector3d positionAtArc(double s_m) const;
  const TrajectoryOptions& options() const { return options_; }
  // Arc length of one figure-eight period (0 for other motions), m.
  double figureEightPeriod_m() const { return eight_period_m_; }

  // The schedules (for tests): v(t), κ(s) = dψ/ds, γ(s).
  const SmoothProfile& speedProfile() const { return speed_; }
  const SmoothProfile& curvatureProfile() const { return curvature_; }
  const SmoothProfile& gradeProfile() const { return grade_; }

 private:
  void buildUrban();
  void buildFigureEight();
  Eigen::Vector3d direction(double s_m) const;
  Eigen::Vector3d integrateDirection(double s0_m, double s1_m) const;  // ∫_{s0}^{s1} d ds, one GL5 cell

  TrajectoryOptions options_;
  SmoothProfile speed_{0.0};      // m/s over t, s
  SmoothProfile curvature_{0.0};  // rad/m over s, m
  SmoothProfile grade_{0.0};      // rad over s, m
  double eight_period_m_ = 0.0;
  std::vector<Eigen::Vector3d> p_cells_;  // p at s = k * kCell_m
  static constexpr double kCell_m = 0.5;
};

}  // namespace rtfgo::sim

#include "sim/trajectory.h"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace rtfgo::sim {

namespace {

constexpr double kDegToRad = M_PI / 180.0;
constexpr double kUrbanLatAccel_mps2 = 2.5;  // design lateral accel of urban 90° turns
constexpr double kRampPerRadius = 0.4;       // curvature ramp (clothoid-like) length / radius

// 5-point Gauss-Legendre on [-1, 1] (exact for polynomials of degree 9).
constexpr double kGlNode[5] = {-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831, 0.9061798459386640};
constexpr double kGlWeight[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889, 0.4786286704993665,
                                 0.2369268850561891};

// Appends a turn by angle_rad (left > 0) of radius radius_m starting at arc
// length s_start_m (or at the end of the previous segment if later):
// curvature ramps 0 -> ±1/R over L_r, holds over L_h, ramps back over L_r.
// ∫κ ds = κ0 (L_h + L_r) = angle  =>  L_h = |angle| R - L_r.
void appendTurn(SmoothProfile* kappa, double s_start_m, double angle_rad, double radius_m) {
  const double ramp_m = kRampPerRadius * radius_m;
  const double hold_m = std::abs(angle_rad) * radius_m - ramp_m;
  assert(hold_m >= 0.0);
  const double k0 = std::copysign(1.0 / radius_m, angle_rad);
  kappa->holdUntil(s_start_m).ramp(ramp_m, k0);
  if (hold_m > 0.0) kappa->hold(hold_m);
  kappa->ramp(ramp_m, 0.0);
}

// Appends a hill (up, level-off, down, level-off, flat) of peak grade
// grade_rad; antisymmetric about the middle of the down ramp => net height 0.
void appendHill(SmoothProfile* grade, double s_start_m, double grade_rad, double unit_m) {
  grade->holdUntil(s_start_m)
      .ramp(unit_m, grade_rad)
      .hold(2.0 * unit_m)
      .ramp(2.0 * unit_m, -grade_rad)
      .hold(2.0 * unit_m)
      .ramp(unit_m, 0.0);
}

}  // namespace

const char* toString(Motion motion) {
  switch (motion) {
    case Motion::kStatic: return "static";
    case Motion::kStraight: return "straight";
    case Motion::kCircle: return "circle";
    case Motion::kFigureEight: return "figure-eight";
    case Motion::kUrbanDrive: return "urban-drive";
  }
  return "unknown";
}

ImuReading idealImu(const Kinematics& k, const Eigen::Vector3d& g_w, const Eigen::Vector3d& w_ie_w) {
  ImuReading r;
  r.f_b = k.R_w_b.transpose() * (k.a_w - g_w + 2.0 * w_ie_w.cross(k.v_w));
  r.w_b = k.w_b + k.R_w_b.transpose() * w_ie_w;
  return r;
}

Trajectory::Trajectory(const TrajectoryOptions& options) : options_(options) {
  const double V = options_.speed_mps;
  const double R = options_.turn_radius_m;
  switch (options_.motion) {
    case Motion::kStatic:
      grade_ = SmoothProfile(2.0 * kDegToRad);  // parked on a 2° slope
      break;
    case Motion::kStraight: speed_ = SmoothProfile(V); break;
    case Motion::kCircle:
      speed_ = SmoothProfile(V);
      curvature_ = SmoothProfile(1.0 / R);
      break;
    case Motion::kFigureEight:
      speed_ = SmoothProfile(V);
      buildFigureEight();
      break;
    case Motion::kUrbanDrive: buildUrban(); break;
  }
  // Tabulate p(s) on cells up to the distance reached at duration_s.
  const double s_max = std::max(0.0, speed_.integral(options_.duration_s));
  const auto n = static_cast<std::size_t>(std::ceil(s_max / kCell_m)) + 2;
  p_cells_.assign(1, Eigen::Vector3d::Zero());
  p_cells_.reserve(n);
  for (std::size_t k = 0; k + 1 < n; ++k) {
    const double s0 = static_cast<double>(k) * kCell_m;
    p_cells_.push_back(p_cells_.back() + integrateDirection(s0, s0 + kCell_m));
  }
}

void Trajectory::buildUrban() {
  const double V = options_.speed_mps;
  // Speed over time (sums to kUrbanCycle_s = 120 s); see the timeline in the header.
  speed_ = SmoothProfile(0.0);
  speed_.hold(5.0)
      .ramp(8.0, V)
      .hold(17.0)
      .ramp(6.0, 1.25 * V)
      .hold(8.0)
      .ramp(6.0, V)
      .hold(10.0)
      .ramp(6.0, 0.0)
      .hold(10.0)
      .ramp(8.0, V)
      .hold(30.0)
      .ramp(6.0, 0.0);
  assert(std::abs(speed_.end() - kUrbanCycle_s) < 1e-9);
  speed_.makePeriodic();
  const auto s_at = [this](double t_s) { return speed_.integral(t_s); };

  const double R = std::max(5.0, V * V / kUrbanLatAccel_mps2);
  curvature_ = SmoothProfile(0.0);
  appendTurn(&curvature_, s_at(16.0), 90.0 * kDegToRad, R);
  appendTurn(&curvature_, s_at(33.0), 30.0 * kDegToRad, 3.0 * R);
  appendTurn(&curvature_, s_at(51.0), -90.0 * kDegToRad, R);
  appendTurn(&curvature_, s_at(86.0), -90.0 * kDegToRad, R);
  appendTurn(&curvature_, s_at(100.0), 90.0 * kDegToRad, R);
  curvature_.holdUntil(s_at(kUrbanCycle_s));
  curvature_.makePeriodic();

  const double q = V / 8.0;  // hill lengths scale with speed (same durations)
  grade_ = SmoothProfile(0.0);
  appendHill(&grade_, s_at(22.0), 2.5 * kDegToRad, 40.0 * q);
  appendHill(&grade_, s_at(88.0), 1.5 * kDegToRad, 20.0 * q);
  grade_.holdUntil(s_at(kUrbanCycle_s));
  grade_.makePeriodic();
}

void Trajectory::buildFigureEight() {
  // One period: straight L/2, left loop Θ, straight L, right loop Θ, straight L/2,
  // Θ = 270° (the straights cross at 90°). The second half is the mirror image
  // of the first about the axis a at ψ0 + Θ/2, so the period closes iff the
  // first half's displacement is ⟂ a: L cos(Θ/2) + c = 0, where c is the loop's
  // displacement along its bisector (symmetric κ profile => no other component).
  // Pure arcs give c = 2R sin(Θ/2), L = 2R; with the curvature ramps c is
  // integrated numerically here.
  const double R = options_.turn_radius_m;
  const double theta = 270.0 * kDegToRad;
  SmoothProfile loop(0.0);
  appendTurn(&loop, 0.0, theta, R);
  double c = 0.0;
  const double loop_m = loop.end();
  const int cells = static_cast<int>(std::ceil(loop_m / kCell_m));
  const double h = loop_m / cells;
  for (int i = 0; i < cells; ++i) {
    for (int j = 0; j < 5; ++j) {
      const double s = (i + 0.5 + 0.5 * kGlNode[j]) * h;
      c += 0.5 * h * kGlWeight[j] * std::cos(loop.integral(s) - 0.5 * theta);
    }
  }
  const double L = -c / std::cos(0.5 * theta);
  assert(L > 0.0);
  curvature_ = SmoothProfile(0.0);
  curvature_.hold(0.5 * L);
  appendTurn(&curvature_, curvature_.end(), theta, R);
  curvature_.hold(L);
  appendTurn(&curvature_, curvature_.end(), -theta, R);
  curvature_.hold(0.5 * L);
  curvature_.makePeriodic();
  eight_period_m_ = curvature_.end();
}

Eigen::Vector3d Trajectory::direction(double s_m) const {
  const double psi = options_.yaw0_rad + curvature_.integral(s_m);
  const double gamma = grade_.value(s_m);
  return {std::cos(gamma) * std::cos(psi), std::cos(gamma) * std::sin(psi), std::sin(gamma)};
}

Eigen::Vector3d Trajectory::integrateDirection(double s0_m, double s1_m) const {
  const double half = 0.5 * (s1_m - s0_m), mid = 0.5 * (s1_m + s0_m);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int j = 0; j < 5; ++j) sum += kGlWeight[j] * direction(mid + half * kGlNode[j]);
  return half * sum;
}

Eigen::Vector3d Trajectory::positionAtArc(double s_m) const {
  if (s_m == 0.0) return p_cells_.front();
  const double last_s = static_cast<double>(p_cells_.size() - 1) * kCell_m;
  double from = 0.0;
  Eigen::Vector3d p = p_cells_.front();
  if (s_m > 0.0) {
    const double k = std::floor(std::min(s_m, last_s) / kCell_m);
    p = p_cells_[static_cast<std::size_t>(k)];
    from = k * kCell_m;
  }
  // Remaining span (beyond the table, or s < 0) in cells of at most kCell_m.
  while (std::abs(s_m - from) > kCell_m) {
    const double to = from + std::copysign(kCell_m, s_m - from);
    p += integrateDirection(from, to);
    from = to;
  }
  return p + integrateDirection(from, s_m);
}

Kinematics Trajectory::at(double t_s) const {
  Kinematics k;
  k.t_s = t_s;
  const SmoothProfile::Sample sp = speed_.at(t_s);
  const double v = sp.y, v_dot = sp.dy;
  k.s_m = sp.int_y;
  k.speed_mps = v;
  const SmoothProfile::Sample kp = curvature_.at(k.s_m);
  const SmoothProfile::Sample gp = grade_.at(k.s_m);
  const double kappa = kp.y, kappa_s = kp.dy;  // κ, dκ/ds
  const double psi = options_.yaw0_rad + kp.int_y;
  const double gamma = gp.y;
  const double c = options_.roll_per_lat_accel;
  const double phi = c * v * v * kappa;
  // Time derivatives by the chain rule through s(t) (ṡ = v).
  const double psi_dot = kappa * v;
  const double gamma_dot = gp.dy * v;
  const double phi_dot = c * (2.0 * v * v_dot * kappa + v * v * v * kappa_s);
  k.yaw_rad = psi;
  k.pitch_rad = gamma;
  k.roll_rad = phi;

  const double cg = std::cos(gamma), sg = std::sin(gamma), cp = std::cos(psi), sp_ = std::sin(psi);
  const Eigen::Vector3d d(cg * cp, cg * sp_, sg);
  const Eigen::Vector3d d_psi(-cg * sp_, cg * cp, 0.0);    // ∂d/∂ψ
  const Eigen::Vector3d d_gamma(-sg * cp, -sg * sp_, cg);  // ∂d/∂γ
  k.p_w_b = positionAtArc(k.s_m);
  k.v_w = v * d;
  k.a_w = v_dot * d + v * (psi_dot * d_psi + gamma_dot * d_gamma);

  const Eigen::AngleAxisd Rz(psi, Eigen::Vector3d::UnitZ());
  const Eigen::AngleAxisd Ry(-gamma, Eigen::Vector3d::UnitY());
  const Eigen::AngleAxisd Rx(phi, Eigen::Vector3d::UnitX());
  k.q_w_b = (Eigen::Quaterniond(Rz) * Eigen::Quaterniond(Ry) * Eigen::Quaterniond(Rx)).normalized();
  k.R_w_b = k.q_w_b.toRotationMatrix();
  const Eigen::Matrix3d Ry_m = Ry.toRotationMatrix(), Rx_m = Rx.toRotationMatrix();
  k.w_b = Rx_m.transpose() *
              (Ry_m.transpose() * (psi_dot * Eigen::Vector3d::UnitZ()) - gamma_dot * Eigen::Vector3d::UnitY()) +
          phi_dot * Eigen::Vector3d::UnitX();
  return k;
}

}  // namespace rtfgo::sim

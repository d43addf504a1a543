// IMU preintegration, Forster et al. 2017 T-RO ([F]) sections V-VI, app. A-B.
// See preintegration.h for the discretization and the state order.
#include "estimator/preintegration.h"

#include <Eigen/LU>
#include <cassert>
#include <cmath>

#include "estimator/math/so3.h"

namespace rtfgo {
namespace {

// K X for K = hat(k): column j is k × X.col(j) (18 multiplies, not 27).
inline Eigen::Matrix3d hatTimes(const Eigen::Vector3d& k, const Eigen::Matrix3d& X) {
  Eigen::Matrix3d Y;
  Y.col(0) = k.cross(X.col(0));
  Y.col(1) = k.cross(X.col(1));
  Y.col(2) = k.cross(X.col(2));
  return Y;
}

// X K for K = hat(k): row i is X.row(i) × k.
inline Eigen::Matrix3d timesHat(const Eigen::Matrix3d& X, const Eigen::Vector3d& k) {
  Eigen::Matrix3d Y;
  Y.row(0) = X.row(0).cross(k.transpose());
  Y.row(1) = X.row(1).cross(k.transpose());
  Y.row(2) = X.row(2).cross(k.transpose());
  return Y;
}

}  // namespace

Preintegration::Preintegration(const Eigen::Vector3d& b_a_lin, const Eigen::Vector3d& b_g_lin,
                               const ImuNoise& noise)
    : b_a_lin_(b_a_lin), b_g_lin_(b_g_lin), noise_(noise) {
  var_a_ = noise.accel_white_mps2_sqrthz * noise.accel_white_mps2_sqrthz;
  var_g_ = noise.gyro_white_radps_sqrthz * noise.gyro_white_radps_sqrthz;
  resetDeltas();
}

void Preintegration::setEarthRate(const Eigen::Vector3d& w_ie_i_radps) {
  w_ie_i_ = w_ie_i_radps;
  earth_rate_ = !w_ie_i_.isZero(0.0);
}

void Preintegration::resetDeltas() {
  dt_s_ = 0.0;
  dR_.setIdentity();
  dV_.setZero();
  dP_.setZero();
  cov_.setZero();
  L_.setZero();
  J_v_ba_.setZero();
  J_v_bg_.setZero();
  J_p_ba_.setZero();
  J_p_bg_.setZero();
}

void Preintegration::integrate(double dt_s, const Eigen::Vector3d& f_b, const Eigen::Vector3d& w_b) {
  const bool finite = std::isfinite(dt_s) && f_b.allFinite() && w_b.allFinite();
  assert(dt_s > 0.0 && finite);
  if (!(dt_s > 0.0) || !finite) return;
  samples_.push_back(Sample{dt_s, f_b, w_b});
  step(dt_s, f_b, w_b);
}

void Preintegration::reintegrate(const Eigen::Vector3d& b_a_lin, const Eigen::Vector3d& b_g_lin) {
  b_a_lin_ = b_a_lin;
  b_g_lin_ = b_g_lin;
  resetDeltas();
  for (const Sample& s : samples_) step(s.dt_s, s.f_b, s.w_b);
}

void Preintegration::append(const Preintegration& other) {
  if (&other == this) {  // self-append: copy first, the loop would grow the vector it reads
    const Preintegration copy = other;
    append(copy);
    return;
  }
  for (const Sample& s : other.samples_) {
    samples_.push_back(s);
    step(s.dt_s, s.f_b, s.w_b);
  }
}

// One interval k -> k+1. All right-hand sides use the values at k.
//
// Internally the rotation error and the gyro-bias Jacobian of the rotation
// are kept in the i-frame ("left" form): δφ = ΔR δθ and L = ΔR J_R_bg
// (ΔR Exp(δθ) = Exp(ΔR δθ) ΔR). Then every A-matrix block of [F] eq. 62 is an
// identity or a multiple of hat(ΔR a), and no rotation transport is needed
// per sample; covariance() and J_R_bg() convert back to the body ("right")
// form of [F]. Derivation from [F] eqs. 59-62 with ΔR hat(a) ΔRᵀ = hat(ΔR a):
//   δφ' = δφ + ΔR_{k+1} Jr dt η_g
//   δv' = δv − dt hat(ã) δφ + ΔR dt η_a,                     ã = ΔR_k a_k
//   δp' = δp + dt δv − ½dt² hat(ã) δφ + ½ ΔR dt² η_a
void Preintegration::step(double dt, const Eigen::Vector3d& f_b, const Eigen::Vector3d& w_b) {
  using Eigen::Matrix3d;
  using Eigen::Vector3d;
  const Vector3d a = f_b - b_a_lin_;          // bias-corrected specific force
  // Bias-corrected rotation increment against the Earth-fixed world (the Earth rate
  // in the body frame of sample k is ΔR_kᵀ w_ie_i).
  const Vector3d phi =
      (earth_rate_ ? Vector3d(w_b - b_g_lin_ - dR_.transpose() * w_ie_i_) : Vector3d(w_b - b_g_lin_)) * dt;
  const double dt2 = dt * dt, half_dt2 = 0.5 * dt2;

  // Exp(φ) = I + A W + B W², Jr(φ) = I − B W + C W² ([F] eqs. 3, 8), W = hat(φ).
  // Per-sample angles are small (|w| dt ~ 1e-3): below θ = 1e-2 Taylor series
  // replace the trig calls (dropped terms < θ⁶/5040 ~ 2e-16 relative).
  const double t2 = phi.squaredNorm();
  double A, B, C;
  if (t2 < 1e-4) {
    const double t4 = t2 * t2;
    A = 1.0 - t2 / 6.0 + t4 / 120.0;
    B = 0.5 - t2 / 24.0 + t4 / 720.0;
    C = 1.0 / 6.0 - t2 / 120.0 + t4 / 5040.0;
  } else {
    const double t = std::sqrt(t2);
    A = std::sin(t) / t;
    B = (1.0 - std::cos(t)) / t2;
    C = (1.0 - A) / t2;
  }

  const Vector3d at = dR_ * a;  // ã = ΔR a (i-frame specific force)

  // --- Covariance Σ' = A Σ Aᵀ + B Ση Bᵀ, A = [I, −½dt² K, dt I; 0, I, 0; 0, −dt K, I],
  // K = hat(ã). Block-wise: G_c = K Σ_θc, M = A Σ, H_r = M_rθ K: 6 skew products
  // (18 multiplies each) instead of two 9x9 products.
  // Σ is stored full (both triangles), so the transposed blocks are read directly.
  const Matrix3d Spp = cov_.block<3, 3>(0, 0), Spt = cov_.block<3, 3>(0, 3),
                 Spv = cov_.block<3, 3>(0, 6), Stp = cov_.block<3, 3>(3, 0),
                 Stt = cov_.block<3, 3>(3, 3), Stv = cov_.block<3, 3>(3, 6),
                 Svp = cov_.block<3, 3>(6, 0), Svt = cov_.block<3, 3>(6, 3),
                 Svv = cov_.block<3, 3>(6, 6);
  const Matrix3d Gp = hatTimes(at, Stp), Gt = hatTimes(at, Stt), Gv = hatTimes(at, Stv);
  const Matrix3d Mpp = Spp - half_dt2 * Gp + dt * Svp;
  const Matrix3d Mpt = Spt - half_dt2 * Gt + dt * Svt;
  const Matrix3d Mpv = Spv - half_dt2 * Gv + dt * Svv;
  const Matrix3d Mvt = Svt - dt * Gt;
  const Matrix3d Mvv = Svv - dt * Gv;
  const Matrix3d Hp = timesHat(Mpt, at), Ht = timesHat(Stt, at), Hv = timesHat(Mvt, at);
  // N_rp = M_rp + ½dt² H_r + dt M_rv, N_rθ = M_rθ, N_rv = dt H_r + M_rv.
  Matrix3d Npp = Mpp + half_dt2 * Hp + dt * Mpv;
  Matrix3d Npv = dt * Hp + Mpv;
  const Matrix3d Ntv = dt * Ht + Stv;
  Matrix3d Nvv = dt * Hv + Mvv;
  Matrix3d Ntt = Stt;
  // Noise ([F] eq. 63, σ_d² = σ²/dt). Accel noise is isotropic, so ΔR (·) ΔRᵀ
  // drops out; gyro: ΔR Jr Jrᵀ ΔRᵀ dt² σ_g²/dt with
  // Jr Jrᵀ = I + (2C − B² − θ²C²) W² (W³ = −θ² W) and ΔR W² ΔRᵀ = ψψᵀ − θ² I, ψ = ΔR φ.
  const double qa = var_a_ * dt, qg = var_g_ * dt;
  Npp.diagonal().array() += 0.25 * qa * dt2;
  Npv.diagonal().array() += 0.5 * qa * dt;
  Nvv.diagonal().array() += qa;
  const Vector3d psi = dR_ * phi;
  const double cj = qg * (2.0 * C - B * B - t2 * C * C);
  Ntt.noalias() += cj * (psi * psi.transpose());
  Ntt.diagonal().array() += qg - cj * t2;

  cov_.block<3, 3>(0, 0) = Npp;
  cov_.block<3, 3>(0, 3) = Mpt;
  cov_.block<3, 3>(3, 0) = Mpt.transpose();
  cov_.block<3, 3>(0, 6) = Npv;
  cov_.block<3, 3>(6, 0) = Npv.transpose();
  cov_.block<3, 3>(3, 3) = Ntt;
  cov_.block<3, 3>(3, 6) = Ntv;
  cov_.block<3, 3>(6, 3) = Ntv.transpose();
  cov_.block<3, 3>(6, 6) = Nvv;

  // --- Bias Jacobians ([F] appendix B, eqs. 69-70) with L = ΔR J_R_bg and
  // ΔR hat(a) J_R_bg = hat(ã) L:
  //   J_p_ba' = J_p_ba + J_v_ba dt − ½ ΔR dt²,  J_p_bg' = J_p_bg + J_v_bg dt − ½dt² hat(ã) L
  //   J_v_ba' = J_v_ba − ΔR dt,                 J_v_bg' = J_v_bg − dt hat(ã) L
  //   J_R_bg' = ΔR_{k,k+1}ᵀ J_R_bg − Jr dt  ⇔  L' = L − dt ΔR_k Exp(φ) Jr(φ) = L − dt ΔR_k Jrᵀ(φ)
  const Matrix3d KL = hatTimes(at, L_);
  J_p_ba_ += dt * J_v_ba_ - half_dt2 * dR_;
  J_p_bg_ += dt * J_v_bg_ - half_dt2 * KL;
  J_v_ba_ -= dt * dR_;
  J_v_bg_ -= dt * KL;
  // ΔR W and ΔR W² (rows × φ) give both ΔR Exp(φ) and ΔR Jrᵀ(φ) = ΔR (I + B W + C W²).
  const Matrix3d RW = timesHat(dR_, phi);
  const Matrix3d RW2 = timesHat(RW, phi);
  L_ -= dt * (dR_ + B * RW + C * RW2);

  // --- Deltas ([F] eq. 35, Euler with the start-of-interval rotation).
  dP_ += dt * dV_ + half_dt2 * at;
  dV_ += dt * at;
  dR_ += A * RW + B * RW2;  // ΔR_{k+1} = ΔR_k Exp(φ)
  dt_s_ += dt;
}

Preintegration::Matrix9d Preintegration::covariance() const {
  // Right form: δθ = ΔRᵀ δφ, i.e. Σ = T Σ_L Tᵀ with T = diag(I, ΔRᵀ, I).
  Matrix9d P = cov_;
  const Eigen::Matrix3d Rt = dR_.transpose();
  P.block<3, 3>(0, 3) = cov_.block<3, 3>(0, 3) * dR_;
  P.block<3, 3>(3, 0) = P.block<3, 3>(0, 3).transpose();
  P.block<3, 3>(3, 3) = Rt * cov_.block<3, 3>(3, 3) * dR_;
  P.block<3, 3>(3, 6) = Rt * cov_.block<3, 3>(3, 6);
  P.block<3, 3>(6, 3) = P.block<3, 3>(3, 6).transpose();
  return P;
}

Eigen::Matrix3d Preintegration::J_R_bg() const { return dR_.transpose() * L_; }

Eigen::Matrix3d Preintegration::correctedDR(const Eigen::Vector3d& b_g) const {
  // ΔR Exp(J_R_bg δb) = Exp(L δb) ΔR with L = ΔR J_R_bg.
  return so3::exp(L_ * (b_g - b_g_lin_)) * dR_;
}

Eigen::Vector3d Preintegration::correctedDV(const Eigen::Vector3d& b_a,
                                            const Eigen::Vector3d& b_g) const {
  return dV_ + J_v_ba_ * (b_a - b_a_lin_) + J_v_bg_ * (b_g - b_g_lin_);
}

Eigen::Vector3d Preintegration::correctedDP(const Eigen::Vector3d& b_a,
                                            const Eigen::Vector3d& b_g) const {
  return dP_ + J_p_ba_ * (b_a - b_a_lin_) + J_p_bg_ * (b_g - b_g_lin_);
}

// [F] eq. 33: R_j = R_i ΔR, v_j = v_i + g Δt + R_i Δv, p_j = p_i + v_i Δt + ½ g Δt² + R_i Δp.
NavState Preintegration::predict(const NavState& i, const Eigen::Vector3d& g_w, const Eigen::Vector3d& w_ie_w) const {
  const Eigen::Matrix3d R_i = i.q_w_b.normalized().toRotationMatrix();
  const double T = dt_s_;
  NavState j = i;
  j.t_ns = i.t_ns + secondsToNs(T);
  j.q_w_b = Eigen::Quaterniond(R_i * correctedDR(i.b_g)).normalized();
  j.v_w = i.v_w + g_w * T + R_i * correctedDV(i.b_a, i.b_g);
  j.p_w_b = i.p_w_b + i.v_w * T + 0.5 * g_w * T * T + R_i * correctedDP(i.b_a, i.b_g);
  if (w_ie_w.isZero(0.0)) return j;
  // Coriolis with v linear over the interval: (I + T hat(w)) v_j = v_j(no Coriolis) − T w × v_i.
  const Eigen::Matrix3d A = Eigen::Matrix3d::Identity() + T * so3::hat(w_ie_w);
  j.v_w = A.partialPivLu().solve(Eigen::Vector3d(j.v_w - T * w_ie_w.cross(i.v_w)));
  j.p_w_b -= (T * T / 3.0) * w_ie_w.cross(Eigen::Vector3d(2.0 * i.v_w + j.v_w));
  return j;
}

}  // namespace rtfgo

#include "estimator/initializer.h"

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>

namespace rtfgo {
namespace {

// Fixes over this span feed the velocity/heading fit: long enough to average GNSS
// noise (sigma_v ~ sigma_p / 4 m/s at 1 Hz), short enough for a car's heading.
constexpr double kFitWindow_s = 4.0;
constexpr double kBlunderChi2 = 16.27;  // chi^2(3, 0.999), per fix against the fitted line

// Least-squares line fit z(t) = a + b (t - t_ref) over the fixes; returns b and a,
// and the 1-sigma of each horizontal slope component from the fixes' sigmas, m/s.
double fitLine(const std::deque<InitFix>& fixes, TimeNs t_ref, Eigen::Vector3d* v, Eigen::Vector3d* p) {
  double st = 0, stt = 0;
  Eigen::Vector3d sz = Eigen::Vector3d::Zero(), stz = Eigen::Vector3d::Zero();
  const double n = static_cast<double>(fixes.size());
  for (const InitFix& f : fixes) {
    const double t = nsToSeconds(f.t_ns - t_ref);
    st += t;
    stt += t * t;
    sz += f.z_w;
    stz += t * f.z_w;
  }
  const double den = n * stt - st * st;
  *v = den > 1e-9 ? Eigen::Vector3d((n * stz - st * sz) / den) : Eigen::Vector3d::Zero();
  *p = (sz - *v * st) / n;
  // Horizontal noise per axis: the receiver's sigma, unless the track itself is much
  // smoother (receiver errors are mostly slow biases, which do not bias a velocity):
  // then the scatter about the line, floored at 5 % of the reported sigma.
  double var_rep = 0.0, var_fit = 0.0;
  for (const InitFix& f : fixes) {
    var_rep += 0.5 * (f.cov_w_m2(0, 0) + f.cov_w_m2(1, 1));
    const Eigen::Vector3d res = f.z_w - (*p + *v * nsToSeconds(f.t_ns - t_ref));
    var_fit += 0.5 * res.head<2>().squaredNorm();
  }
  var_rep /= n;
  var_fit = fixes.size() > 3 ? var_fit / (n - 2.0) : var_rep;
  const double var_h = std::min(var_rep, std::max(var_fit, 0.05 * 0.05 * var_rep));
  const double sxx = stt - st * st / n;
  return sxx > 1e-9 ? std::sqrt(var_h / sxx) : std::numeric_limits<double>::infinity();
}

// The fix that lies furthest off the line fitted through the others (index into
// fixes), or -1 when every one is within chi^2(3, 0.999) of it. With h the fix's
// leverage in the fit (t − t̄)² / Σ(t − t̄)² + 1/n, its residual r from the fit through
// all fixes gives the leave-one-out residual r / (1 − h), of covariance Σ / (1 − h)
// (the fit's prediction from fixes of similar covariance); the test statistic is thus
// rᵀ Σ⁻¹ r / (1 − h).
int worstBlunder(const std::deque<InitFix>& fixes, TimeNs t_ref, const Eigen::Vector3d& p, const Eigen::Vector3d& v) {
  const double n = static_cast<double>(fixes.size());
  double st = 0.0;
  for (const InitFix& f : fixes) st += nsToSeconds(f.t_ns - t_ref);
  const double t_mean = st / n;
  double sxx = 0.0;
  for (const InitFix& f : fixes) sxx += std::pow(nsToSeconds(f.t_ns - t_ref) - t_mean, 2);
  int worst = -1;
  double worst_chi2 = kBlunderChi2;
  for (std::size_t i = 0; i < fixes.size(); ++i) {
    const InitFix& f = fixes[i];
    const double t = nsToSeconds(f.t_ns - t_ref);
    const double h = 1.0 / n + (sxx > 1e-9 ? (t - t_mean) * (t - t_mean) / sxx : 0.0);
    const Eigen::Vector3d res = f.z_w - (p + v * t);
    const Eigen::LLT<Eigen::Matrix3d> llt(f.cov_w_m2);
    // A fix the line must pass through (h -> 1: two fixes) cannot be tested; nor one
    // whose covariance is unusable, which is refused.
    const double chi2 = llt.info() != Eigen::Success ? std::numeric_limits<double>::infinity()
                        : h < 1.0 - 1e-6                ? res.dot(llt.solve(res)) / (1.0 - h)
                                                        : 0.0;
    if (chi2 > worst_chi2) {
      worst_chi2 = chi2;
      worst = static_cast<int>(i);
    }
  }
  return worst;
}

}  // namespace

void Initializer::observeImu(const ImuBuffer& imu) {
  if (imu.size() < 10) return;
  const TimeNs t = imu.newest();
  if (!imu.isStationary(t, options_.init_static_s, options_.stationary_gyro_radps, options_.stationary_accel_mps2,
                                         options_.imu.gyro_white_radps_sqrthz, options_.imu.accel_white_mps2_sqrthz)) {
    return;
  }
  b_g_pending_sum_ += imu.back().w_b;
  ++b_g_pending_count_;
}

std::optional<InitResult> Initializer::addFix(const InitFix& fix, const ImuBuffer& imu) {
  // Commit the quiet-IMU gyro samples since the previous fix only if the GNSS agrees
  // that the vehicle stood still (constant-velocity motion is quiet for an IMU too).
  if (!fixes_.empty()) {
    const InitFix& prev = fixes_.back();
    const double moved2 = (fix.z_w - prev.z_w).head<2>().squaredNorm();
    const double noise2 = prev.cov_w_m2.topLeftCorner<2, 2>().trace() + fix.cov_w_m2.topLeftCorner<2, 2>().trace();
    const bool still = !(fix.has_velocity && fix.v_w.norm() > 0.2) && moved2 < 9.0 * noise2 + 0.01;
    if (still) {
      b_g_sum_ += b_g_pending_sum_;
      b_g_count_ += b_g_pending_count_;
    }
  }
  b_g_pending_sum_.setZero();
  b_g_pending_count_ = 0;
  fixes_.push_back(fix);
  // Keep the fixes of the last few seconds only.
  const TimeNs window_ns = secondsToNs(std::max(kFitWindow_s, options_.init_min_fixes - 1.0));
  while (!fixes_.empty() && fix.t_ns - fixes_.front().t_ns > window_ns) fixes_.pop_front();
  if (static_cast<int>(fixes_.size()) < options_.init_min_fixes || imu.empty()) return std::nullopt;
  if (imu.newest() < fix.t_ns - secondsToNs(0.1)) return std::nullopt;

  // A consensus of the window's fixes, not all of them: GNSS blunders (SPP: 10 % of
  // the epochs, 50-300 m) would fake a speed and a heading. Each fix must lie on the
  // line fitted through the others (leave-one-out: a blunder at the end of a short
  // window pulls the plain fit's line through itself, its own residual stays small);
  // the worst offender is dropped while at least init_min_fixes remain, and the
  // newest fix must be one of the consensus (the state starts there).
  std::deque<InitFix> used = fixes_;
  Eigen::Vector3d v_w, p_fit;
  double sigma_v = 0.0;
  for (;;) {
    if (static_cast<int>(used.size()) < options_.init_min_fixes) return std::nullopt;
    sigma_v = fitLine(used, fix.t_ns, &v_w, &p_fit);
    const int worst = worstBlunder(used, fix.t_ns, p_fit, v_w);
    if (worst < 0) break;
    if (used[static_cast<std::size_t>(worst)].t_ns == fix.t_ns) return std::nullopt;
    used.erase(used.begin() + worst);
  }
  if (fix.has_velocity) v_w = fix.v_w;
  const double speed = v_w.head<2>().norm();
  // The heading of a slow, noisy track is garbage: ask for twice the fit's noise too.
  if (speed < options_.init_min_speed_mps || (!fix.has_velocity && speed < 2.0 * sigma_v)) return std::nullopt;
  // ... but a quiet IMU cannot veto a track the receiver itself calls unambiguous:
  // a smooth constant-speed drive is quiet too. The track is unambiguous when the
  // speed exceeds 3 sigma of the endpoint-difference velocity from the RECEIVER's
  // covariances (correlated receiver errors fool the fit's residual sigma_v: a
  // parked receiver drifting 1.5 m/s shows sigma_v 0.14 m/s, but < 1 sigma here).
  const InitFix& first = used.front();
  const double span_s = nsToSeconds(fix.t_ns - first.t_ns);
  const double sigma_v_rx =
      std::sqrt(first.cov_w_m2.topLeftCorner<2, 2>().trace() + fix.cov_w_m2.topLeftCorner<2, 2>().trace()) /
      std::max(span_s, 1e-3);
  const bool unambiguous = speed > 3.0 * sigma_v_rx;
  if (!fix.has_velocity && !unambiguous &&
      imu.isStationary(fix.t_ns, std::max(1.0, options_.init_static_s), options_.stationary_gyro_radps,
                       options_.stationary_accel_mps2, options_.imu.gyro_white_radps_sqrthz,
                       options_.imu.accel_white_mps2_sqrthz)) {
    return std::nullopt;
  }

  // Roll/pitch: R_w_b f_b = a_w − g_w (gravity-dominated); a_w from receiver velocity if any.
  Eigen::Vector3d f_b, w_b;
  const TimeNs t0 = fix.t_ns - secondsToNs(options_.init_static_s);
  if (!imu.mean(t0, fix.t_ns, &f_b, &w_b)) return std::nullopt;
  Eigen::Vector3d a_w = Eigen::Vector3d::Zero();
  if (fix.has_velocity && used.size() >= 2 && used[used.size() - 2].has_velocity) {
    const InitFix& prev = used[used.size() - 2];
    const double dt = nsToSeconds(fix.t_ns - prev.t_ns);
    if (dt > 0.05) a_w = (fix.v_w - prev.v_w) / dt;
  }
  const Eigen::Vector3d up_w = (a_w - g_w_).normalized();
  const Eigen::Quaterniond q_tilt = Eigen::Quaterniond::FromTwoVectors(f_b.normalized(), up_w);
  // Yaw: rotate about world z so that the vehicle's forward axis points along v_w.
  const Eigen::Vector3d fwd_b = options_.R_v_b.transpose() * Eigen::Vector3d::UnitX();
  const Eigen::Vector3d fwd_w = q_tilt * fwd_b;
  const double dyaw = std::atan2(v_w.y(), v_w.x()) - std::atan2(fwd_w.y(), fwd_w.x());
  const Eigen::Quaterniond q_w_b = (Eigen::AngleAxisd(dyaw, Eigen::Vector3d::UnitZ()) * q_tilt).normalized();

  InitResult r;
  r.x0.t_ns = fix.t_ns;
  r.x0.q_w_b = q_w_b;
  r.x0.p_w_b = fix.z_w - q_w_b * options_.l_b_ant_m;
  r.x0.v_w = v_w;
  r.x0.b_a.setZero();
  // The static mean is the bias plus the Earth rate seen in the body frame; the
  // preintegration takes the Earth rate out of every sample (earth_model.h).
  r.x0.b_g =
      b_g_count_ > 0 ? Eigen::Vector3d(b_g_sum_ / b_g_count_ - q_w_b.conjugate() * w_ie_w_) : Eigen::Vector3d::Zero();
  r.P0.setZero();
  r.P0.block<3, 3>(0, 0) = fix.cov_w_m2;
  // Tilt from the mean specific force is off by |a|/g while accelerating: 0.05 rad
  // when the receiver velocity corrected for it, 0.15 rad (1.5 m/s^2) otherwise.
  const double tilt_sigma = a_w.squaredNorm() > 0.0 ? 0.05 : 0.15;
  // Attitude sigmas are natural in the world frame (tilt about E/N, yaw about U);
  // the state uses the right (body) perturbation: Σ_b = R_w_bᵀ Σ_w R_w_b.
  Eigen::Matrix3d S_w = Eigen::Matrix3d::Zero();
  // Yaw sigma: at least the direction uncertainty of the fitted velocity.
  const double yaw_sigma = std::max(options_.init_yaw_sigma_rad, fix.has_velocity ? 0.0 : std::atan2(sigma_v, speed));
  S_w.diagonal() << tilt_sigma * tilt_sigma, tilt_sigma * tilt_sigma, yaw_sigma * yaw_sigma;
  const Eigen::Matrix3d R_w_b = q_w_b.toRotationMatrix();
  r.P0.block<3, 3>(3, 3) = R_w_b.transpose() * S_w * R_w_b;
  // Velocity from the line fit: its noise plus ~2 m/s for acceleration over the window.
  const double sv = fix.has_velocity ? 0.3 : std::sqrt(sigma_v * sigma_v + 4.0);
  r.P0.block<3, 3>(6, 6).diagonal().setConstant(sv * sv);
  r.P0.block<3, 3>(9, 9).diagonal().setConstant(options_.imu.accel_bias_prior_mps2 * options_.imu.accel_bias_prior_mps2);
  const double sg = b_g_count_ > 50 ? std::min(options_.imu.gyro_bias_prior_radps, 1e-3) : options_.imu.gyro_bias_prior_radps;
  r.P0.block<3, 3>(12, 12).diagonal().setConstant(sg * sg);
  return r;
}

}  // namespace rtfgo

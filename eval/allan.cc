#include "eval/allan.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace rtfgo::eval {

namespace {

// Overlapping Allan variance of cluster size m from the integrated signal theta
// (IEEE Std 952 Annex C): sigma^2(tau) = sum_k (theta_{k+2m} - 2 theta_{k+m} + theta_k)^2 / (2 tau^2 (N - 2m)).
Eigen::Vector3d adevAt(const std::vector<Eigen::Vector3d>& theta, std::size_t m, double tau_s) {
  const std::size_t n = theta.size() - 1;  // samples
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k + 2 * m <= n; ++k) {
    const Eigen::Vector3d d = theta[k + 2 * m] - 2.0 * theta[k + m] + theta[k];
    sum += d.cwiseProduct(d);
  }
  const double count = static_cast<double>(n + 1 - 2 * m);
  return (sum / (2.0 * tau_s * tau_s * count)).cwiseSqrt();
}

std::vector<AllanPoint> curveOf(const std::vector<Eigen::Vector3d>& y, double dt_s, const AllanOptions& o) {
  std::vector<Eigen::Vector3d> theta(y.size() + 1, Eigen::Vector3d::Zero());
  for (std::size_t k = 0; k < y.size(); ++k) theta[k + 1] = theta[k] + y[k] * dt_s;
  std::vector<AllanPoint> curve;
  const std::size_t m_max = y.size() / static_cast<std::size_t>(std::max(2, o.min_clusters));
  std::size_t last = 0;
  for (int i = 0;; ++i) {
    const auto m = static_cast<std::size_t>(std::floor(std::pow(10.0, static_cast<double>(i) / o.points_per_decade)));
    if (m > m_max) break;
    if (m == last) continue;
    last = m;
    const double tau_s = static_cast<double>(m) * dt_s;
    curve.push_back({tau_s, adevAt(theta, m, tau_s)});
  }
  return curve;
}

// d log(adev) / d log(tau) at point i (central difference where it can).
double slopeAt(const std::vector<AllanPoint>& c, std::size_t i, int axis) {
  const std::size_t a = i == 0 ? 0 : i - 1;
  const std::size_t b = std::min(c.size() - 1, i + 1);
  if (a == b || c[a].adev[axis] <= 0.0 || c[b].adev[axis] <= 0.0) return 0.0;
  return std::log(c[b].adev[axis] / c[a].adev[axis]) / std::log(c[b].tau_s / c[a].tau_s);
}

}  // namespace

AllanCoefficients allanCoefficients(const std::vector<AllanPoint>& curve, int axis) {
  AllanCoefficients k;
  if (curve.empty()) return k;
  std::size_t i_min = 0;
  for (std::size_t i = 1; i < curve.size(); ++i) {
    if (curve[i].adev[axis] < curve[i_min].adev[axis]) i_min = i;
  }
  k.bias_instability = curve[i_min].adev[axis] / 0.664;  // flicker floor: sigma = 0.664 B
  k.tau_floor_s = curve[i_min].tau_s;
  // N and K are the -1/2 and +1/2 asymptotes: the mean of log(adev / tau^slope)
  // over the points whose local slope is that one (within 0.15).
  double log_n = 0.0, log_k = 0.0;
  int n_n = 0, n_k = 0;
  for (std::size_t i = 0; i < curve.size(); ++i) {
    const double s = slopeAt(curve, i, axis);
    const double a = curve[i].adev[axis];
    if (a <= 0.0) continue;
    if (i <= i_min && std::abs(s + 0.5) < 0.15) {
      log_n += std::log(a * std::sqrt(curve[i].tau_s));
      ++n_n;
    }
    if (i >= i_min && std::abs(s - 0.5) < 0.15) {
      log_k += std::log(a * std::sqrt(3.0 / curve[i].tau_s));
      ++n_k;
    }
  }
  // Without a clean -1/2 region the shortest tau is the white noise's (it dominates there).
  k.white = n_n > 0 ? std::exp(log_n / n_n) : curve.front().adev[axis] * std::sqrt(curve.front().tau_s);
  k.random_walk = n_k > 0 ? std::exp(log_k / n_k) : 0.0;
  return k;
}

Result<AllanResult> allanDeviation(const std::vector<ImuSample>& imu, const AllanOptions& options) {
  if (options.points_per_decade < 1 || options.min_clusters < 2) {
    return Status(StatusCode::kInvalidArgument, "allan: points_per_decade >= 1 and min_clusters >= 2");
  }
  if (imu.size() < 100) {
    return Status(StatusCode::kInvalidArgument,
                  "allan: " + std::to_string(imu.size()) + " IMU samples; a static log of >= 100 is needed");
  }
  const double span_s = nsToSeconds(imu.back().t_ns - imu.front().t_ns);
  const double dt_s = span_s / static_cast<double>(imu.size() - 1);
  if (!(dt_s > 0.0)) return Status(StatusCode::kInvalidArgument, "allan: timestamps do not increase");
  for (std::size_t k = 1; k < imu.size(); ++k) {
    const double step_s = nsToSeconds(imu[k].t_ns - imu[k - 1].t_ns);
    if (!(step_s > 0.0) || step_s > 1.5 * dt_s) {
      return Status(StatusCode::kInvalidArgument, "allan: sample " + std::to_string(k) + " is " +
                                                      std::to_string(step_s) + " s after the previous one, the mean " +
                                                      "step is " + std::to_string(dt_s) + " s: a gap");
    }
  }
  std::vector<Eigen::Vector3d> w(imu.size()), f(imu.size());
  for (std::size_t k = 0; k < imu.size(); ++k) {
    w[k] = imu[k].w_b;
    f[k] = imu[k].f_b;
  }
  AllanResult r;
  r.rate_hz = 1.0 / dt_s;
  r.duration_s = span_s;
  r.gyro = curveOf(w, dt_s, options);
  r.accel = curveOf(f, dt_s, options);
  for (int a = 0; a < 3; ++a) {
    r.gyro_coeff[a] = allanCoefficients(r.gyro, a);
    r.accel_coeff[a] = allanCoefficients(r.accel, a);
  }
  return r;
}

}  // namespace rtfgo::eval

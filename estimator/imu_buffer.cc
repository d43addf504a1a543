#include "estimator/imu_buffer.h"

#include <algorithm>
#include <cmath>

namespace rtfgo {
namespace {

ImuSample lerp(const ImuSample& a, const ImuSample& b, TimeNs t_ns) {
  if (b.t_ns == a.t_ns) return a;
  const double u = static_cast<double>(t_ns - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
  ImuSample s;
  s.t_ns = t_ns;
  s.f_b = (1.0 - u) * a.f_b + u * b.f_b;
  s.w_b = (1.0 - u) * a.w_b + u * b.w_b;
  return s;
}

}  // namespace

ImuSample ImuBuffer::at(TimeNs t_ns) const {
  if (samples_.empty()) return ImuSample{t_ns, {}, {}};
  if (t_ns <= samples_.front().t_ns) return ImuSample{t_ns, samples_.front().f_b, samples_.front().w_b};
  if (t_ns >= samples_.back().t_ns) return ImuSample{t_ns, samples_.back().f_b, samples_.back().w_b};
  auto it = std::lower_bound(samples_.begin(), samples_.end(), t_ns,
                             [](const ImuSample& s, TimeNs t) { return s.t_ns < t; });
  return lerp(*(it - 1), *it, t_ns);
}

double ImuBuffer::integrate(TimeNs t0_ns, TimeNs t1_ns, Preintegration* pre) const {
  if (samples_.empty() || t1_ns <= t0_ns) return 0.0;
  // Knots: t0, every sample time strictly inside (t0, t1), t1.
  auto it = std::upper_bound(samples_.begin(), samples_.end(), t0_ns,
                             [](TimeNs t, const ImuSample& s) { return t < s.t_ns; });
  ImuSample prev = at(t0_ns);
  double max_gap_s = 0.0;
  auto step = [&](const ImuSample& next) {
    const double dt_s = nsToSeconds(next.t_ns - prev.t_ns);
    if (dt_s <= 0.0) return;
    max_gap_s = std::max(max_gap_s, dt_s);
    pre->integrate(dt_s, 0.5 * (prev.f_b + next.f_b), 0.5 * (prev.w_b + next.w_b));
    prev = next;
  };
  for (; it != samples_.end() && it->t_ns < t1_ns; ++it) step(*it);
  step(at(t1_ns));
  return max_gap_s;
}

bool ImuBuffer::mean(TimeNs t0_ns, TimeNs t1_ns, Eigen::Vector3d* f_b, Eigen::Vector3d* w_b) const {
  Eigen::Vector3d f = Eigen::Vector3d::Zero(), w = Eigen::Vector3d::Zero();
  int n = 0;
  for (const ImuSample& s : samples_) {
    if (s.t_ns < t0_ns || s.t_ns > t1_ns) continue;
    f += s.f_b;
    w += s.w_b;
    ++n;
  }
  if (n == 0) return false;
  *f_b = f / n;
  *w_b = w / n;
  return true;
}

bool ImuBuffer::isStationary(TimeNs t_ns, double window_s, double gyro_thr_radps, double accel_thr_mps2,
                             double gyro_white_radps_sqrthz, double accel_white_mps2_sqrthz,
                             const Eigen::Vector3d& w_bias_b) const {
  const TimeNs t0 = t_ns - secondsToNs(window_s);
  double sum = 0.0, sum2 = 0.0, sum_w2 = 0.0;
  Eigen::Vector3d sum_w = Eigen::Vector3d::Zero();
  int n = 0;
  TimeNs t_first = t_ns, t_last = t0;
  for (auto it = samples_.rbegin(); it != samples_.rend() && it->t_ns >= t0; ++it) {
    if (it->t_ns > t_ns) continue;
    const double a = it->f_b.norm();
    sum += a;
    sum2 += a * a;
    sum_w2 += it->w_b.squaredNorm();
    sum_w += it->w_b;
    t_first = std::min(t_first, it->t_ns);
    t_last = std::max(t_last, it->t_ns);
    ++n;
  }
  if (n < 5) return false;
  const double mean = sum / n;
  const double var = std::max(0.0, sum2 / n - mean * mean);
  // Discrete white-noise sigma = density * sqrt(rate); the gyro rms sees 3 axes.
  const double rate_hz = t_last > t_first ? (n - 1) / nsToSeconds(t_last - t_first) : 0.0;
  const double gyro_thr = std::max(gyro_thr_radps, 3.0 * std::sqrt(3.0) * gyro_white_radps_sqrthz * std::sqrt(rate_hz));
  const double accel_thr = std::max(accel_thr_mps2, 3.0 * accel_white_mps2_sqrthz * std::sqrt(rate_hz));
  // The rms rate tests the noise; a steady turn is quiet too (rms² = ω² + 3σ², so turns
  // up to ~8 deg/s pass the rms test of a 0.003 rad/s/sqrt(Hz) gyro at 100 Hz), so the
  // mean rate, less the bias estimate, must be small as well: at rest it is the bias
  // error (+ Earth rate), below gyro_thr_radps, with the noise of a mean of n samples.
  const double mean_w_thr = gyro_thr_radps + 3.0 * std::sqrt(3.0) * gyro_white_radps_sqrthz * std::sqrt(rate_hz / n);
  return std::sqrt(sum_w2 / n) < gyro_thr && (sum_w / n - w_bias_b).norm() < mean_w_thr && std::sqrt(var) < accel_thr;
}

double ImuBuffer::horizontalAccel(TimeNs t_ns, double window_s, const Eigen::Quaterniond& q_w_b,
                                  const Eigen::Vector3d& b_a, const Eigen::Vector3d& g_w) const {
  Eigen::Vector3d f_b, w_b;
  if (!mean(t_ns - secondsToNs(window_s), t_ns, &f_b, &w_b)) return -1.0;
  const Eigen::Vector3d a_w = q_w_b * (f_b - b_a) + g_w;
  return a_w.head<2>().norm();
}

void ImuBuffer::dropBefore(TimeNs t_ns) {
  while (samples_.size() > 1 && samples_[1].t_ns <= t_ns) samples_.pop_front();
}

}  // namespace rtfgo

#include "estimator/gnss_noise_scale.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

namespace rtfgo {

void GnssNoiseScale::update(TimeNs t_ns, const Eigen::Vector3d& nu, const Eigen::Matrix3d& HPHt,
                            const Eigen::Matrix3d& Sigma) {
  if (!enabled()) return;
  // Time since the previous sample, capped: after an initialization, a reset or a long
  // outage one fix must not replace λ outright.
  const double dt_s = last_t_ns_ ? std::min(nsToSeconds(t_ns - *last_t_ns_), kMaxPairGap_s) : 1.0;
  last_t_ns_ = t_ns;
  const double alpha = std::clamp(dt_s / options_.gnss_noise_scale_time_s, 0.0, 1.0);

  // Only while the prediction knows at least as much as the fix as it is weighted now
  // (λ Σ): otherwise the innovation is mostly our own error (and, after a restart,
  // correlated by construction).
  if (!(HPHt.trace() < scale() * Sigma.trace())) return;
  // Lag-1 correlation of the whitened innovation sequence.
  const Eigen::LLT<Eigen::Matrix3d> llt(HPHt + Sigma);
  if (llt.info() == Eigen::Success) {
    const Eigen::Vector3d u = llt.matrixL().solve(nu);
    if (u.allFinite()) {
      const double gap_s = u_prev_t_ns_ ? nsToSeconds(t_ns - *u_prev_t_ns_) : kMaxPairGap_s + 1.0;
      if (gap_s > 0.0 && gap_s <= kMaxPairGap_s) {
        lag1_ += alpha * (u.dot(u_prev_) - lag1_);
        power_ += alpha * (u.squaredNorm() - power_);
      }
      u_prev_ = u;
      u_prev_t_ns_ = t_ns;
    }
  }

  // Variance component.
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(Sigma);
  if (ldlt.info() != Eigen::Success) return;
  const double sample = (nu.dot(ldlt.solve(nu)) - ldlt.solve(HPHt).trace()) / 3.0;
  if (!std::isfinite(sample)) return;
  lambda_ += alpha * (std::min(sample, kMaxSampleRatio * lambda_) - lambda_);
  lambda_ = std::min(std::max(lambda_, 1e-3), std::max(1.0, options_.gnss_noise_scale_max));
}

double GnssNoiseScale::correlation() const {
  if (!(power_ > 0.0)) return 0.0;
  return std::min(std::max(lag1_ / power_, 0.0), kMaxCorrelation);
}

void GnssNoiseScale::restart(double lambda) {
  if (std::isfinite(lambda)) lambda_ = std::max(1.0, lambda);
  lag1_ = 0.0;
  power_ = 3.0;
  u_prev_t_ns_.reset();
}

double GnssNoiseScale::scale() const {
  if (!enabled()) return 1.0;
  const double rho = options_.gnss_noise_scale_correlation ? correlation() : 0.0;
  const double inflation = (1.0 + rho) / (1.0 - rho);
  const double s = 1.0 + std::max(0.0, lambda_ - 1.0) * inflation;
  return std::max(1.0, std::min(s, options_.gnss_noise_scale_max));
}

}  // namespace rtfgo

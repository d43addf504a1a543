#include "estimator/satellite_noise_scale.h"

#include <algorithm>
#include <cmath>

#include "estimator/factors/pseudorange_factor.h"

namespace rtfgo {

void SatelliteNoiseScale::update(TimeNs t_ns, const std::vector<gnss::SatelliteId>& sats, const Eigen::VectorXd& e,
                                 const Eigen::MatrixXd& H, const Eigen::VectorXd& inv_sigma,
                                 const std::vector<int>& groups, const Eigen::MatrixXd& P) {
  if (!enabled() || e.size() == 0) return;
  const Eigen::MatrixXd Q2 = clockNullSpace(groups, inv_sigma);
  const double dof = static_cast<double>(Q2.cols());
  if (dof < 1.0) return;
  const double gap_s = last_t_ns_ ? nsToSeconds(t_ns - *last_t_ns_) : kMaxPairGap_s + 1.0;
  const double alpha = std::clamp(std::min(gap_s, kMaxPairGap_s) / options_.gnss_noise_scale_time_s, 0.0, 1.0);
  const Eigen::MatrixXd M = Q2 * Q2.transpose();
  const Eigen::MatrixXd MHPHtM = M * H * P * H.transpose() * M;
  const double predicted = MHPHtM.trace();
  const Eigen::VectorXd r = M * e;
  // Per-satellite normalised innovations and their lag-1 pairs.
  const Eigen::MatrixXd C = MHPHtM + M;
  std::map<gnss::SatelliteId, double> u_now;
  double pair_sum = 0.0, power_sum = 0.0;
  int pairs = 0;
  for (std::size_t i = 0; i < sats.size(); ++i) {
    const Eigen::Index k = static_cast<Eigen::Index>(i);
    if (!(C(k, k) > 1e-12)) continue;
    const double u = r(k) / std::sqrt(C(k, k));
    u_now[sats[i]] = u;
    const auto prev = u_prev_.find(sats[i]);
    if (gap_s <= kMaxPairGap_s && prev != u_prev_.end()) {
      pair_sum += u * prev->second;
      power_sum += u * u;
      ++pairs;
    }
  }
  if (pairs > 0) {
    lag1_ += alpha * (pair_sum / pairs - lag1_);
    power_ += alpha * (power_sum / pairs - power_);
  }
  u_prev_ = std::move(u_now);
  last_t_ns_ = t_ns;
  // Variance component, only while the prediction is at least as sure as the rows.
  if (!(predicted < scale() * dof)) return;
  const double sample = (r.squaredNorm() - predicted) / dof;
  if (!std::isfinite(sample)) return;
  lambda_ += alpha * (std::min(sample, kMaxSampleRatio * lambda_) - lambda_);
  lambda_ = std::min(std::max(lambda_, 1e-3), std::max(1.0, options_.gnss_noise_scale_max));
}

double SatelliteNoiseScale::correlation() const {
  if (!(power_ > 0.0)) return 0.0;
  return std::min(std::max(lag1_ / power_, 0.0), kMaxCorrelation);
}

double SatelliteNoiseScale::scale() const {
  if (!enabled()) return 1.0;
  const double rho = options_.gnss_noise_scale_correlation ? correlation() : 0.0;
  const double s = 1.0 + std::max(0.0, lambda_ - 1.0) * (1.0 + rho) / (1.0 - rho);
  return std::max(1.0, std::min(s, options_.gnss_noise_scale_max));
}

}  // namespace rtfgo

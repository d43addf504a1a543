// SatelliteNoiseScale: the tightly coupled counterpart of GnssNoiseScale
// (gnss_noise_scale.h): how much an epoch's satellite σ (RTKLIB's error model:
// ~0.3 m at zenith, made for open sky) understate the urban errors, learnt online
// from the innovations, so the covariance out covers the error.
//
// Variance component. With e the whitened innovations of the satellites kept by the
// screen (satellite_screen.h, at σ as configured), M the projection that removes the
// clocks and H P Hᵀ the prediction's share, a true covariance λ I gives
//     E[|M e|²] = tr(M H P Hᵀ M) + λ tr(M)   =>   λ_k = (|M e|² − tr(M H P Hᵀ M)) / tr(M),
// exponentially averaged over gnss_noise_scale_time_s, each sample clipped at
// kMaxSampleRatio × λ, taken only while the prediction is at least as sure as the
// satellites as weighted now.
//
// Time correlation (gnss_noise_scale_correlation). Multipath and NLOS errors of a
// satellite persist over seconds; ρ is the exponential-mean lag-1 autocorrelation of
// each satellite's normalised clock-free innovation (pairs of the same satellite in
// consecutive epochs), and the excess variance (λ − 1) is inflated by (1 + ρ)/(1 − ρ),
// as for fixes. scale() = 1 + max(0, λ − 1)·(1 + ρ)/(1 − ρ), at most
// gnss_noise_scale_max, multiplies the configured variances.
#pragma once

#include <Eigen/Core>
#include <map>
#include <optional>
#include <vector>

#include "rtfgo/options.h"
#include "rtfgo/satellite_measurement.h"
#include "rtfgo/time.h"

namespace rtfgo {

class SatelliteNoiseScale {
 public:
  explicit SatelliteNoiseScale(const EstimatorOptions& options) : options_(options) {}
  bool enabled() const { return options_.gnss_noise_scale_time_s > 0.0; }
  // One screened epoch: the kept satellites' ids, their whitened innovations e (at σ as
  // configured), Jacobian H (rows of e w.r.t. the 15-dim state), 1/σ and the clock
  // groups, and the predicted covariance P. No-op when disabled or with no row.
  void update(TimeNs t_ns, const std::vector<gnss::SatelliteId>& sats, const Eigen::VectorXd& e,
              const Eigen::MatrixXd& H, const Eigen::VectorXd& inv_sigma, const std::vector<int>& groups,
              const Eigen::MatrixXd& P);
  double scale() const;  // variance factor, >= 1
  double lambda() const { return lambda_; }
  double correlation() const;

  static constexpr double kMaxSampleRatio = 9.0;
  static constexpr double kMaxCorrelation = 0.95;
  static constexpr double kMaxPairGap_s = 1.5;

 private:
  EstimatorOptions options_;
  double lambda_ = 1.0;
  double lag1_ = 0.0, power_ = 1.0;  // exponential means of u_k u_{k−1} and u_k² over satellites
  std::optional<TimeNs> last_t_ns_;
  std::map<gnss::SatelliteId, double> u_prev_;  // normalised innovation of each satellite at last_t_ns_
};

}  // namespace rtfgo

// GnssNoiseScale: an online estimate of how much a receiver understates its own
// position covariance (a variance-component estimate from the innovations), so that
// a receiver whose 3-5 m sigmas come with 50-500 m errors (the M8T's own solution)
// is down-weighted as a whole instead of being gated fix by fix, re-anchored at and
// followed through its excursions.
//
// Variance component. With ν = z − ĥ(x̂_pred) the innovation of a fix (antenna),
// H P Hᵀ the prediction's share of its covariance and Σ the fix covariance as
// configured (receiver × gnss_cov_scale), a receiver whose true covariance is λ Σ gives
//     E[νᵀ Σ⁻¹ ν] = tr(Σ⁻¹ H P Hᵀ) + 3 λ   =>   λ_k = (νᵀ Σ⁻¹ ν − tr(Σ⁻¹ H P Hᵀ)) / 3,
// one unbiased sample per fix. λ is their exponential mean over
// gnss_noise_scale_time_s (α = Δt / τ per fix); each sample is clipped at
// kMaxSampleRatio × the current λ, so one blunder moves λ by a few per cent while a
// receiver that is consistently far too optimistic grows λ by up to
// (1 + α (kMaxSampleRatio − 1)) per fix. Samples are taken only while the prediction
// is at least as sure as the fix as it is weighted now (tr(HPHᵀ) < scale()·tr(Σ)):
// right after a (re)start the innovation is mostly our own error.
//
// Time correlation (gnss_noise_scale_correlation). A receiver's own filter makes its
// errors slow: N fixes of an AR(1) error with lag-1 correlation ρ carry the
// information of N (1 − ρ)/(1 + ρ) independent ones. ρ is the exponential-mean
// lag-1 autocorrelation of the whitened innovations u = L⁻¹ν (L Lᵀ = HPHᵀ + Σ),
// clamped to [0, kMaxCorrelation]; the EXCESS variance (λ − 1) Σ, the part the
// receiver does not report and whose correlation we measure, is inflated by
// (1 + ρ)/(1 − ρ). A receiver that reports its noise honestly (λ ≤ 1) is unaffected.
//
// scale() = 1 + max(0, λ − 1) · f (f = 1 without the correlation term), at most
// gnss_noise_scale_max: the configured covariance is never shrunk (a consistent
// receiver, the F9P: λ ≈ 0.0-0.3, keeps scale() = 1). The estimate lives as long as
// the estimator (a receiver's character survives a session reset).
#pragma once

#include <Eigen/Core>
#include <optional>

#include "rtfgo/options.h"
#include "rtfgo/time.h"

namespace rtfgo {

class GnssNoiseScale {
 public:
  explicit GnssNoiseScale(const EstimatorOptions& options) : options_(options) {}
  bool enabled() const { return options_.gnss_noise_scale_time_s > 0.0; }
  // One screened fix: nu = innovation (m), HPHt = H P_pred Hᵀ (m²), Sigma = the fix
  // covariance WITHOUT scale() (m²). No-op when disabled.
  void update(TimeNs t_ns, const Eigen::Vector3d& nu, const Eigen::Matrix3d& HPHt, const Eigen::Matrix3d& Sigma);
  // Starts the estimate again at lambda (>= 1), from a source that does not depend on
  // the state (the scatter of a fix consensus, fix_consensus.h): innovations against a
  // drifted state had grown λ, and λ had let the state drift further.
  void restart(double lambda);
  // The factor applied to the configured fix covariance, >= 1.
  double scale() const;
  double lambda() const { return lambda_; }          // variance component (unclamped below 1)
  double correlation() const;                         // ρ in [0, kMaxCorrelation]

  static constexpr double kMaxSampleRatio = 9.0;      // per-fix sample clip, × current λ
  static constexpr double kMaxCorrelation = 0.95;     // ρ clamp: inflation at most 39×
  static constexpr double kMaxPairGap_s = 1.5;        // fixes further apart give no lag-1 pair

 private:
  EstimatorOptions options_;
  double lambda_ = 1.0;
  double lag1_ = 0.0;   // exponential mean of u_k · u_{k-1}
  double power_ = 3.0;  // exponential mean of |u_k|²
  std::optional<TimeNs> last_t_ns_;
  Eigen::Vector3d u_prev_ = Eigen::Vector3d::Zero();  // whitened innovation of the last sampled fix
  std::optional<TimeNs> u_prev_t_ns_;
};

}  // namespace rtfgo

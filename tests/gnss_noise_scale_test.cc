// GnssNoiseScale: the online variance-component estimate of the receiver covariance
// and its time-correlation inflation (estimator/gnss_noise_scale.h).
#include "estimator/gnss_noise_scale.h"

#include <gtest/gtest.h>

#include <random>

namespace rtfgo {
namespace {

EstimatorOptions scaleOptions(double tau_s = 10.0, bool correlation = false) {
  EstimatorOptions o;
  o.gnss_noise_scale_time_s = tau_s;
  o.gnss_noise_scale_max = 1000.0;
  o.gnss_noise_scale_correlation = correlation;
  return o;
}

const Eigen::Matrix3d kSigma = Eigen::Vector3d(4.0, 4.0, 16.0).asDiagonal();  // 2 m / 4 m
const Eigen::Matrix3d kHPHt = Eigen::Matrix3d::Identity() * 0.25;            // prediction 0.5 m

// Feeds n fixes at 1 Hz whose innovations are drawn from N(0, HPHt + k² Sigma), with an
// AR(1) receiver part of lag-1 correlation rho (0: white).
void feed(GnssNoiseScale* s, int n, double k, double rho, std::mt19937* rng, TimeNs* t_ns) {
  std::normal_distribution<double> n01;
  const Eigen::Vector3d sd_rx = kSigma.diagonal().cwiseSqrt() * k;
  const Eigen::Vector3d sd_pred = kHPHt.diagonal().cwiseSqrt();
  Eigen::Vector3d e = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d w(n01(*rng), n01(*rng), n01(*rng));
    e = rho * e + std::sqrt(1.0 - rho * rho) * w;  // unit-variance AR(1)
    const Eigen::Vector3d nu = sd_rx.cwiseProduct(e) + sd_pred.cwiseProduct(Eigen::Vector3d(n01(*rng), n01(*rng), n01(*rng)));
    s->update(*t_ns, nu, kHPHt, kSigma);
    *t_ns += kNsPerS;
  }
}

TEST(GnssNoiseScale, OffIsOne) {
  GnssNoiseScale s(scaleOptions(0.0));
  EXPECT_FALSE(s.enabled());
  s.update(0, Eigen::Vector3d(1000, 0, 0), kHPHt, kSigma);
  EXPECT_DOUBLE_EQ(s.scale(), 1.0);
}

TEST(GnssNoiseScale, AnHonestReceiverKeepsItsCovariance) {
  GnssNoiseScale s(scaleOptions());
  std::mt19937 rng(3);
  TimeNs t = 0;
  double worst = 1.0, mean = 0.0;
  for (int k = 0; k < 60; ++k) {
    feed(&s, 10, 1.0, 0.0, &rng, &t);
    worst = std::max(worst, s.scale());
    mean += s.lambda() / 60.0;
  }
  EXPECT_NEAR(mean, 1.0, 0.15);  // unbiased
  EXPECT_LT(worst, 2.5);         // a 10 s exponential mean of chi^2(3)/3 samples
  // A pessimistic receiver (sigma twice its errors) is not trusted more than it says.
  GnssNoiseScale p(scaleOptions());
  feed(&p, 300, 0.5, 0.0, &rng, &t);
  EXPECT_LT(p.lambda(), 0.5);
  EXPECT_DOUBLE_EQ(p.scale(), 1.0);
}

TEST(GnssNoiseScale, LearnsHowOptimisticAReceiverIs) {
  GnssNoiseScale s(scaleOptions());
  std::mt19937 rng(5);
  TimeNs t = 0;
  feed(&s, 300, 10.0, 0.0, &rng, &t);  // errors 10x the stated sigma: variance factor 100
  EXPECT_GT(s.scale(), 50.0);
  EXPECT_LT(s.scale(), 200.0);
  // ... and forgets it within a few time constants once the receiver is honest again.
  feed(&s, 60, 1.0, 0.0, &rng, &t);
  EXPECT_LT(s.scale(), 3.0);
}

TEST(GnssNoiseScale, OneBlunderMovesTheScaleALittle) {
  GnssNoiseScale s(scaleOptions());
  std::mt19937 rng(7);
  TimeNs t = 0;
  feed(&s, 100, 1.0, 0.0, &rng, &t);
  const double before = std::max(s.lambda(), 1e-3);
  s.update(t, Eigen::Vector3d(2000.0, 0, 0), kHPHt, kSigma);  // a 1000 sigma blunder
  // The sample is clipped at kMaxSampleRatio x lambda: at most (1 + alpha (ratio - 1)).
  EXPECT_LE(s.lambda(), before * (1.0 + 0.1 * (GnssNoiseScale::kMaxSampleRatio - 1.0)) + 1e-9);
}

TEST(GnssNoiseScale, AnUncertainPredictionTeachesNothing) {
  GnssNoiseScale s(scaleOptions());
  const Eigen::Matrix3d wide = Eigen::Matrix3d::Identity() * 400.0;  // 20 m: more than the fix
  for (int i = 0; i < 50; ++i) s.update(i * kNsPerS, Eigen::Vector3d(60.0, 0, 0), wide, kSigma);
  EXPECT_DOUBLE_EQ(s.lambda(), 1.0);
  EXPECT_DOUBLE_EQ(s.scale(), 1.0);
}

TEST(GnssNoiseScale, CorrelatedErrorsInflateTheExcessOnly) {
  std::mt19937 rng(11);
  TimeNs t = 0;
  // Slow receiver errors (rho = 0.9, ~10 s correlation) 10x the stated sigma.
  GnssNoiseScale slow(scaleOptions(30.0, true));
  feed(&slow, 600, 10.0, 0.9, &rng, &t);
  EXPECT_GT(slow.correlation(), 0.7);
  const double f = (1.0 + slow.correlation()) / (1.0 - slow.correlation());
  EXPECT_NEAR(slow.scale(), std::min(1000.0, 1.0 + (slow.lambda() - 1.0) * f), 1e-9);
  EXPECT_GT(slow.scale(), 3.0 * slow.lambda());
  // White errors: no inflation to speak of.
  GnssNoiseScale white(scaleOptions(30.0, true));
  feed(&white, 600, 10.0, 0.0, &rng, &t);
  EXPECT_LT(white.correlation(), 0.2);
  // An honest receiver with correlated errors (the F9P) keeps its covariance: only
  // the unreported excess is inflated.
  GnssNoiseScale honest(scaleOptions(30.0, true));
  feed(&honest, 600, 0.7, 0.9, &rng, &t);
  EXPECT_DOUBLE_EQ(honest.scale(), 1.0);
}

TEST(GnssNoiseScale, ScaleIsCapped) {
  EstimatorOptions o = scaleOptions(1.0);
  o.gnss_noise_scale_max = 50.0;
  GnssNoiseScale s(o);
  for (int i = 0; i < 100; ++i) s.update(i * kNsPerS, Eigen::Vector3d(1e4, 0, 0), kHPHt, kSigma);
  EXPECT_DOUBLE_EQ(s.scale(), 50.0);
}

}  // namespace
}  // namespace rtfgo

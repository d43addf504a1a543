#include "estimator/fix_consensus.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <vector>

namespace rtfgo {
namespace {

// The offsets refer to the state's trajectory extrapolated back linearly; the state's
// own error is not linear in time (an attitude error turns into an acceleration error,
// ~g·5 mrad for a MEMS IMU), which grows the misfit of a fix Δt old as ½ σ_a Δt².
constexpr double kModelAccelSigma_mps2 = 0.05;

Eigen::Matrix3d modelCovariance(double dt_s) {
  const double s = 0.5 * kModelAccelSigma_mps2 * dt_s * dt_s;
  return Eigen::Matrix3d::Identity() * (s * s);
}

double chi2(const Eigen::Vector3d& r, const Eigen::Matrix3d& S) {
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(S);
  if (ldlt.info() != Eigen::Success) return std::numeric_limits<double>::infinity();
  return r.dot(ldlt.solve(r));
}

}  // namespace

void FixConsensus::add(TimeNs t_ns, const Eigen::Vector3d& offset_w, const Eigen::Matrix3d& cov_w_m2) {
  if (!enabled() || !offset_w.allFinite() || !cov_w_m2.allFinite()) return;
  fixes_.push_back(Fix{t_ns, offset_w, cov_w_m2});
  const TimeNs keep_ns = secondsToNs(options_.window_s);
  while (!fixes_.empty() && (t_ns - fixes_.front().t_ns > keep_ns || fixes_.size() > kMaxFixes)) fixes_.pop_front();
}

void FixConsensus::correct(TimeNs t_ns, const Eigen::Vector3d& dp_w, const Eigen::Vector3d& dv_w) {
  for (Fix& f : fixes_) f.offset_w -= dp_w + dv_w * nsToSeconds(f.t_ns - t_ns);
}

FixConsensus::Information FixConsensus::information(TimeNs t_ns) const {
  Information in;
  in.info_w.resize(fixes_.size(), Eigen::Matrix3d::Zero());
  in.valid.assign(fixes_.size(), false);
  for (std::size_t k = 0; k < fixes_.size(); ++k) {
    const Eigen::LLT<Eigen::Matrix3d> llt(fixes_[k].cov_w + modelCovariance(nsToSeconds(t_ns - fixes_[k].t_ns)));
    if (llt.info() != Eigen::Success) continue;
    in.info_w[k] = llt.solve(Eigen::Matrix3d::Identity());
    in.valid[k] = in.info_w[k].allFinite();
  }
  return in;
}

bool FixConsensus::fitLine(const Information& in, const std::vector<int>& idx, TimeNs t_ref,
                           Eigen::Matrix<double, 6, 1>* ab, Eigen::Matrix<double, 6, 6>* cov) const {
  // o_k = [I, (t_k − t_ref) I] [a; b] + e_k, e_k ~ N(0, info_k⁻¹).
  Eigen::Matrix<double, 6, 6> N = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> rhs = Eigen::Matrix<double, 6, 1>::Zero();
  for (const int i : idx) {
    const Fix& f = fixes_[static_cast<std::size_t>(i)];
    Eigen::Matrix<double, 3, 6> A;
    A << Eigen::Matrix3d::Identity(), nsToSeconds(f.t_ns - t_ref) * Eigen::Matrix3d::Identity();
    const Eigen::Matrix3d& W = in.info_w[static_cast<std::size_t>(i)];
    N += A.transpose() * W * A;
    rhs += A.transpose() * W * f.offset_w;
  }
  const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(N);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().array() > 1e-12).all()) return false;
  *ab = ldlt.solve(rhs);
  *cov = ldlt.solve(Eigen::Matrix<double, 6, 6>::Identity());
  return ab->allFinite() && cov->allFinite();
}

std::vector<int> FixConsensus::inliersOf(const Information& in, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                         TimeNs t_ref) const {
  std::vector<int> idx;
  for (std::size_t k = 0; k < fixes_.size(); ++k) {
    if (!in.valid[k]) continue;
    const Fix& f = fixes_[k];
    const Eigen::Vector3d r = f.offset_w - a - b * nsToSeconds(f.t_ns - t_ref);
    if (r.dot(in.info_w[k] * r) <= kInlierChi2) idx.push_back(static_cast<int>(k));
  }
  return idx;
}

std::optional<Consensus> FixConsensus::find(TimeNs t_ns, const Eigen::Matrix3d& P_pp,
                                            const Eigen::Matrix3d& P_vv) const {
  const int n = static_cast<int>(fixes_.size());
  if (!enabled() || n < options_.min_fixes) return std::nullopt;
  const Information in = information(t_ns);
  // Fixes that agree with the state as it is (offset zero within fix + state covariance).
  int agree = 0;
  for (const Fix& f : fixes_) {
    if (chi2(f.offset_w, f.cov_w + modelCovariance(nsToSeconds(t_ns - f.t_ns)) + P_pp) <= kInlierChi2) ++agree;
  }
  if (agree * 2 >= n) return std::nullopt;  // most fixes are happy with the state
  // RANSAC by exhaustion over pairs at least 1 s apart (n <= kMaxFixes; typically < 30).
  std::vector<int> best;
  const TimeNs min_pair_ns = secondsToNs(1.0);
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const Fix& fi = fixes_[static_cast<std::size_t>(i)];
      const Fix& fj = fixes_[static_cast<std::size_t>(j)];
      if (fj.t_ns - fi.t_ns < min_pair_ns || !in.valid[static_cast<std::size_t>(i)] ||
          !in.valid[static_cast<std::size_t>(j)]) {
        continue;
      }
      const Eigen::Vector3d b = (fj.offset_w - fi.offset_w) / nsToSeconds(fj.t_ns - fi.t_ns);
      const Eigen::Vector3d a = fj.offset_w - b * nsToSeconds(fj.t_ns - t_ns);
      std::vector<int> idx = inliersOf(in, a, b, t_ns);
      if (idx.size() > best.size()) best.swap(idx);
    }
  }
  if (static_cast<int>(best.size()) < options_.min_fixes || static_cast<int>(best.size()) <= agree) return std::nullopt;
  Eigen::Matrix<double, 6, 1> ab;
  Eigen::Matrix<double, 6, 6> cov;
  if (!fitLine(in, best, t_ns, &ab, &cov)) return std::nullopt;
  // One refinement: the refit line's own inliers.
  std::vector<int> refit = inliersOf(in, ab.head<3>(), ab.tail<3>(), t_ns);
  if (static_cast<int>(refit.size()) >= options_.min_fixes && refit.size() >= best.size() &&
      fitLine(in, refit, t_ns, &ab, &cov)) {
    best.swap(refit);
  }
  Consensus c;
  c.inliers = static_cast<int>(best.size());
  double sum_chi2 = 0.0;
  for (const int i : best) {
    const Fix& f = fixes_[static_cast<std::size_t>(i)];
    const Eigen::Vector3d r = f.offset_w - ab.head<3>() - ab.tail<3>() * nsToSeconds(f.t_ns - t_ns);
    sum_chi2 += r.dot(in.info_w[static_cast<std::size_t>(i)] * r);
  }
  c.receiver_scale = std::max(1.0, sum_chi2 / std::max(1.0, 3.0 * c.inliers - 6.0));
  c.agree_with_state = agree;
  c.span_s = nsToSeconds(fixes_[static_cast<std::size_t>(best.back())].t_ns -
                         fixes_[static_cast<std::size_t>(best.front())].t_ns);
  c.newest_is_inlier = best.back() == n - 1;
  c.dp_w = ab.head<3>();
  c.dv_w = ab.tail<3>();
  c.cov_p_m2 = cov.topLeftCorner<3, 3>();
  c.cov_v_m2ps2 = cov.bottomRightCorner<3, 3>();
  if (c.span_s < options_.min_span_s || c.inliers <= agree) return std::nullopt;
  if (chi2(c.dp_w, P_pp + c.cov_p_m2) <= kInlierChi2) return std::nullopt;  // the state is not really elsewhere
  if (chi2(c.dv_w, P_vv + c.cov_v_m2ps2) > kInlierChi2) return std::nullopt;  // fixes drifting together
  return c;
}

}  // namespace rtfgo

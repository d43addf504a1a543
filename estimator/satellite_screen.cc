#include "estimator/satellite_screen.h"

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>
#include <map>

#include "estimator/factors/pseudorange_factor.h"

namespace rtfgo {
namespace {

// Drops satellites alone in their group.
void dropLoneSatellites(const std::vector<int>& groups, std::vector<bool>* keep) {
  std::map<int, int> count;
  for (std::size_t i = 0; i < groups.size(); ++i) {
    if ((*keep)[i]) ++count[groups[i]];
  }
  for (std::size_t i = 0; i < groups.size(); ++i) {
    if ((*keep)[i] && count[groups[i]] < 2) (*keep)[i] = false;
  }
}

}  // namespace

SatelliteScreenResult screenSatellites(const Eigen::VectorXd& e, const Eigen::MatrixXd& H,
                                       const std::vector<int>& groups, const Eigen::VectorXd& inv_sigma,
                                       const Eigen::MatrixXd& P, double gate_sigma) {
  SatelliteScreenResult out;
  const int n = static_cast<int>(e.size());
  out.keep.assign(n, true);
  const Eigen::MatrixXd S_full = Eigen::MatrixXd::Identity(n, n) + H * P * H.transpose();
  for (;;) {
    dropLoneSatellites(groups, &out.keep);
    std::vector<int> idx, g;
    for (int i = 0; i < n; ++i) {
      if (out.keep[i]) {
        idx.push_back(i);
        g.push_back(groups[i]);
      }
    }
    const int m = static_cast<int>(idx.size());
    if (m == 0) return out;
    Eigen::VectorXd e_k(m), w_k(m);
    Eigen::MatrixXd S(m, m);
    for (int a = 0; a < m; ++a) {
      e_k(a) = e(idx[a]);
      w_k(a) = inv_sigma(idx[a]);
      for (int b = 0; b < m; ++b) S(a, b) = S_full(idx[a], idx[b]);
    }
    const Eigen::MatrixXd Q2 = clockNullSpace(g, w_k);
    if (Q2.cols() == 0) return out;
    // Baarda's w-test in the clock-free rows: satellite a's outlier direction there is
    // q_a = Q₂ᵀ ê_a; w_a = q_aᵀ S⁻¹ ν / √(q_aᵀ S⁻¹ q_a) ~ N(0, 1) without a fault. With
    // the full S (not its diagonal) a state error common to all satellites is told
    // apart from one satellite that disagrees with the others.
    const Eigen::VectorXd nu = Q2.transpose() * e_k;
    const Eigen::MatrixXd S_q = Q2.transpose() * S * Q2;
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(S_q);
    if (ldlt.info() != Eigen::Success || !nu.allFinite()) {  // fail closed: nothing unscreened goes in
      out.keep.assign(n, false);
      return out;
    }
    const Eigen::VectorXd Sinv_nu = ldlt.solve(nu);
    const Eigen::MatrixXd Sinv_Q2t = ldlt.solve(Q2.transpose());
    int worst = -1;
    double worst_z = 0.0;
    for (int a = 0; a < m; ++a) {
      const double num = Q2.row(a).dot(Sinv_nu);
      const double den = Q2.row(a).dot(Sinv_Q2t.col(a));
      double z = den > 1e-12 ? std::abs(num) / std::sqrt(den) : 0.0;
      if (!std::isfinite(z)) z = std::numeric_limits<double>::infinity();  // a NaN fails, never passes
      if (z > worst_z || worst < 0) {
        worst_z = z;
        worst = a;
      }
    }
    if (worst < 0 || worst_z <= gate_sigma) {
      out.max_normalized = worst_z;
      out.nis = nu.dot(Sinv_nu);
      return out;
    }
    out.keep[idx[worst]] = false;
    ++out.excluded;
  }
}

}  // namespace rtfgo

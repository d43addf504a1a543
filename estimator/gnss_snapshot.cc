#include "estimator/gnss_snapshot.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>

#include "estimator/factors/pseudorange_factor.h"

namespace rtfgo {

double correctedPseudorange(const gnss::SatelliteMeasurement& s) {
  return s.pseudorange_m - s.sagnac_m + s.sat_clock_m - s.iono_m - s.tropo_m;
}

namespace {

// χ²(dof) quantile at the standard normal quantile z (Wilson & Hilferty 1931: the cube
// root of χ²/dof is nearly normal; 3 % above the exact value at dof 1, under 1 % from dof 5, at z ≈ 3).
double chi2Quantile(int dof, double z) {
  const double k = dof, a = 2.0 / (9.0 * k);
  const double c = 1.0 - a + z * std::sqrt(a);
  return k * c * c * c;
}

// Gauss-Newton on the position from p0; false if it diverges or is singular.
bool gaussNewton(const PseudorangeFactor& f, int iterations, Eigen::Vector3d* p, Eigen::Matrix3d* JtJ) {
  const int m = f.num_residuals();
  double pose[kPoseSize] = {p->x(), p->y(), p->z(), 0.0, 0.0, 0.0, 1.0};
  Eigen::VectorXd r(m);
  Eigen::Matrix<double, Eigen::Dynamic, kPoseSize, Eigen::RowMajor> J(m, kPoseSize);
  for (int it = 0; it < iterations; ++it) {
    const double* params[] = {pose};
    double* jac[] = {J.data()};
    if (!f.Evaluate(params, r.data(), jac)) return false;
    const Eigen::MatrixXd Jp = J.leftCols<3>();
    *JtJ = Jp.transpose() * Jp;
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(*JtJ);
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 1e-12)) return false;
    const Eigen::Vector3d dx = -ldlt.solve(Jp.transpose() * r);
    if (!dx.allFinite()) return false;
    for (int k = 0; k < 3; ++k) pose[k] += dx(k);
    if (dx.norm() < 1e-4) break;
  }
  *p = Eigen::Vector3d(pose[0], pose[1], pose[2]);
  return p->allFinite();
}

// Velocity and clock drift from the range rates at the antenna p_e (linear least
// squares: y_i − u_i·v_sat_i = −u_i·v + d), with the χ²/dof factor on its covariance.
void solveVelocity(const std::vector<gnss::SatelliteMeasurement>& sats, const Eigen::Vector3d& p_e, SnapshotFix* fix) {
  std::vector<const gnss::SatelliteMeasurement*> with_rate;
  for (const gnss::SatelliteMeasurement& s : sats) {
    if (std::isfinite(s.range_rate_mps) && s.sigma_rr_mps > 0.0) with_rate.push_back(&s);
  }
  const int n = static_cast<int>(with_rate.size());
  if (n < 5) return;
  Eigen::MatrixXd A(n, 4);
  Eigen::VectorXd b(n);
  for (int i = 0; i < n; ++i) {
    const gnss::SatelliteMeasurement& s = *with_rate[i];
    const Eigen::Vector3d u = (s.p_e_sat_m - p_e).normalized();
    const double w = 1.0 / s.sigma_rr_mps;
    A.block<1, 3>(i, 0) = -u.transpose() * w;
    A(i, 3) = w;
    b(i) = (s.range_rate_mps - s.sagnac_rate_mps + s.sat_clock_drift_mps - u.dot(s.v_e_sat_mps)) * w;
  }
  const Eigen::Matrix4d N = A.transpose() * A;
  const Eigen::LDLT<Eigen::Matrix4d> ldlt(N);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 1e-12)) return;
  const Eigen::Vector4d x = ldlt.solve(A.transpose() * b);
  const double chi2 = (A * x - b).squaredNorm();
  if (!x.allFinite() || chi2 > chi2Quantile(n - 4, 3.09)) return;
  fix->has_velocity = true;
  fix->v_e_mps = x.head<3>();
  fix->cov_v_e_m2ps2 = N.inverse().topLeftCorner<3, 3>() * std::max(1.0, chi2 / (n - 4));
}

}  // namespace

std::optional<SnapshotFix> solveSnapshot(const std::vector<gnss::SatelliteMeasurement>& sats,
                                         const SnapshotOptions& options) {
  std::vector<PseudorangeRow> rows;
  for (const gnss::SatelliteMeasurement& s : sats) {
    const double y = correctedPseudorange(s);
    if (!std::isfinite(y) || !s.p_e_sat_m.allFinite() || !(s.sigma_pr_m > 0.0)) continue;
    rows.push_back(PseudorangeRow{s.p_e_sat_m, y, s.sigma_pr_m, static_cast<int>(s.sat.system)});
  }
  int excluded = 0;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();  // the Earth's centre: GN converges from there for GNSS geometry
  while (PseudorangeFactor::residualCount(rows) >= 3 + options.min_redundancy) {
    const PseudorangeFactor f(rows, Eigen::Vector3d::Zero());
    Eigen::Matrix3d JtJ = Eigen::Matrix3d::Zero();
    Eigen::Vector3d p_try = p;
    if (!gaussNewton(f, options.max_iterations, &p_try, &JtJ)) return std::nullopt;
    const double pose[kPoseSize] = {p_try.x(), p_try.y(), p_try.z(), 0.0, 0.0, 0.0, 1.0};
    const Eigen::VectorXd e = f.satelliteResiduals(pose);
    const double chi2 = e.squaredNorm();
    const int dof = f.num_residuals() - 3;
    const Eigen::Matrix3d cov = JtJ.inverse();
    // dof 0 (the minimum satellites, as on a walk with four): no test is possible and
    // the residuals are zero; the cold start's line test over several fixes judges them.
    if (dof == 0 || chi2 <= chi2Quantile(dof, options.chi2_z)) {
      // GDOP-like check on the whitened geometry (σ-weighted PDOP).
      double mean_sigma2 = 0.0;
      for (const PseudorangeRow& r : rows) mean_sigma2 += r.sigma_m * r.sigma_m / static_cast<double>(rows.size());
      if (std::sqrt(cov.trace() / mean_sigma2) > options.max_gdop) return std::nullopt;
      SnapshotFix fix;
      fix.p_e_m = p_try;
      fix.cov_e_m2 = dof > 0 ? cov * std::max(1.0, chi2 / dof) : cov;
      fix.satellites = static_cast<int>(rows.size());
      fix.excluded = excluded;
      fix.chi2 = chi2;
      solveVelocity(sats, p_try, &fix);
      return fix;
    }
    // Exclude the satellite with the largest residual normalised by its clock-free
    // variance (a satellite alone in a small group has less room to show its fault) and
    // solve again from here.
    Eigen::Index worst = 0;
    e.cwiseQuotient(f.satelliteResidualVariance().cwiseMax(1e-12).cwiseSqrt()).cwiseAbs().maxCoeff(&worst);
    rows.erase(rows.begin() + worst);
    ++excluded;
    p = p_try;
  }
  return std::nullopt;
}

}  // namespace rtfgo

#include "gnss/single_point.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "gnss/broadcast_orbit.h"
#include "gnss/geodetic.h"

namespace rtfgo::gnss {

namespace {

// Chi-square 0.999 quantiles for 1..100 degrees of freedom, 3 significant
// digits (the table RTKLIB's validation uses, so the same epochs pass).
constexpr double kChi2_999[100] = {
    10.8, 13.8, 16.3, 18.5, 20.5, 22.5, 24.3, 26.1, 27.9, 29.6, 31.3, 32.9, 34.5, 36.1, 37.7, 39.3, 40.8,
    42.3, 43.8, 45.3, 46.8, 48.3, 49.7, 51.2, 52.6, 54.1, 55.5, 56.9, 58.3, 59.7, 61.1, 62.5, 63.9, 65.2,
    66.6, 68.0, 69.3, 70.7, 72.1, 73.4, 74.7, 76.0, 77.3, 78.6, 80.0, 81.3, 82.6, 84.0, 85.4, 86.7, 88.0,
    89.3, 90.6, 91.9, 93.3, 94.7, 96.0, 97.4, 98.7, 100,  101,  102,  103,  104,  105,  107,  108,  109,
    110,  112,  113,  114,  115,  116,  118,  119,  120,  122,  123,  125,  126,  127,  128,  129,  131,
    132,  133,  134,  135,  137,  138,  139,  140,  142,  143,  144,  145,  147,  148,  149};

double gdopOf(const std::vector<SatelliteMeasurement>& used) {
  if (used.size() < 4) return 0.0;
  Eigen::Matrix4d n = Eigen::Matrix4d::Zero();
  for (const SatelliteMeasurement& m : used) {
    const double ce = std::cos(m.elevation_rad);
    const Eigen::Vector4d h(ce * std::sin(m.azimuth_rad), ce * std::cos(m.azimuth_rad), std::sin(m.elevation_rad), 1.0);
    n += h * h.transpose();
  }
  Eigen::FullPivLU<Eigen::Matrix4d> lu(n);
  if (!lu.isInvertible()) return 0.0;
  return std::sqrt(lu.inverse().trace());
}

void estimateVelocity(const SppOptions& options, SppSolution* sol) {
  const Eigen::Vector3d& p = sol->p_e_m;
  std::vector<const SatelliteMeasurement*> rows;
  for (const SatelliteMeasurement& m : sol->used) {
    if (std::isfinite(m.range_rate_mps)) rows.push_back(&m);
  }
  if (rows.size() < 4) return;
  Eigen::Vector4d x = Eigen::Vector4d::Zero();
  for (int iter = 0; iter < options.max_iterations; ++iter) {
    Eigen::Matrix4d n = Eigen::Matrix4d::Zero();
    Eigen::Vector4d b = Eigen::Vector4d::Zero();
    for (const SatelliteMeasurement* m : rows) {
      const Eigen::Vector3d u = (m->p_e_sat_m - p).normalized();
      const Eigen::Vector3d v_rx = x.head<3>();
      // Range rate incl. the derivative of the Sagnac term (RTKLIB resdop()).
      const double rate = u.dot(m->v_e_sat_mps - v_rx) +
                          kEarthRate_radps / kSpeedOfLight_mps *
                              (m->v_e_sat_mps.y() * p.x() + m->p_e_sat_m.y() * v_rx.x() - m->v_e_sat_mps.x() * p.y() -
                               m->p_e_sat_m.x() * v_rx.y());
      const double w = 1.0 / (m->sigma_rr_mps * m->sigma_rr_mps);
      const double r = m->range_rate_mps - (rate + x[3] - m->sat_clock_drift_mps);
      const Eigen::Vector4d h(-u.x(), -u.y(), -u.z(), 1.0);
      n += w * h * h.transpose();
      b += w * h * r;
    }
    Eigen::LDLT<Eigen::Matrix4d> ldlt(n);
    if (ldlt.info() != Eigen::Success || ldlt.rcond() < 1e-12) return;
    const Eigen::Vector4d dx = ldlt.solve(b);
    x += dx;
    if (dx.norm() < 1e-6) {
      sol->has_velocity = true;
      sol->v_e_mps = x.head<3>();
      sol->clock_drift_mps = x[3];
      sol->cov_v_e_m2ps2 = n.inverse().topLeftCorner<3, 3>();
      return;
    }
  }
}

}  // namespace

Status SppOptions::validate() const {
  if (Status s = measurement.validate(); !s.ok()) return s;
  if (!(max_gdop > 0.0) || max_iterations < 1 || max_iterations > 100 || !(convergence_m > 0.0)) {
    return Status(StatusCode::kInvalidArgument, "max_gdop > 0, max_iterations 1..100, convergence_m > 0");
  }
  return Status::Ok();
}

const char* toString(SppOutcome o) {
  switch (o) {
    case SppOutcome::kOk: return "ok";
    case SppOutcome::kTooFewSatellites: return "too few satellites";
    case SppOutcome::kNotConverged: return "iteration did not converge";
    case SppOutcome::kSingularGeometry: return "singular geometry";
    case SppOutcome::kChiSquareRejected: return "residual chi-square test failed";
    case SppOutcome::kGdopTooLarge: return "GDOP too large";
  }
  return "unknown";
}

double chiSquare999(int dof) { return kChi2_999[std::clamp(dof, 1, 100) - 1]; }

SppSolution solveSinglePoint(const ObservationEpoch& epoch, const NavData& nav, const SppOptions& options,
                             const Eigen::Vector3d& p_e_init_m) {
  SppSolution sol;
  sol.t_rx_ns = epoch.t_ns;
  sol.t_ns = epoch.t_ns;
  const std::vector<PreparedSatellite> prepared = prepareSatellites(epoch, nav, options.measurement);
  Eigen::Vector3d p = p_e_init_m.allFinite() ? p_e_init_m : Eigen::Vector3d::Zero();
  std::array<double, kNumSystems> clock{};
  for (int iter = 0; iter < options.max_iterations; ++iter) {
    sol.iterations = iter + 1;
    const bool located = p.norm() > 1e6;
    std::vector<SatelliteMeasurement> ms =
        applyReceiverModels(prepared, p, epoch.t_ns, nav, options.measurement, located, nullptr);
    // Columns: x, y, z, then one clock per system present.
    std::array<int, kNumSystems> col;
    col.fill(-1);
    int nx = 3;
    for (const SatelliteMeasurement& m : ms) {
      int& c = col[static_cast<int>(m.sat.system)];
      if (c < 0) c = nx++;
    }
    const int n = static_cast<int>(ms.size());
    if (n < nx || nx == 3) {
      sol.outcome = SppOutcome::kTooFewSatellites;
      return sol;
    }
    Eigen::MatrixXd h = Eigen::MatrixXd::Zero(n, nx);
    Eigen::VectorXd v(n);
    for (int i = 0; i < n; ++i) {
      const SatelliteMeasurement& m = ms[i];
      const Eigen::Vector3d los = m.p_e_sat_m - p;
      const double r = los.norm();
      const int c = col[static_cast<int>(m.sat.system)];
      const double predicted = r + m.sagnac_m + clock[static_cast<int>(m.sat.system)] -
                               m.sat_clock_m + m.iono_m + m.tropo_m;
      const double w = 1.0 / m.sigma_pr_m;
      v[i] = (m.pseudorange_m - predicted) * w;
      h.block(i, 0, 1, 3) = (-los / r).transpose() * w;
      h(i, c) = w;
    }
    const Eigen::MatrixXd normal = h.transpose() * h;
    Eigen::LDLT<Eigen::MatrixXd> ldlt(normal);
    if (ldlt.info() != Eigen::Success || ldlt.rcond() < 1e-14) {
      sol.outcome = SppOutcome::kSingularGeometry;
      return sol;
    }
    const Eigen::VectorXd dx = ldlt.solve(h.transpose() * v);
    p += dx.head<3>();
    for (int s = 0; s < kNumSystems; ++s) {
      if (col[s] >= 0) clock[s] += dx[col[s]];
    }
    if (dx.norm() < options.convergence_m) {
      const Eigen::MatrixXd q = normal.inverse();
      sol.p_e_m = p;
      sol.cov_p_e_m2 = q.topLeftCorner<3, 3>();
      int first_system = -1;
      for (int s = 0; s < kNumSystems; ++s) {
        if (col[s] < 0) continue;
        sol.clock_bias_m[s] = clock[s];
        if (first_system < 0) first_system = s;
      }
      // The time of the solution: the receiver tag corrected by the clock of
      // the first system (GPS when used), as RTKLIB's sol.time.
      sol.t_ns = epoch.t_ns - secondsToNs(clock[first_system] / kSpeedOfLight_mps);
      sol.chi_square = v.squaredNorm();
      sol.used = std::move(ms);
      const int dof = n - nx;
      if (options.chi_square_test && dof > 0 && sol.chi_square > chiSquare999(dof)) {
        sol.outcome = SppOutcome::kChiSquareRejected;
        return sol;
      }
      sol.gdop = gdopOf(sol.used);
      if (!(sol.gdop > 0.0) || sol.gdop > options.max_gdop) {
        sol.outcome = SppOutcome::kGdopTooLarge;
        return sol;
      }
      sol.outcome = SppOutcome::kOk;
      if (options.estimate_velocity) estimateVelocity(options, &sol);
      return sol;
    }
  }
  sol.outcome = SppOutcome::kNotConverged;
  return sol;
}

}  // namespace rtfgo::gnss

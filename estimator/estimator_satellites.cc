// Estimator::Impl, per satellite epoch (tightly coupled GNSS, issue 17): until the
// session is initialized each epoch's single-epoch position (gnss_snapshot.h) goes
// through the fix path's cold start; afterwards every satellite is screened against
// the IMU prediction (satellite_screen.h) and the survivors' pseudorange and
// range-rate factors join the epoch's node. With one to three satellites no fix
// exists, yet two satellites of one constellation still give a pseudorange row.
#include <Eigen/Cholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "estimator/chain_solver_workspace.h"
#include "estimator/estimator_impl.h"
#include "estimator/gnss_snapshot.h"
#include "estimator/math/so3.h"
#include "estimator/satellite_screen.h"

namespace rtfgo {
namespace {

// A satellite fails the screen beyond this many σ of its clock-free innovation
// (a two-sided 6e-5 test: NLOS errors of tens of metres are far beyond it, and a
// false exclusion only costs one satellite's epoch).
constexpr double kSatelliteGateSigma = 4.0;
// The chain solver takes factors of up to 33 rows (chain_solver_workspace.h).
constexpr int kMaxSatellitesPerEpoch = 30;
static_assert(kMaxSatellitesPerEpoch - 1 <= chain_detail::kMaxRows, "a factor's rows must fit the chain solver");
// Epochs in a row whose satellites mostly fail the screen before the state is
// judged wrong and the session starts again from single-epoch positions: the
// tightly coupled counterpart of the fix path's gate lock-out recovery.
constexpr int kDisputedEpochsToRestart = 10;

GnssFix snapshotToFix(const SnapshotFix& s, TimeNs t_ns) {
  GnssFix fix;
  fix.t_ns = t_ns;
  ecefToLlh(s.p_e_m, &fix.lat_deg, &fix.lon_deg, &fix.h_m);
  const LocalFrame here(fix.lat_deg, fix.lon_deg, fix.h_m);
  const Eigen::Matrix3d R = here.R_w_e();
  fix.cov_enu_m2 = R * s.cov_e_m2 * R.transpose();
  fix.cov_enu_m2 = 0.5 * (fix.cov_enu_m2 + fix.cov_enu_m2.transpose());
  fix.quality = 5;
  fix.num_sats = s.satellites;
  if (s.has_velocity) {
    fix.has_velocity = true;
    fix.v_enu_mps = R * s.v_e_mps;
    fix.cov_v_enu_m2ps2 = R * s.cov_v_e_m2ps2 * R.transpose();
    fix.cov_v_enu_m2ps2 = 0.5 * (fix.cov_v_enu_m2ps2 + fix.cov_v_enu_m2ps2.transpose());
  }
  return fix;
}

// The noise scale learns from the satellites the screen kept (at σ as configured).
void updateNoiseScale(SatelliteNoiseScale* scale, TimeNs t_ns, const std::vector<bool>& keep,
                      const std::vector<const gnss::SatelliteMeasurement*>& sats, const Eigen::VectorXd& e,
                      const Eigen::MatrixXd& H, const Eigen::VectorXd& inv_sigma, const std::vector<int>& groups,
                      const Matrix15d& P) {
  std::vector<int> idx;
  for (std::size_t i = 0; i < keep.size(); ++i) {
    if (keep[i]) idx.push_back(static_cast<int>(i));
  }
  const int m = static_cast<int>(idx.size());
  std::vector<gnss::SatelliteId> ids(m);
  std::vector<int> g(m);
  Eigen::VectorXd e_k(m), w_k(m);
  Eigen::MatrixXd H_k(m, 15);
  for (int a = 0; a < m; ++a) {
    ids[a] = sats[idx[a]]->sat;
    g[a] = groups[idx[a]];
    e_k(a) = e(idx[a]);
    w_k(a) = inv_sigma(idx[a]);
    H_k.row(a) = H.row(idx[a]);
  }
  scale->update(t_ns, ids, e_k, H_k, w_k, g, P);
}

// The position covariance the epoch's pseudoranges give on their own (clock-free rows,
// σ as configured), world frame; nullopt without a full-rank geometry.
std::optional<Eigen::Matrix3d> epochPositionCovariance(const std::vector<PseudorangeRow>& rows,
                                                       const Eigen::Vector3d& p_ant) {
  if (PseudorangeFactor::residualCount(rows) < 3) return std::nullopt;
  const PseudorangeFactor f(rows, Eigen::Vector3d::Zero());
  const double pose[kPoseSize] = {p_ant.x(), p_ant.y(), p_ant.z(), 0.0, 0.0, 0.0, 1.0};
  const int m = f.num_residuals();
  Eigen::VectorXd r(m);
  Eigen::Matrix<double, Eigen::Dynamic, kPoseSize, Eigen::RowMajor> J(m, kPoseSize);
  const double* params[] = {pose};
  double* jac[] = {J.data()};
  if (!f.Evaluate(params, r.data(), jac)) return std::nullopt;
  const Eigen::Matrix3d N = J.leftCols<3>().transpose() * J.leftCols<3>();
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(N);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 1e-9)) return std::nullopt;
  const Eigen::Matrix3d cov = ldlt.solve(Eigen::Matrix3d::Identity());
  if (!cov.allFinite()) return std::nullopt;
  return cov;
}

}  // namespace

void Estimator::Impl::processSatellites(const gnss::SatelliteEpoch& epoch, std::vector<UpdateSummary>* out) {
  if (!smoother || !smoother->initialized()) {
    const std::optional<SnapshotFix> s = solveSnapshot(epoch.sats);
    if (!s) {
      UpdateSummary summary;
      summary.t_ns = epoch.t_ns;
      summary.from_gnss = true;
      summary.status = EstimateStatus::kInitializing;
      summary.rejection_reason = "initializing: the satellites give no single-epoch position";
      out->push_back(summary);
      return;
    }
    processFix(snapshotToFix(*s, epoch.t_ns), out);
    disputed_satellite_epochs = 0;
    return;
  }
  UpdateSummary summary;
  summary.t_ns = epoch.t_ns;
  summary.from_gnss = true;
  if (epoch.t_ns <= smoother->newestTime()) {
    summary.rejection_reason = "satellite epoch older than the newest state";
    ++counters.gnss_rejected_input;
    out->push_back(summary);
    return;
  }
  addOutageNodes(epoch.t_ns, out);
  if (!smoother->initialized()) return;
  NavState x_pred;
  Matrix15d P_pred;
  std::shared_ptr<Preintegration> pre = preintegrate(epoch.t_ns);
  smoother->predict(pre, &x_pred, &P_pred);
  const Eigen::Matrix3d R_w_b = x_pred.q_w_b.toRotationMatrix();
  const Eigen::Matrix3d R_w_e = frame.R_w_e();
  const Eigen::Vector3d l_b = smoother->leverArm();
  const Eigen::Vector3d w_b = imu.at(epoch.t_ns).w_b - x_pred.b_g;
  const Eigen::Vector3d p_ant = x_pred.p_w_b + R_w_b * l_b;
  const Eigen::Vector3d v_ant = x_pred.v_w + R_w_b * w_b.cross(l_b);
  const Eigen::Matrix3d J_pant_theta = -R_w_b * so3::hat(l_b);
  const Eigen::Matrix3d J_vant_theta = -R_w_b * so3::hat(w_b.cross(l_b));

  // The best satellites (smallest σ) up to the chain solver's row limit.
  std::vector<const gnss::SatelliteMeasurement*> sats;
  for (const gnss::SatelliteMeasurement& s : epoch.sats) sats.push_back(&s);
  std::stable_sort(sats.begin(), sats.end(),
                   [](const auto* a, const auto* b) { return a->sigma_pr_m < b->sigma_pr_m; });
  if (static_cast<int>(sats.size()) > kMaxSatellitesPerEpoch) sats.resize(kMaxSatellitesPerEpoch);

  const int n = static_cast<int>(sats.size());
  std::vector<PseudorangeRow> pr(n);
  Eigen::VectorXd e_pr(n), w_pr(n);
  Eigen::MatrixXd H_pr = Eigen::MatrixXd::Zero(n, 15);
  std::vector<int> groups(n);
  std::vector<RangeRateRow> rr;
  std::vector<int> rr_sat;
  for (int i = 0; i < n; ++i) {
    const gnss::SatelliteMeasurement& s = *sats[i];
    pr[i].p_w_sat_m = frame.fromEcef(s.p_e_sat_m);
    pr[i].y_m = correctedPseudorange(s);
    pr[i].sigma_m = s.sigma_pr_m;
    pr[i].clock_group = static_cast<int>(s.sat.system);
    groups[i] = pr[i].clock_group;
    const Eigen::Vector3d d = pr[i].p_w_sat_m - p_ant;
    const Eigen::Vector3d u = d.normalized();
    w_pr(i) = 1.0 / s.sigma_pr_m;
    e_pr(i) = (pr[i].y_m - d.norm()) * w_pr(i);
    H_pr.block<1, 3>(i, kIdxP) = u.transpose() * w_pr(i);
    H_pr.block<1, 3>(i, kIdxTheta) = u.transpose() * J_pant_theta * w_pr(i);
    if (std::isfinite(s.range_rate_mps)) {
      RangeRateRow r;
      r.p_w_sat_m = pr[i].p_w_sat_m;
      r.v_w_sat_mps = R_w_e * s.v_e_sat_mps;
      r.y_mps = s.range_rate_mps - s.sagnac_rate_mps + s.sat_clock_drift_mps;
      r.sigma_mps = s.sigma_rr_mps;
      rr.push_back(r);
      rr_sat.push_back(i);
    }
  }
  // Screened at σ as configured (see the factors below); the noise scale learns from the kept.
  const SatelliteScreenResult pr_screen = screenSatellites(e_pr, H_pr, groups, w_pr, P_pred, kSatelliteGateSigma);
  updateNoiseScale(&pr_noise_scale, epoch.t_ns, pr_screen.keep, sats, e_pr, H_pr, w_pr, groups, P_pred);
  // The screen, the factors, their robust loss and the filter covariance keep the σ as
  // configured: weighting by the learnt scale lets the MEMS IMU drift, and a screen or
  // loss widened by it lets NLOS satellites in (UrbanNav M8T: 9.1 / 5.0 m against
  // 78 / 48 m real time, docs/estimator.md). The scale makes the output covariance
  // honest instead (a consider term from it, below).
  auto rows = std::make_shared<SatelliteRows>();
  summary.gnss_noise_scale = pr_noise_scale.scale();
  for (int i = 0; i < n; ++i) {
    if (pr_screen.keep[i]) rows->pseudoranges.push_back(pr[i]);
  }
  // Range rates: one drift for all satellites; a satellite whose pseudorange failed
  // (NLOS) keeps its Doppler only if that passes on its own.
  const int nr = static_cast<int>(rr.size());
  Eigen::VectorXd e_rr(nr), w_rr(nr);
  Eigen::MatrixXd H_rr = Eigen::MatrixXd::Zero(nr, 15);
  for (int k = 0; k < nr; ++k) {
    const Eigen::Vector3d u = (rr[k].p_w_sat_m - p_ant).normalized();
    w_rr(k) = 1.0 / rr[k].sigma_mps;
    e_rr(k) = (rr[k].y_mps - u.dot(rr[k].v_w_sat_mps - v_ant)) * w_rr(k);
    H_rr.block<1, 3>(k, kIdxV) = u.transpose() * w_rr(k);
    H_rr.block<1, 3>(k, kIdxTheta) = u.transpose() * J_vant_theta * w_rr(k);
  }
  const std::vector<int> rr_groups(nr, 0);
  const SatelliteScreenResult rr_screen = screenSatellites(e_rr, H_rr, rr_groups, w_rr, P_pred, kSatelliteGateSigma);
  std::vector<const gnss::SatelliteMeasurement*> rr_sats;
  rr_sats.reserve(nr);
  for (int k = 0; k < nr; ++k) rr_sats.push_back(sats[rr_sat[k]]);
  updateNoiseScale(&rr_noise_scale, epoch.t_ns, rr_screen.keep, rr_sats, e_rr, H_rr, w_rr, rr_groups, P_pred);
  std::vector<bool> used(n, false);
  for (int i = 0; i < n; ++i) used[i] = pr_screen.keep[i];
  for (int k = 0; k < nr; ++k) {
    if (!rr_screen.keep[k]) continue;
    rows->range_rates.push_back(rr[k]);
    used[rr_sat[k]] = true;
  }
  summary.satellites_used = static_cast<int>(std::count(used.begin(), used.end(), true));
  summary.satellites_excluded = pr_screen.excluded + rr_screen.excluded;
  summary.nis = pr_screen.nis;

  const bool accept = !rows->empty();
  // Disputed: most satellites failed, among enough for a position of their own (a canyon
  // of two or three with one NLOS must not restart into a state no epoch can start).
  const bool disputed =
      PseudorangeFactor::residualCount(pr) >= 3 && pr_screen.excluded > static_cast<int>(rows->pseudoranges.size());
  disputed_satellite_epochs = disputed ? disputed_satellite_epochs + 1 : 0;
  if (disputed) {
    disputed_fix_t_ns.push_back(epoch.t_ns);
    if (disputed_fix_t_ns.size() > kMaxDisputedFixes) disputed_fix_t_ns.pop_front();
  }
  if (disputed_satellite_epochs >= kDisputedEpochsToRestart) {
    reset("satellites disagree with the state for " + std::to_string(kDisputedEpochsToRestart) +
              " epochs: start again from single-epoch positions",
          &summary);
    disputed_satellite_epochs = 0;
    out->push_back(summary);
    return;
  }
  if (!accept) {
    ++counters.gnss_gated;
    summary.rejection_reason = pr_screen.excluded + rr_screen.excluded > 0 ? "every satellite failed the screen"
                                                                           : "too few satellites for a row";
  }
  addNode(epoch.t_ns, std::nullopt, true, &summary, std::move(pre), accept ? rows : nullptr);
  if (summary.reset) {
    out->push_back(summary);
    return;
  }
  summary.fix_accepted = accept;
  summary.status = accept ? EstimateStatus::kFused : EstimateStatus::kPropagating;
  if (accept) {
    // The receiver error that persists from epoch to epoch (multipath, NLOS, the
    // atmosphere's residual) is not averaged away by the window: as for fixes, the
    // output carries the epoch's own position covariance at the learnt scatter (a
    // consider term, estimator_output.cc), kept through epochs whose geometry has no
    // position of its own.
    const std::optional<Eigen::Matrix3d> epoch_cov = epochPositionCovariance(rows->pseudoranges, p_ant);
    if (epoch_cov) receiver_cov_w_m2 = std::max(1.0, pr_noise_scale.lambda()) * *epoch_cov;
    satellite_vel_cov_scale = rr_noise_scale.scale();
    last_fix_quality = 5;  // code pseudoranges: RTKLIB's "single" class
    ++fixes_since_start;
    last_accepted_fix_t_ns = epoch.t_ns;
    ++counters.gnss_accepted;
  }
  out->push_back(summary);
}

}  // namespace rtfgo

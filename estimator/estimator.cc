// Estimator: input validation, cold start, chi^2 gating, outage nodes and the
// real-time (IMU-propagated) output around the FixedLagSmoother.
#include "rtfgo/estimator.h"

#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <optional>

#include "estimator/geodesy.h"
#include "estimator/fix_screen.h"
#include "estimator/gnss_noise_scale.h"
#include "estimator/imu_buffer.h"
#include "estimator/initializer.h"
#include "estimator/mount_calibration.h"
#include "estimator/sample_checks.h"
#include "estimator/math/so3.h"
#include "estimator/smoother.h"

namespace rtfgo {
namespace {

constexpr double kMaxExtrapolation_s = 0.1;
constexpr double kZuptMaxSpeed_mps = 0.5;  // state speed below which a quiet IMU means standing still
// Horizontal acceleration (attitude-compensated, ImuBuffer::horizontalAccel) above
// which the vehicle is pulling away or braking, not standing: ~3 sigma of what the
// tilt and bias errors of a converged state show at rest (g * 0.3 deg = 0.05 m/s^2).
constexpr double kZuptMaxAccel_mps2 = 0.15;
// Fixes accepted after a (re)start before the chi^2 gate applies: until the window
// has converged its predicted covariance is not trustworthy enough to reject with.
constexpr int kGateWarmupFixes = 10;

}  // namespace

struct Estimator::Impl {
  explicit Impl(const EstimatorOptions& o)
      : options(o), screen(o), noise_scale(o), mount(o.R_v_b, o.nhc_mount_time_constant_s, o.l_b_nhc_m, o.nhc_mount_calibration, o.nhc_point_calibration) {}

  EstimatorOptions options;
  FixScreen screen;  // absolute chi^2 gate + fix-to-fix step test (fix_screen.h)
  GnssNoiseScale noise_scale;  // online receiver-covariance scale (gnss_noise_scale.h); kept across resets
  MountCalibration mount;  // online R_v_b refinement for the NHC (mount_calibration.h)
  std::optional<std::pair<TimeNs, Eigen::Vector3d>> last_accepted_z;  // previous accepted fix (antenna, world)
  LocalFrame frame;
  Eigen::Vector3d g_w = Eigen::Vector3d(0, 0, -9.80665);
  ImuBuffer imu;
  std::unique_ptr<Initializer> init;
  std::unique_ptr<FixedLagSmoother> smoother;
  std::deque<GnssFix> pending;
  TimeNs last_fix_t_ns = std::numeric_limits<TimeNs>::min();     // newest fix received
  TimeNs last_accepted_fix_t_ns = std::numeric_limits<TimeNs>::min();
  bool newest_node_fused = false;
  int consecutive_high_nis = 0;
  int fixes_since_start = 0;  // accepted fixes since the last (re)initialization
  std::deque<InitFix> recent_fixes;  // last fixes received (accepted or not), for re-anchoring
  std::shared_ptr<Preintegration> prop;  // newest node -> newest IMU sample
  Counters counters;
  UpdateSummary last_summary;
  double newest_state_cost = 0.0;  // the newest node's own cost after the last update (EstimateLatency::state_cost)
  std::optional<Estimate> finished_at;  // the current estimate when finish() ended the stream
  std::vector<Estimate> smoothed_out;
  std::vector<Estimate> finals;

  Estimate toEstimate(const NavState& x, const Matrix15d& P, EstimateStatus status, EstimateKind kind) const {
    Estimate e;
    e.t_ns = x.t_ns;
    e.status = status;
    e.kind = kind;
    e.q_w_b = x.q_w_b;
    // States live on the IMU clock: the state stamped t is the vehicle at GNSS time
    // t − t_d, so the position at GNSS time t is t_d later (first order, as in
    // GnssPositionTimeOffsetFactor; attitude and velocity change by ω t_d and a t_d,
    // which are not applied).
    e.p_w_b = x.p_w_b + x.q_w_b * options.l_b_out_m + timeOffset() * x.v_w;
    if (frame.valid()) frame.toLlh(e.p_w_b, &e.lat_deg, &e.lon_deg, &e.h_m);
    e.v_w = x.v_w;
    e.b_a = x.b_a;
    e.b_g = x.b_g;
    e.cov_p_m2 = P.block<3, 3>(kIdxP, kIdxP);
    e.cov_theta_rad2 = P.block<3, 3>(kIdxTheta, kIdxTheta);
    e.cov_v_m2ps2 = P.block<3, 3>(kIdxV, kIdxV);
    e.latency.measurement_t_ns = last_accepted_fix_t_ns == std::numeric_limits<TimeNs>::min() ? 0 : last_accepted_fix_t_ns;
    e.latency.solve_time_s = last_summary.total_time_s;
    e.latency.iterations = last_summary.iterations;
    e.latency.window_size = last_summary.window_size;
    e.latency.tau = options.smoothing_latency;
    e.latency.lag_s = options.lag_s;
    e.latency.since_last_fix_s = last_accepted_fix_t_ns == std::numeric_limits<TimeNs>::min()
                                     ? std::numeric_limits<double>::infinity()
                                     : nsToSeconds(x.t_ns - last_accepted_fix_t_ns);
    e.latency.fixes_rejected = static_cast<int>(counters.gnss_gated);
    e.latency.state_cost = newest_state_cost;  // current: the state it propagates from
    return e;
  }

  // Status of a released node: fused (an accepted fix is attached) or propagating
  // (IMU/motion only); kNoSolution for a node released by the end of its window
  // (reset, re-anchor, end of stream) more than max_propagation_s after the window's
  // last accepted fix: no later fix of that window bridges it, so it is a pure
  // IMU extrapolation, as the real-time output would say.
  EstimateStatus releasedStatus(const NodeOutput& n, TimeNs unbridged_after_ns) const {
    if (n.has_fix) return EstimateStatus::kFused;
    if (unbridged_after_ns != std::numeric_limits<TimeNs>::min() &&
        nsToSeconds(n.x.t_ns - unbridged_after_ns) > options.max_propagation_s) {
      return EstimateStatus::kNoSolution;
    }
    return EstimateStatus::kPropagating;
  }

  void collectOutputs(TimeNs unbridged_after_ns = std::numeric_limits<TimeNs>::min()) {
    for (const NodeOutput& n : smoother->takeSmoothed()) {
      Estimate e = toEstimate(n.x, n.P, releasedStatus(n, unbridged_after_ns), EstimateKind::kSmoothed);
      e.state_id = n.id;
      e.latency.refined_epochs = n.refined_epochs;
      e.latency.state_cost = n.state_cost;
      smoothed_out.push_back(e);
    }
    for (const NodeOutput& n : smoother->takeFinal()) {
      Estimate e = toEstimate(n.x, n.P, releasedStatus(n, unbridged_after_ns), EstimateKind::kFinal);
      e.state_id = n.id;
      e.latency.refined_epochs = n.refined_epochs;
      e.latency.state_cost = n.state_cost;
      finals.push_back(e);
    }
  }

  // Ends the window (reset, re-anchor, end of stream): every node is released.
  void releaseWindow() {
    smoother->finish();
    const FixedLagSmoother::RefineResult& r = smoother->lastRefine();
    if (r.stages > 0) {
      ++(r.applied ? counters.refinements : counters.refinements_failed);
      counters.refine_iterations += r.iterations;
    }
    collectOutputs(last_accepted_fix_t_ns);
  }

  // Earth rate seen by the gyro, in the body frame of the newest state (zero unless
  // earth_rotation): w_ie_b = R_w_bᵀ ω_ie_w, ω_ie_w at the origin latitude. The
  // compensation is on the rates only (the Coriolis term, ~2e-3 m/s^2 at 10 m/s, is
  // below MEMS accelerometer noise and is not modelled).
  Eigen::Vector3d earthRateBody() const {
    if (!options.earth_rotation || !smoother || !smoother->initialized()) return Eigen::Vector3d::Zero();
    return smoother->newest().q_w_b.conjugate() * earthRateEnu(frame.lat0_deg());
  }

  double timeOffset() const { return smoother ? smoother->timeOffset() : options.time_offset_s; }

  // Antenna position the fix of the state's stamp sees (GnssPositionTimeOffsetFactor):
  // p + R l + t_d (v + R (ω × l)), ω the body rate at the epoch.
  Eigen::Vector3d antennaAtFix(const NavState& x, const Eigen::Vector3d& w_b) const {
    const Eigen::Vector3d l = smoother->leverArm();
    return x.p_w_b + x.q_w_b * l + timeOffset() * (x.v_w + x.q_w_b * w_b.cross(l));
  }

  void resetPropagation() {
    const NavState& x = smoother->newest();
    prop = std::make_shared<Preintegration>(x.b_a, x.b_g, options.imu);
    if (!imu.empty() && imu.newest() > x.t_ns) imu.integrate(x.t_ns, imu.newest(), prop.get(), earthRateBody());
  }

  std::shared_ptr<Preintegration> preintegrate(TimeNs t1_ns) const {
    const NavState& x = smoother->newest();
    auto pre = std::make_shared<Preintegration>(x.b_a, x.b_g, options.imu);
    imu.integrate(x.t_ns, t1_ns, pre.get(), earthRateBody());
    return pre;
  }

  void reset(const std::string& why, UpdateSummary* summary) {
    if (smoother) {
      releaseWindow();
      smoother->clear();
    }
    init->reset();
    prop.reset();
    screen.clear();
    last_accepted_z.reset();
    consecutive_high_nis = 0;
    ++counters.resets;
    summary->reset = true;
    summary->reset_reason = why;
  }

  // The zero-velocity decision for a new node at t (`pre`: newest node -> t). All of:
  //  * a slow newest state (< kZuptMaxSpeed_mps): constant-velocity driving on a
  //    smooth road is as quiet as standing still for the IMU alone;
  //  * a quiet IMU over init_static_s (ImuBuffer::isStationary: gyro rms, std of |f|);
  //  * a slow IMU prediction at t (< kZuptMaxSpeed_mps);
  //  * no horizontal acceleration through the predicted attitude and accel bias
  //    (ImuBuffer::horizontalAccel over init_static_s below kZuptMaxAccel_mps2, or 3x
  //    the white noise of the window mean if larger). A smooth pull-away keeps |f| ~ g
  //    and the gyro quiet; once one ZUPT has pinned the state at rest the speed tests
  //    pass as well (0.3 m/s^2 is 0.3 m/s after a 1 s node interval), so without this
  //    test each node's ZUPT held the velocity down through the whole pull-away.
  // Creeping at constant speed below kZuptMaxSpeed_mps stays invisible to the IMU.
  bool stationaryAt(TimeNs t_ns, const std::shared_ptr<Preintegration>& pre) const {
    const double window_s = options.init_static_s;
    if (smoother->newest().v_w.norm() >= kZuptMaxSpeed_mps ||
        !imu.isStationary(t_ns, window_s, options.stationary_gyro_radps, options.stationary_accel_mps2,
                          options.imu.gyro_white_radps_sqrthz, options.imu.accel_white_mps2_sqrthz)) {
      return false;
    }
    NavState x_pred;
    Matrix15d P_pred;
    smoother->predict(pre, &x_pred, &P_pred);
    if (x_pred.v_w.norm() >= kZuptMaxSpeed_mps) return false;
    const double a_h = imu.horizontalAccel(t_ns, window_s, x_pred.q_w_b, x_pred.b_a, g_w);
    const double a_thr =
        std::max(kZuptMaxAccel_mps2, 3.0 * options.imu.accel_white_mps2_sqrthz / std::sqrt(std::max(window_s, 1e-3)));
    return a_h >= 0.0 && a_h < a_thr;
  }

  // Adds a node at t (GNSS epoch with an optional accepted fix, or an outage node).
  // `pre` is the preintegration from the newest node to t_ns when the caller has it
  // already (the gate of a GNSS epoch); otherwise it is computed here.
  void addNode(TimeNs t_ns, const std::optional<GnssMeasurement>& gnss, bool is_gnss_epoch, UpdateSummary* summary,
               std::shared_ptr<Preintegration> pre = nullptr) {
    NodeInput in;
    in.t_ns = t_ns;
    in.pre = pre ? std::move(pre) : preintegrate(t_ns);
    in.gnss = gnss;
    in.is_gnss_epoch = is_gnss_epoch;
    in.w_b_radps = imu.at(t_ns).w_b - smoother->newest().b_g;
    in.zupt = options.zupt && stationaryAt(t_ns, in.pre);
    smoother->addNode(in, summary);
    ++counters.nodes;
    newest_node_fused = gnss.has_value();
    summary->t_ns = t_ns;
    summary->from_gnss = is_gnss_epoch;
    last_summary = *summary;
    newest_state_cost = smoother->initialized() ? smoother->newestStateCost() : 0.0;
    const NavState& x = smoother->newest();
    const bool finite = x.p_w_b.allFinite() && x.v_w.allFinite() && x.q_w_b.coeffs().allFinite();
    if (!summary->solver_usable || !finite) {
      reset(!finite ? "non-finite state" : "solver failure: " + summary->termination, summary);
      return;
    }
    collectOutputs();
    resetPropagation();
    imu.dropBefore(t_ns - secondsToNs(std::max(2.0, 2.0 * options.init_static_s)));
  }

  // Feeds the GNSS velocity between this accepted fix and the previous one (antenna
  // displacement / Δt, minus the lever-arm term ω × l) in the newest state's body
  // frame, with the mean rate over the interval, to the mount calibration; the refined
  // R_v_b and NHC point go to the NHC of the next nodes.
  void calibrateMount(TimeNs t_ns, const Eigen::Vector3d& z_w) {
    const auto prev = last_accepted_z;
    last_accepted_z = std::make_pair(t_ns, z_w);
    if (!options.nhc || !(options.nhc_mount_calibration || options.nhc_point_calibration) || !prev ||
        fixes_since_start < kGateWarmupFixes)
      return;
    const double dt_s = nsToSeconds(t_ns - prev->first);
    if (!(dt_s > 0.0)) return;
    const NavState& x = smoother->newest();
    Eigen::Vector3d f_mean, w_mean;
    if (!imu.mean(prev->first, t_ns, &f_mean, &w_mean)) w_mean = imu.at(t_ns).w_b;
    const Eigen::Vector3d w_b = w_mean - x.b_g;
    const Eigen::Vector3d v_ant_w = (z_w - prev->second) / dt_s;
    const Eigen::Vector3d v_b = x.q_w_b.conjugate() * v_ant_w - w_b.cross(smoother->leverArm());
    if (mount.observe(v_b, x.q_w_b.conjugate() * x.v_w, w_b, dt_s, timeOffset())) {
      smoother->setVehicleRotation(mount.R_v_b());
      smoother->setNhcPoint(mount.l_b_nhc());
    }
  }

  bool silentTooLong(TimeNs t_ns) const {
    return nsToSeconds(t_ns - last_accepted_fix_t_ns) > options.reanchor_outage_s;
  }

  // Outage nodes keep preintegration intervals bounded during GNSS outages (until
  // the outage is so long that the next fix will re-anchor anyway).
  void addOutageNodes(TimeNs until_ns, std::vector<UpdateSummary>* out) {
    const TimeNs step = secondsToNs(options.max_node_interval_s);
    while (smoother && smoother->initialized() && until_ns - smoother->newestTime() >= step + step / 2 &&
           !silentTooLong(smoother->newestTime() + step)) {
      UpdateSummary s;
      addNode(smoother->newestTime() + step, std::nullopt, false, &s);
      s.status = EstimateStatus::kPropagating;
      out->push_back(s);
    }
  }

  // The fix's position covariance in the world frame: receiver × gnss_cov_scale,
  // floored per axis, × `scale` (the online noise scale, gnss_noise_scale.h, learnt
  // against the floored covariance: the floor must not swallow it).
  Eigen::Matrix3d fixCovariance(const GnssFix& fix, double scale) const {
    const Eigen::Matrix3d R = frame.R_w_enuAt(fix.lat_deg, fix.lon_deg);
    Eigen::Matrix3d C = options.gnss_cov_scale * fix.cov_enu_m2;
    const double floor2 = options.gnss_min_sigma_m * options.gnss_min_sigma_m;
    for (int k = 0; k < 3; ++k) C(k, k) = std::max(C(k, k), floor2);
    return scale * (R * C * R.transpose());
  }

  GnssMeasurement measurement(const GnssFix& fix) const {
    GnssMeasurement m;
    m.z_w = frame.toEnu(fix.lat_deg, fix.lon_deg, fix.h_m);
    const Eigen::Matrix3d R = frame.R_w_enuAt(fix.lat_deg, fix.lon_deg);
    m.cov_w_m2 = fixCovariance(fix, noise_scale.scale());
    if (fix.has_velocity) {
      m.has_velocity = true;
      m.z_v_w = R * fix.v_enu_mps;
      m.cov_v_w = R * (options.gnss_velocity_cov_scale * fix.cov_v_enu_m2ps2) * R.transpose();
      m.cov_v_w.diagonal() = m.cov_v_w.diagonal().cwiseMax(1e-4);
    }
    m.w_b_radps = imu.at(fix.t_ns).w_b;
    return m;
  }

  // Restarts the window at `fix` after a long outage or a run of gated fixes: the
  // position comes from the fix, velocity from the last two fixes (if recent),
  // attitude and biases from the IMU prediction with widened uncertainty.
  // velocity_from_fixes: replace the predicted velocity by the last two fixes' (when the
  // prediction is not known to move like the fixes); otherwise keep the prediction's.
  void reanchor(const GnssFix& fix, const GnssMeasurement& m, const std::string& why, bool velocity_from_fixes,
                UpdateSummary* summary) {
    const auto t0 = std::chrono::steady_clock::now();
    NavState x;
    Matrix15d P;
    smoother->predict(preintegrate(fix.t_ns), &x, &P);
    x.t_ns = fix.t_ns;
    double sv = std::max(0.2, std::sqrt(P.block<3, 3>(kIdxV, kIdxV).diagonal().maxCoeff()));
    if (velocity_from_fixes) sv = 5.0;
    if (velocity_from_fixes && recent_fixes.size() >= 2) {
      const InitFix& a = recent_fixes[recent_fixes.size() - 2];
      const InitFix& b = recent_fixes.back();
      const double dt = nsToSeconds(b.t_ns - a.t_ns);
      if (dt > 0.05 && dt < 3.0) {
        x.v_w = (b.z_w - a.z_w) / dt;
        sv = std::sqrt((a.cov_w_m2.trace() + b.cov_w_m2.trace()) / 3.0) / dt + 1.0;
      }
    }
    if (m.has_velocity) {
      x.v_w = m.z_v_w;
      sv = 0.5;
    }
    x.p_w_b += m.z_w - antennaAtFix(x, m.w_b_radps);  // the fix's antenna position
    Matrix15d P0 = Matrix15d::Zero();
    P0.block<3, 3>(kIdxP, kIdxP) = m.cov_w_m2;
    P0.block<3, 3>(kIdxTheta, kIdxTheta) = P.block<3, 3>(kIdxTheta, kIdxTheta);
    P0.block<3, 3>(kIdxTheta, kIdxTheta).diagonal() = P0.block<3, 3>(kIdxTheta, kIdxTheta).diagonal().cwiseMax(0.1 * 0.1);
    P0.block<3, 3>(kIdxV, kIdxV).diagonal().setConstant(sv * sv);
    P0.block<6, 6>(kIdxBa, kIdxBa) = P.block<6, 6>(kIdxBa, kIdxBa);
    releaseWindow();
    smoother->initialize(x, P0, true, m);
    fixes_since_start = 1;
    consecutive_high_nis = 0;
    ++counters.resets;
    summary->reset = true;
    summary->reset_reason = "re-anchored at a fix: " + why;
    summary->fix_accepted = true;
    summary->state_id = smoother->newestId();
    summary->window_size = smoother->windowSize();
    summary->status = EstimateStatus::kFused;
    summary->total_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    last_summary = *summary;
    newest_state_cost = smoother->initialized() ? smoother->newestStateCost() : 0.0;
    last_accepted_fix_t_ns = fix.t_ns;
    newest_node_fused = true;
    ++counters.gnss_accepted;
    collectOutputs();
    resetPropagation();
    imu.dropBefore(fix.t_ns - secondsToNs(std::max(2.0, 2.0 * options.init_static_s)));
  }

  // Screens and applies one fix, then records it for the next fix's step test.
  void processFix(const GnssFix& fix, std::vector<UpdateSummary>* out) {
    const GnssMeasurement m = applyFix(fix, out);
    if (smoother && smoother->initialized() && smoother->newestTime() == fix.t_ns) {
      const NavState& x = smoother->newest();
      screen.remember(fix.t_ns, m.z_w, antennaAtFix(x, m.w_b_radps));
    }
  }

  GnssMeasurement applyFix(const GnssFix& fix, std::vector<UpdateSummary>* out) {
    UpdateSummary summary;
    summary.t_ns = fix.t_ns;
    summary.from_gnss = true;
    if (!frame.valid()) {
      frame = LocalFrame(fix.lat_deg, fix.lon_deg, fix.h_m);
      g_w = Eigen::Vector3d(0.0, 0.0, -normalGravity(fix.lat_deg, fix.h_m));
      init = std::make_unique<Initializer>(options, g_w);
      smoother = std::make_unique<FixedLagSmoother>(options, g_w);
    }
    GnssMeasurement m = measurement(fix);
    recent_fixes.push_back(InitFix{fix.t_ns, m.z_w, m.cov_w_m2, m.has_velocity, m.z_v_w});
    if (recent_fixes.size() > 3) recent_fixes.pop_front();
    if (!smoother->initialized()) {
      InitFix f{fix.t_ns, m.z_w, m.cov_w_m2, m.has_velocity, m.z_v_w};
      std::optional<InitResult> r = init->addFix(f, imu);
      if (!r) {
        summary.status = EstimateStatus::kInitializing;
        summary.rejection_reason = "initializing";
        out->push_back(summary);
        return m;
      }
      // The initializer places the IMU at the fix with the configured lever arm; the
      // fix sees the antenna of the lever arm in use, t_d later (antennaAtFix).
      r->x0.p_w_b += m.z_w - antennaAtFix(r->x0, m.w_b_radps);
      const auto t0 = std::chrono::steady_clock::now();
      smoother->initialize(r->x0, r->P0, true, m);
      fixes_since_start = 1;
      last_accepted_fix_t_ns = fix.t_ns;
      newest_node_fused = true;
      summary.fix_accepted = true;
      summary.state_id = smoother->newestId();
      summary.window_size = smoother->windowSize();
      summary.total_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      summary.status = EstimateStatus::kFused;
      last_summary = summary;
      newest_state_cost = smoother->initialized() ? smoother->newestStateCost() : 0.0;
      ++counters.gnss_accepted;
      collectOutputs();
      resetPropagation();
      out->push_back(summary);
      return m;
    }
    if (fix.t_ns <= smoother->newestTime()) {
      summary.rejection_reason = "fix older than the newest state";
      ++counters.gnss_rejected_input;
      out->push_back(summary);
      return m;
    }
    addOutageNodes(fix.t_ns, out);
    if (!smoother->initialized()) return m;  // an outage node failed and reset the session
    // Screening against the IMU prediction (antenna position): absolute chi^2 gate
    // and fix-to-fix step test (fix_screen.h).
    NavState x_pred;
    Matrix15d P_pred;
    std::shared_ptr<Preintegration> pre = preintegrate(fix.t_ns);  // reused by the node below
    smoother->predict(pre, &x_pred, &P_pred);
    const Eigen::Matrix3d R_w_b = x_pred.q_w_b.toRotationMatrix();
    Eigen::Matrix<double, 3, 15> H = Eigen::Matrix<double, 3, 15>::Zero();
    H.block<3, 3>(0, kIdxP).setIdentity();
    const Eigen::Vector3d l_b_ant = smoother->leverArm();
    const double t_d = timeOffset();
    H.block<3, 3>(0, kIdxTheta) = -R_w_b * (so3::hat(l_b_ant) + t_d * so3::hat(m.w_b_radps.cross(l_b_ant)));
    H.block<3, 3>(0, kIdxV) = t_d * Eigen::Matrix3d::Identity();
    const Eigen::Vector3d p_ant_pred_w = antennaAtFix(x_pred, m.w_b_radps);
    const Eigen::Vector3d nu = m.z_w - p_ant_pred_w;
    const Eigen::Matrix3d HPHt = H * P_pred * H.transpose();
    const Eigen::Matrix3d S = HPHt + m.cov_w_m2;
    summary.nis = nu.dot(S.ldlt().solve(nu));
    // The noise scale learns from every screened fix, against the covariance as
    // configured (m.cov_w_m2 carries the scale learnt from the fixes before).
    noise_scale.update(fix.t_ns, nu, HPHt, fixCovariance(fix, 1.0));
    const bool gate_on = options.gnss_chi2_gate > 0.0 && fixes_since_start >= kGateWarmupFixes;
    const FixDecision d =
        screen.decide(gate_on ? std::optional<double>(summary.nis) : std::nullopt,
                      screen.stepNis(fix.t_ns, m.z_w, p_ant_pred_w, smoother->newestCovariance().block<3, 3>(kIdxV, kIdxV)),
                      nsToSeconds(fix.t_ns - last_accepted_fix_t_ns));
    if (d.action == FixAction::kReanchor) {
      reanchor(fix, m, d.reason, !d.motion_verified, &summary);
      out->push_back(summary);
      return m;
    }
    const bool accept = d.action == FixAction::kAccept;
    if (!accept) {
      ++counters.gnss_gated;
      summary.rejection_reason = d.reason;
    }
    addNode(fix.t_ns, accept ? std::optional<GnssMeasurement>(m) : std::nullopt, true, &summary, std::move(pre));
    if (summary.reset) {
      out->push_back(summary);
      return m;
    }
    summary.fix_accepted = accept;
    summary.status = accept ? EstimateStatus::kFused : EstimateStatus::kPropagating;
    if (accept) {
      ++fixes_since_start;
      last_accepted_fix_t_ns = fix.t_ns;
      ++counters.gnss_accepted;
      calibrateMount(fix.t_ns, m.z_w);
      consecutive_high_nis = summary.nis > options.nis_reset_threshold ? consecutive_high_nis + 1 : 0;
      if (consecutive_high_nis >= options.nis_reset_epochs) {
        reset("persistent inconsistency: NIS above " + std::to_string(options.nis_reset_threshold), &summary);
      }
    }
    out->push_back(summary);
    return m;
  }

  void process(std::vector<UpdateSummary>* out) {
    while (!pending.empty() && !imu.empty() && imu.newest() >= pending.front().t_ns) {
      const GnssFix fix = pending.front();
      pending.pop_front();
      processFix(fix, out);
    }
    // Outage nodes only when no fix is waiting and the IMU is well past the next epoch.
    if (pending.empty() && !imu.empty()) addOutageNodes(imu.newest(), out);
  }
};

Estimator::Estimator(const EstimatorOptions& options) : impl_(std::make_unique<Impl>(options)) {}
Estimator::~Estimator() = default;

Result<std::unique_ptr<Estimator>> Estimator::create(const EstimatorOptions& options) {
  Status s = options.validate();
  if (!s.ok()) return s;
  return std::unique_ptr<Estimator>(new Estimator(options));
}

Result<std::vector<UpdateSummary>> Estimator::addImu(const ImuSample& s) {
  Impl& m = *impl_;
  Status bad = checkImuSample(s, !m.imu.empty(), m.imu.empty() ? 0 : m.imu.newest());
  if (!bad.ok()) {
    ++m.counters.imu_rejected;
    return bad;
  }
  m.finished_at.reset();  // data after finish() starts the stream again
  std::vector<UpdateSummary> out;
  if (!m.imu.empty() && nsToSeconds(s.t_ns - m.imu.newest()) > m.options.max_imu_gap_s && m.smoother &&
      m.smoother->initialized()) {
    // The IMU chain is broken: nothing can be propagated across; start over from GNSS.
    UpdateSummary r;
    r.t_ns = s.t_ns;
    m.reset("IMU gap of " + std::to_string(nsToSeconds(s.t_ns - m.imu.newest())) + " s", &r);
    out.push_back(r);
  }
  const TimeNs prev_t = m.imu.empty() ? s.t_ns : m.imu.newest();
  const ImuSample prev = m.imu.empty() ? s : m.imu.back();
  m.imu.push(s);
  ++m.counters.imu_accepted;
  if (m.init) m.init->observeImu(m.imu);
  if (m.prop && s.t_ns > prev_t) {
    m.prop->integrate(nsToSeconds(s.t_ns - prev_t), 0.5 * (prev.f_b + s.f_b),
                      0.5 * (prev.w_b + s.w_b) - m.earthRateBody());
  }
  m.process(&out);
  return out;
}

Result<std::vector<UpdateSummary>> Estimator::addGnss(const GnssFix& fix) {
  Impl& m = *impl_;
  Status bad = checkGnssFix(fix, m.last_fix_t_ns != std::numeric_limits<TimeNs>::min(), m.last_fix_t_ns);
  if (!bad.ok()) {
    ++m.counters.gnss_rejected_input;
    return bad;
  }
  m.finished_at.reset();
  m.last_fix_t_ns = fix.t_ns;
  m.pending.push_back(fix);
  std::vector<UpdateSummary> out;
  m.process(&out);
  return out;
}

Estimate Estimator::current() const {
  return impl_->imu.empty() ? current(0) : current(impl_->imu.newest());
}

Estimate Estimator::current(TimeNs t_ns) const {
  const Impl& m = *impl_;
  if (m.finished_at) {
    // The stream has ended: the last real-time estimate stays readable at its own
    // time; any other time has no solution.
    Estimate e = *m.finished_at;
    if (t_ns != e.t_ns) {
      e.t_ns = t_ns;
      e.status = EstimateStatus::kNoSolution;
    }
    return e;
  }
  if (!m.smoother || !m.smoother->initialized()) {
    Estimate e;
    e.t_ns = t_ns;
    e.status = m.frame.valid() ? EstimateStatus::kInitializing : EstimateStatus::kNoSolution;
    return e;
  }
  const NavState& node = m.smoother->newest();
  NavState x;
  Matrix15d P;
  EstimateStatus status = EstimateStatus::kPropagating;
  if (t_ns <= node.t_ns) {
    x = node;
    P = m.smoother->newestCovariance();
    if (t_ns == node.t_ns && m.newest_node_fused) status = EstimateStatus::kFused;
    if (t_ns < node.t_ns) status = EstimateStatus::kNoSolution;  // the past: ask for smoothed states
  } else if (m.prop && !m.imu.empty() && t_ns == m.imu.newest()) {
    m.smoother->predict(m.prop, &x, &P);
  } else if (m.prop && !m.imu.empty() && t_ns > m.imu.newest()) {
    // Just past the newest sample: extend the running preintegration with the
    // last measurement held (O(1), the common real-time query).
    if (nsToSeconds(t_ns - m.imu.newest()) > kMaxExtrapolation_s) {
      Estimate e;
      e.t_ns = t_ns;
      e.status = EstimateStatus::kNoSolution;
      return e;
    }
    auto ext = std::make_shared<Preintegration>(*m.prop);
    ext->integrate(nsToSeconds(t_ns - m.imu.newest()), m.imu.back().f_b, m.imu.back().w_b - m.earthRateBody());
    m.smoother->predict(ext, &x, &P);
  } else {
    m.smoother->predict(m.preintegrate(t_ns), &x, &P);  // between the newest node and sample
  }
  x.t_ns = t_ns;
  if (nsToSeconds(t_ns - m.last_accepted_fix_t_ns) > m.options.max_propagation_s) status = EstimateStatus::kNoSolution;
  Estimate e = m.toEstimate(x, P, status, EstimateKind::kCurrent);
  if (status == EstimateStatus::kFused) e.state_id = m.smoother->newestId();
  return e;
}

std::vector<Estimate> Estimator::takeSmoothed() {
  std::vector<Estimate> out;
  out.swap(impl_->smoothed_out);
  return out;
}

void Estimator::finish() {
  Impl& m = *impl_;
  if (m.smoother && m.smoother->initialized()) {
    m.finished_at = current();
    m.releaseWindow();
  }
}

const std::vector<Estimate>& Estimator::finalStates() const { return impl_->finals; }
bool Estimator::hasOrigin() const { return impl_->frame.valid(); }
void Estimator::origin(double* lat_deg, double* lon_deg, double* h_m) const {
  *lat_deg = impl_->frame.lat0_deg();
  *lon_deg = impl_->frame.lon0_deg();
  *h_m = impl_->frame.h0_m();
}
const EstimatorOptions& Estimator::options() const { return impl_->options; }
Estimator::Counters Estimator::counters() const { return impl_->counters; }
Eigen::Vector3d Estimator::mountCorrection() const { return impl_->mount.correction(); }

Eigen::Vector3d Estimator::nhcPoint() const { return impl_->mount.l_b_nhc(); }

double Estimator::timeOffset() const {
  return impl_->smoother ? impl_->smoother->timeOffset() : impl_->options.time_offset_s;
}

Eigen::Vector3d Estimator::antennaLeverArm() const {
  return impl_->smoother ? impl_->smoother->leverArm() : impl_->options.l_b_ant_m;
}

}  // namespace rtfgo

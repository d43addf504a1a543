#include "sim/simulator.h"

#include "sim/rng.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <random>
#include <string>

namespace rtfgo::sim {

namespace {

enum Stream : std::uint32_t { kTiming = 1, kImu = 2, kGnss = 3 };

bool finitePositive(double x) { return std::isfinite(x) && x > 0.0; }

TruthState toTruth(TimeNs t_ns, const Kinematics& k, const Eigen::Vector3d& b_a, const Eigen::Vector3d& b_g) {
  TruthState s;
  s.t_ns = t_ns;
  s.q_w_b = k.q_w_b;
  s.p_w_b = k.p_w_b;
  s.v_w = k.v_w;
  s.b_a = b_a;
  s.b_g = b_g;
  return s;
}

}  // namespace

Status SimOptions::validate() const {
  const auto bad = [](const std::string& what) { return Status(StatusCode::kInvalidArgument, what); };
  if (!finitePositive(duration_s)) return bad("duration_s must be > 0");
  if (!std::isfinite(start_gps_s) || start_gps_s < 0.0 || std::floor(start_gps_s) != start_gps_s)
    return bad("start_gps_s must be a whole, non-negative second");
  if (!finitePositive(imu_rate_hz) || !finitePositive(gnss_rate_hz)) return bad("rates must be > 0");
  if (!(imu_jitter_frac >= 0.0 && imu_jitter_frac < 1.0)) return bad("imu_jitter_frac must be in [0, 1)");
  if (!std::isfinite(speed_mps) || speed_mps < 0.0) return bad("speed_mps must be >= 0");
  if (motion != Motion::kStatic && !(speed_mps > 0.0)) return bad("moving motions need speed_mps > 0");
  if (!finitePositive(turn_radius_m)) return bad("turn_radius_m must be > 0");
  if (!finitePositive(gnss_sigma_h_m) || !finitePositive(gnss_sigma_v_m) || !finitePositive(gnss_vel_sigma_mps))
    return bad("GNSS sigmas must be > 0");
  if (!finitePositive(gnss_reported_sd_scale)) return bad("gnss_reported_sd_scale must be > 0");
  if (!(outlier_prob >= 0.0 && outlier_prob <= 1.0)) return bad("outlier_prob must be in [0, 1]");
  if (!std::isfinite(outlier_mag_m) || outlier_mag_m < 0.0) return bad("outlier_mag_m must be >= 0");
  const ImuNoise& n = imu_noise;
  for (double d : {n.gyro_white_radps_sqrthz, n.accel_white_mps2_sqrthz, n.gyro_bias_rw_radps2_sqrthz,
                   n.accel_bias_rw_mps3_sqrthz})
    if (!std::isfinite(d) || d < 0.0) return bad("IMU noise densities must be >= 0");
  for (const auto& o : outages_s)
    if (!(o.first < o.second)) return bad("outage must satisfy start < end");
  if (!b_a0.allFinite() || !b_g0.allFinite() || !l_b_ant.allFinite()) return bad("non-finite vector");
  return Status::Ok();
}

TruthState SimData::truthAt(TimeNs t_ns) const {
  assert(!truth.empty());
  if (t_ns <= truth.front().t_ns) return truth.front();
  if (t_ns >= truth.back().t_ns) return truth.back();
  const auto it =
      std::lower_bound(truth.begin(), truth.end(), t_ns, [](const TruthState& s, TimeNs t) { return s.t_ns < t; });
  const TruthState& b = *it;
  if (b.t_ns == t_ns) return b;
  const TruthState& a = *(it - 1);
  const double u = static_cast<double>(t_ns - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
  TruthState s;
  s.t_ns = t_ns;
  s.q_w_b = a.q_w_b.slerp(u, b.q_w_b);
  s.p_w_b = (1.0 - u) * a.p_w_b + u * b.p_w_b;
  s.v_w = (1.0 - u) * a.v_w + u * b.v_w;
  s.b_a = (1.0 - u) * a.b_a + u * b.b_a;
  s.b_g = (1.0 - u) * a.b_g + u * b.b_g;
  return s;
}

TruthState SimData::truthExactAt(TimeNs t_ns) const {
  assert(trajectory != nullptr);
  const TruthState interp = truthAt(t_ns);
  return toTruth(t_ns, trajectory->at(nsToSeconds(t_ns - startNs())), interp.b_a, interp.b_g);
}

SimData simulate(const SimOptions& o) {
  assert(o.validate().ok());
  SimData d;
  d.options = o;
  d.frame = LocalFrame(o.origin_lat_deg, o.origin_lon_deg, o.origin_h_m);
  d.g_mps2 = normalGravity(o.origin_lat_deg, o.origin_h_m);
  d.g_w = Eigen::Vector3d(0.0, 0.0, -d.g_mps2);
  d.R_v_b = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();

  TrajectoryOptions to;
  to.motion = o.motion;
  to.duration_s = o.duration_s;
  to.speed_mps = o.speed_mps;
  to.yaw0_rad = o.yaw0_rad;
  to.turn_radius_m = o.turn_radius_m;
  to.roll_per_lat_accel = o.roll_per_lat_accel;
  d.trajectory = std::make_shared<const Trajectory>(to);
  const Trajectory& traj = *d.trajectory;
  const Eigen::Vector3d w_ie_w = o.earth_rate ? earthRateEnu(o.origin_lat_deg) : Eigen::Vector3d::Zero();
  const EarthModel earth = o.wgs84_gravity ? EarthModel::wgs84(d.frame) : EarthModel::flat(d.g_w);
  const TimeNs t0_ns = d.startNs();

  // --- IMU ---
  Rng timing_rng(o.seed, kTiming), imu_rng(o.seed, kImu);
  const ImuNoise& nz = o.imu_noise;
  const double sqrt_rate = std::sqrt(o.imu_rate_hz);
  const double sd_g = nz.gyro_white_radps_sqrthz * sqrt_rate;  // discrete white sigma, rad/s
  const double sd_a = nz.accel_white_mps2_sqrthz * sqrt_rate;  // m/s^2
  const auto n_imu = static_cast<std::size_t>(std::floor(o.duration_s * o.imu_rate_hz + 1e-9)) + 1;
  d.imu.reserve(n_imu);
  d.truth.reserve(n_imu);
  Eigen::Vector3d b_a = o.imu_errors ? o.b_a0 : Eigen::Vector3d::Zero();
  Eigen::Vector3d b_g = o.imu_errors ? o.b_g0 : Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < n_imu; ++k) {
    double t_rel_s = static_cast<double>(k) / o.imu_rate_hz;
    if (k > 0) t_rel_s += (timing_rng.uniform() - 0.5) * o.imu_jitter_frac / o.imu_rate_hz;
    TimeNs t_ns = t0_ns + secondsToNs(t_rel_s);
    if (k > 0) t_ns = std::max(t_ns, d.imu.back().t_ns + 1);  // strictly increasing
    if (k > 0 && o.imu_errors) {
      const double dt_s = nsToSeconds(t_ns - d.imu.back().t_ns);
      b_a += nz.accel_bias_rw_mps3_sqrthz * std::sqrt(dt_s) * imu_rng.normal3();
      b_g += nz.gyro_bias_rw_radps2_sqrthz * std::sqrt(dt_s) * imu_rng.normal3();
    }
    // Evaluate at the stamped (integer ns) time so stamp and truth agree exactly.
    const Kinematics kin = traj.at(nsToSeconds(t_ns - t0_ns));
    const ImuReading ideal = idealImu(kin, earth.gravityAt(kin.p_w_b), w_ie_w);
    ImuSample s;
    s.t_ns = t_ns;
    s.f_b = ideal.f_b;
    s.w_b = ideal.w_b;
    if (o.imu_errors) {
      s.f_b += b_a + sd_a * imu_rng.normal3();
      s.w_b += b_g + sd_g * imu_rng.normal3();
    }
    d.imu.push_back(s);
    d.truth.push_back(toTruth(t_ns, kin, b_a, b_g));
  }

  // --- GNSS --- (every candidate epoch draws the same numbers, kept or not)
  Rng gnss_rng(o.seed, kGnss);
  const double s = o.gnss_reported_sd_scale;
  const Eigen::Vector3d sd_p(o.gnss_sigma_h_m, o.gnss_sigma_h_m, o.gnss_sigma_v_m);
  const Eigen::Matrix3d cov_p = (s * sd_p).cwiseAbs2().asDiagonal();
  const Eigen::Matrix3d cov_v = (s * o.gnss_vel_sigma_mps) * (s * o.gnss_vel_sigma_mps) * Eigen::Matrix3d::Identity();
  const int quality = o.gnss_sigma_h_m <= 0.05 ? 1 : (o.gnss_sigma_h_m <= 0.5 ? 2 : 5);
  const auto n_gnss = static_cast<std::size_t>(std::floor(o.duration_s * o.gnss_rate_hz + 1e-9)) + 1;
  for (std::size_t k = 0; k < n_gnss; ++k) {
    const Eigen::Vector3d xi_p = gnss_rng.normal3();
    const bool blunder = gnss_rng.uniform() < o.outlier_prob;
    const Eigen::Vector3d dir = gnss_rng.normal3();
    const Eigen::Vector3d xi_v = gnss_rng.normal3();

    const TimeNs dt_ns = secondsToNs(static_cast<double>(k) / o.gnss_rate_hz);
    const double t_rel_s = nsToSeconds(dt_ns);
    const bool in_outage = std::any_of(o.outages_s.begin(), o.outages_s.end(),
                                       [&](const auto& w) { return t_rel_s >= w.first && t_rel_s < w.second; });
    if (in_outage) continue;

    const Kinematics kin = traj.at(t_rel_s);
    const Eigen::Vector3d p_ant_w = kin.p_w_b + kin.R_w_b * o.l_b_ant;
    // Rigid body: v_ant = v + R (w_b × l) (w_b relative to the world).
    const Eigen::Vector3d v_ant_w = kin.v_w + kin.R_w_b * kin.w_b.cross(o.l_b_ant);
    double lat = 0.0, lon = 0.0, h = 0.0;
    d.frame.toLlh(p_ant_w, &lat, &lon, &h);
    const Eigen::Matrix3d R_w_enu = d.frame.R_w_enuAt(lat, lon);  // ENU at the fix -> w
    Eigen::Vector3d e_enu = sd_p.cwiseProduct(xi_p);
    if (blunder && dir.norm() > 0.0) e_enu += o.outlier_mag_m * dir.normalized();

    GnssFix fix;
    fix.t_ns = t0_ns + dt_ns;
    d.frame.toLlh(p_ant_w + R_w_enu * e_enu, &fix.lat_deg, &fix.lon_deg, &fix.h_m);
    fix.cov_enu_m2 = cov_p;
    fix.quality = quality;
    fix.num_sats = 12;
    if (o.gnss_velocity) {
      fix.has_velocity = true;
      fix.v_enu_mps = R_w_enu.transpose() * v_ant_w + o.gnss_vel_sigma_mps * xi_v;
      fix.cov_v_enu_m2ps2 = cov_v;
    }
    d.gnss.push_back(fix);
    d.gnss_is_outlier.push_back(blunder);
    d.gnss_error_enu_m.push_back(e_enu);
    d.gnss_truth.push_back(toTruth(fix.t_ns, kin, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()));
  }
  for (TruthState& gt : d.gnss_truth) {  // biases interpolated from the IMU-rate truth
    const TruthState interp = d.truthAt(gt.t_ns);
    gt.b_a = interp.b_a;
    gt.b_g = interp.b_g;
  }
  return d;
}

}  // namespace rtfgo::sim

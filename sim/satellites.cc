#include "sim/satellites.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "sim/rng.h"

namespace rtfgo::sim {
namespace {

constexpr double kC = 299792458.0;             // m/s
constexpr double kOmegaE = 7.2921151467e-5;    // WGS84 Earth rate, rad/s
constexpr double kGm = 3.986004418e14;         // m³/s²
constexpr std::uint32_t kSatelliteStream = 4;  // beside the simulator's timing/IMU/GNSS streams

struct Orbit {
  gnss::SatelliteId id;
  double radius_m, inclination_rad, raan_rad, u0_rad;
  double clock_m, clock_drift_mps;
};

std::vector<Orbit> constellation(const SatelliteSimOptions& o, Rng& rng) {
  std::vector<Orbit> orbits;
  auto add = [&](gnss::System sys, int planes, int per_plane, double radius_m) {
    int prn = 1;
    for (int p = 0; p < planes; ++p) {
      for (int k = 0; k < per_plane; ++k) {
        Orbit orb{{sys, prn++}, radius_m, 55.0 * M_PI / 180.0, 2.0 * M_PI * p / planes,
                  2.0 * M_PI * k / per_plane + 0.4 * p, (rng.uniform() - 0.5) * 2e5, (rng.uniform() - 0.5) * 0.02};
        orbits.push_back(orb);
      }
    }
  };
  if (o.gps) add(gnss::System::kGps, 6, 4, 26'560e3);
  if (o.beidou) add(gnss::System::kBeidou, 3, 8, 27'906e3);
  return orbits;
}

// Satellite ECEF position at GPS time t (s since the simulation's start of day).
Eigen::Vector3d satelliteEcef(const Orbit& orb, double t_s) {
  const double n = std::sqrt(kGm / (orb.radius_m * orb.radius_m * orb.radius_m));
  const double u = orb.u0_rad + n * t_s;
  const Eigen::Vector3d p_orbit(orb.radius_m * std::cos(u), orb.radius_m * std::sin(u), 0.0);
  const Eigen::Vector3d p_i = Eigen::AngleAxisd(orb.raan_rad, Eigen::Vector3d::UnitZ()) *
                              (Eigen::AngleAxisd(orb.inclination_rad, Eigen::Vector3d::UnitX()) * p_orbit);
  return Eigen::AngleAxisd(-kOmegaE * t_s, Eigen::Vector3d::UnitZ()) * p_i;
}

// Geometric range in the ECEF frame of the receive time t_s from the antenna p_r to the
// satellite at transmit time (flight time iterated); the transmit-time position out.
double rangeAt(const Orbit& orb, double t_s, const Eigen::Vector3d& p_r, Eigen::Vector3d* p_tx) {
  double tau = 0.075;
  double range = 0.0;
  for (int it = 0; it < 4; ++it) {
    *p_tx = satelliteEcef(orb, t_s - tau);
    const Eigen::Vector3d p_rot = Eigen::AngleAxisd(kOmegaE * tau, Eigen::Vector3d::UnitZ()) * *p_tx;
    range = (p_rot - p_r).norm();
    tau = range / kC;
  }
  return range;
}

}  // namespace

std::vector<SatelliteEpochTruth> simulateSatellites(const SimData& data, const SatelliteSimOptions& o) {
  Rng rng(o.seed, kSatelliteStream);
  const std::vector<Orbit> orbits = constellation(o, rng);
  std::vector<SatelliteEpochTruth> out;
  if (data.imu.empty()) return out;
  const TimeNs t0 = data.imu.front().t_ns, t1 = data.imu.back().t_ns;
  const TimeNs step = secondsToNs(1.0 / o.rate_hz);
  const Eigen::Vector3d l_b = data.options.l_b_ant;
  const int k_groups = gnss::kNumSystems;
  std::vector<double> clock_m(k_groups);
  for (int g = 0; g < k_groups; ++g) clock_m[g] = (rng.uniform() - 0.5) * 3e5;
  double drift_mps = o.clock_drift_mps;
  std::vector<double> nlos_until_s(orbits.size(), -1.0), nlos_bias(orbits.size(), 0.0);
  const double day_s = std::fmod(nsToSeconds(t0), 86400.0);
  for (TimeNs t = ((t0 + step - 1) / step) * step; t <= t1; t += step) {
    const double t_rel_s = nsToSeconds(t - t0);
    // Antenna truth (ECEF) at t and ±h for the range-rate derivative.
    auto antenna = [&](TimeNs tt) {
      const TruthState x = data.truthExactAt(tt);
      return data.frame.toEcef(x.p_w_b + x.q_w_b * l_b);
    };
    const TimeNs h_ns = 1'000'000;  // 1 ms
    const Eigen::Vector3d p_r = antenna(t), p_rm = antenna(t - h_ns), p_rp = antenna(t + h_ns);
    const Eigen::Matrix3d R_w_e = data.frame.R_w_e();
    SatelliteEpochTruth ep;
    ep.t_ns = t;
    ep.p_e_ant_m = p_r;
    std::vector<std::pair<double, std::size_t>> visible;  // (elevation, orbit)
    std::vector<gnss::SatelliteMeasurement> all(orbits.size());
    std::vector<double> all_nlos(orbits.size(), 0.0);
    const double ts = day_s + t_rel_s;
    for (std::size_t i = 0; i < orbits.size(); ++i) {
      const Orbit& orb = orbits[i];
      Eigen::Vector3d p_tx, p_unused;
      const double range = rangeAt(orb, ts, p_r, &p_tx);
      const Eigen::Vector3d los_w = R_w_e * (p_tx - p_r);
      const double el = std::asin(los_w.z() / los_w.norm());
      if (el < o.elevation_mask_deg * M_PI / 180.0) continue;
      const double rate = (rangeAt(orb, ts + 1e-3, p_rp, &p_unused) - rangeAt(orb, ts - 1e-3, p_rm, &p_unused)) / 2e-3;
      const double h = 1e-3;
      const Eigen::Vector3d v_tx = (satelliteEcef(orb, ts - range / kC + h) - satelliteEcef(orb, ts - range / kC - h)) / (2 * h);
      const double sin_el = std::max(std::sin(el), 0.1);
      const double iono = o.iono_zenith_m / sin_el, tropo = o.tropo_zenith_m / sin_el;
      const double sat_clock = orb.clock_m + orb.clock_drift_mps * t_rel_s;
      gnss::SatelliteMeasurement s;
      s.sat = orb.id;
      s.p_e_sat_m = p_tx;
      s.v_e_sat_mps = v_tx;
      s.sat_clock_m = sat_clock;
      s.sat_clock_drift_mps = orb.clock_drift_mps;
      s.sagnac_m = range - (p_tx - p_r).norm();
      s.iono_m = iono * (1.0 - o.atmosphere_residual);
      s.tropo_m = tropo * (1.0 - o.atmosphere_residual);
      s.elevation_rad = el;
      s.azimuth_rad = std::atan2(los_w.x(), los_w.y());
      s.sigma_pr_m = o.sigma_pr_zenith_m / sin_el;
      s.sigma_rr_mps = o.sigma_rr_mps;
      s.cn0_dbhz = 30.0 + 20.0 * sin_el;
      if (t_rel_s >= nlos_until_s[i] && rng.uniform() < o.nlos_prob) {
        nlos_until_s[i] = t_rel_s + o.nlos_run_s;
        nlos_bias[i] = o.nlos_min_m + rng.uniform() * (o.nlos_max_m - o.nlos_min_m);
      }
      const double nlos = t_rel_s < nlos_until_s[i] ? nlos_bias[i] : 0.0;
      s.pseudorange_m = range + clock_m[static_cast<int>(orb.id.system)] - sat_clock + iono + tropo + nlos +
                        s.sigma_pr_m * rng.normal();
      s.range_rate_mps = rate + drift_mps - orb.clock_drift_mps + o.sigma_rr_mps * rng.normal();
      all[i] = s;
      all_nlos[i] = nlos;
      visible.emplace_back(el, i);
    }
    const bool canyon = std::any_of(o.canyon_s.begin(), o.canyon_s.end(), [&](const std::pair<double, double>& c) {
      return t_rel_s >= c.first && t_rel_s < c.second;
    });
    std::sort(visible.begin(), visible.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    if (canyon && static_cast<int>(visible.size()) > o.max_visible) visible.resize(o.max_visible);
    std::sort(visible.begin(), visible.end(), [&](const auto& a, const auto& b) { return orbits[a.second].id < orbits[b.second].id; });
    for (const auto& v : visible) {
      ep.sats.push_back(all[v.second]);
      ep.nlos_bias_m.push_back(all_nlos[v.second]);
    }
    out.push_back(std::move(ep));
    // Clock between epochs: the drift integrates into every bias and walks.
    const double dt = 1.0 / o.rate_hz;
    for (double& c : clock_m) c += drift_mps * dt;
    drift_mps += o.clock_rw_mps_sqrt_s * std::sqrt(dt) * rng.normal();
  }
  return out;
}

}  // namespace rtfgo::sim

#include "gnss/measurement_builder.h"

#include <algorithm>
#include <cmath>

#include "gnss/atmosphere.h"
#include "gnss/broadcast_orbit.h"
#include "gnss/geodetic.h"
#include "gnss/rinex_text.h"

namespace rtfgo::gnss {

namespace {

constexpr double kL1Hz = 1575.42e6;
constexpr double kB1iHz = 1561.098e6;
constexpr double kMinElevationForSigma_rad = 5.0 * M_PI / 180.0;

void reject(std::vector<SatelliteRejection>* out, const SatelliteId& sat, SatelliteOutcome o) {
  if (out != nullptr) out->push_back({sat, o});
}

// GPS URA index table (IS-GPS-200 20.3.3.3.1.3): a broadcast accuracy in
// metres maps to the upper bound of its index; that bound is the sigma.
double uraSigma_m(System s, double ura_m) {
  if (s == System::kGalileo) return ura_m > 0.0 ? ura_m : 500.0;  // SISA (m); no SISA: "NAPA"
  static constexpr double kBounds[15] = {2.4, 3.4, 4.85, 6.85, 9.65, 13.65, 24.0, 48.0,
                                         96.0, 192.0, 384.0, 768.0, 1536.0, 3072.0, 6144.0};
  for (double b : kBounds) {
    if (ura_m <= b) return b;
  }
  return 6144.0;
}

double systemErrorFactor(System s) {
  if (s == System::kGlonass) return 1.5;
  if (s == System::kSbas) return 3.0;
  return 1.0;
}

bool terrestrial(const Eigen::Vector3d& p) {
  const double r = p.norm();
  return std::isfinite(r) && r >= 5.0e6 && r <= 1.0e7;
}

}  // namespace

Status MeasurementOptions::validate() const {
  auto bad = [](const std::string& m) { return Status(StatusCode::kInvalidArgument, m); };
  if (!(elevation_mask_rad >= 0.0 && elevation_mask_rad < M_PI / 2.0)) return bad("elevation_mask_rad must be in [0, pi/2)");
  if (!(min_cn0_dbhz >= 0.0 && min_cn0_dbhz < 100.0)) return bad("min_cn0_dbhz must be in [0, 100)");
  if (!(code_phase_ratio > 0.0 && err_a_m >= 0.0 && err_b_m >= 0.0 && err_a_m + err_b_m > 0.0)) {
    return bad("error model: code_phase_ratio > 0, err_a_m, err_b_m >= 0, not both 0");
  }
  if (!(code_bias_sigma_m >= 0.0 && iono_relative_error >= 0.0 && doppler_sigma_hz > 0.0 && max_ephemeris_sigma_m > 0.0)) {
    return bad("error model sigmas must be >= 0 (doppler_sigma_hz, max_ephemeris_sigma_m > 0)");
  }
  if (std::none_of(systems.begin(), systems.end(), [](bool b) { return b; })) return bad("no system selected");
  return Status::Ok();
}

const char* toString(SatelliteOutcome o) {
  switch (o) {
    case SatelliteOutcome::kUsed: return "used";
    case SatelliteOutcome::kSystemNotSelected: return "system not selected or not modelled";
    case SatelliteOutcome::kNoPseudorange: return "no band-1 pseudorange";
    case SatelliteOutcome::kNoEphemeris: return "no broadcast ephemeris within its validity";
    case SatelliteOutcome::kUnhealthy: return "unhealthy";
    case SatelliteOutcome::kInvalidAccuracy: return "broadcast accuracy too large";
    case SatelliteOutcome::kBelowElevationMask: return "below the elevation mask";
    case SatelliteOutcome::kBelowCn0Mask: return "below the C/N0 mask";
  }
  return "unknown";
}

double band1CarrierHz(System s) {
  switch (s) {
    case System::kBeidou: return kB1iHz;
    case System::kGlonass: return 0.0;
    default: return kL1Hz;
  }
}

std::vector<PreparedSatellite> prepareSatellites(const ObservationEpoch& epoch, const NavData& nav,
                                                 const MeasurementOptions& options,
                                                 std::vector<SatelliteRejection>* rejected) {
  std::vector<PreparedSatellite> out;
  for (std::size_t i = 0; i < epoch.sats.size(); ++i) {
    const SatelliteObservation& o = epoch.sats[i];
    // A satellite listed twice in one epoch: both records are dropped (RTKLIB
    // rescode() does the same, "duplicated obs data").
    const bool duplicate = std::any_of(epoch.sats.begin(), epoch.sats.end(), [&](const SatelliteObservation& x) {
      return &x != &o && x.sat == o.sat;
    });
    const double f = band1CarrierHz(o.sat.system);
    if (!options.systems[static_cast<int>(o.sat.system)] || f == 0.0 || o.sat.system == System::kSbas || duplicate) {
      reject(rejected, o.sat, SatelliteOutcome::kSystemNotSelected);
      continue;
    }
    if (!(std::isfinite(o.pseudorange_m) && o.pseudorange_m > 1e6 && o.pseudorange_m < 1e8)) {
      reject(rejected, o.sat, SatelliteOutcome::kNoPseudorange);
      continue;
    }
    const KeplerEphemeris* eph = selectEphemeris(nav, o.sat, epoch.t_ns);
    if (eph == nullptr) {
      reject(rejected, o.sat, SatelliteOutcome::kNoEphemeris);
      continue;
    }
    const int health = o.sat.system == System::kQzss ? (eph->health & ~1) : eph->health;  // QZSS bit 0: L1C/B
    if (health != 0) {
      reject(rejected, o.sat, SatelliteOutcome::kUnhealthy);
      continue;
    }
    const double sigma_eph = uraSigma_m(o.sat.system, eph->ura_m);
    if (sigma_eph > options.max_ephemeris_sigma_m) {
      reject(rejected, o.sat, SatelliteOutcome::kInvalidAccuracy);
      continue;
    }
    const TimeNs t_sv = epoch.t_ns - secondsToNs(o.pseudorange_m / kSpeedOfLight_mps);
    const double dt_sv = clockPolynomialAtSvTime_s(*eph, t_sv);
    const TimeNs t_tx = t_sv - secondsToNs(dt_sv);
    const SatelliteState st = evaluateEphemeris(*eph, t_tx);
    PreparedSatellite p;
    p.m.sat = o.sat;
    p.m.pseudorange_m = o.pseudorange_m;
    p.m.cn0_dbhz = o.cn0_dbhz;
    p.m.p_e_sat_m = st.p_e_m;
    p.m.v_e_sat_mps = st.v_e_mps;
    p.m.sat_clock_m = kSpeedOfLight_mps * (st.clock_s - groupDelay_s(*eph));
    p.m.sat_clock_drift_mps = kSpeedOfLight_mps * st.clock_drift;
    const double lambda = kSpeedOfLight_mps / f;
    if (std::isfinite(o.doppler_hz)) p.m.range_rate_mps = -lambda * o.doppler_hz;
    p.m.sigma_rr_mps = options.doppler_sigma_hz * lambda;
    p.ephemeris_var_m2 = sigma_eph * sigma_eph;
    p.carrier_hz = f;
    out.push_back(p);
  }
  return out;
}

std::vector<SatelliteMeasurement> applyReceiverModels(const std::vector<PreparedSatellite>& prepared,
                                                      const Eigen::Vector3d& p_rx, TimeNs t_rx_ns, const NavData& nav,
                                                      const MeasurementOptions& options, bool apply_masks,
                                                      std::vector<SatelliteRejection>* rejected) {
  std::vector<SatelliteMeasurement> out;
  out.reserve(prepared.size());
  const bool have_position = terrestrial(p_rx);
  const Geodetic g = have_position ? ecefToGeodetic(p_rx) : Geodetic{};
  for (const PreparedSatellite& p : prepared) {
    SatelliteMeasurement m = p.m;
    const Eigen::Vector3d los = m.p_e_sat_m - p_rx;
    const double range = los.norm();
    if (!(range > 0.0)) continue;
    m.sagnac_m = kEarthRate_radps * (m.p_e_sat_m.x() * p_rx.y() - m.p_e_sat_m.y() * p_rx.x()) / kSpeedOfLight_mps;
    double var_iono = 0.0, var_trop = 0.0;
    if (have_position) {
      azimuthElevation(g, los / range, &m.azimuth_rad, &m.elevation_rad);
      if (apply_masks && m.elevation_rad < options.elevation_mask_rad) {
        reject(rejected, m.sat, SatelliteOutcome::kBelowElevationMask);
        continue;
      }
      if (apply_masks && options.min_cn0_dbhz > 0.0 && !(m.cn0_dbhz >= options.min_cn0_dbhz)) {
        reject(rejected, m.sat, SatelliteOutcome::kBelowCn0Mask);
        continue;
      }
      if (options.ionosphere == IonosphereModel::kBroadcastKlobuchar) {
        const double scale = (kL1Hz / p.carrier_hz) * (kL1Hz / p.carrier_hz);
        const double iono_l1 = klobucharDelay_m(nav.gps_iono, g, m.azimuth_rad, m.elevation_rad, t_rx_ns);
        m.iono_m = iono_l1 * scale;
        // RTKLIB scales the L1 variance by (f1/f)^2 once, not squared.
        var_iono = std::pow(options.iono_relative_error * iono_l1, 2) * scale;
      }
      if (options.troposphere == TroposphereModel::kSbasMops) {
        m.tropo_m = sbasMopsTroposphere_m(g, m.elevation_rad, t_rx_ns, &var_trop);
      } else if (options.troposphere == TroposphereModel::kSaastamoinen) {
        m.tropo_m = saastamoinen_m(g, m.elevation_rad);
        var_trop = std::pow(0.3 / (std::sin(m.elevation_rad) + 0.1), 2);
      }
    } else {
      m.elevation_rad = M_PI / 2.0;  // unknown: weight as at zenith
    }
    const double el = std::max(m.elevation_rad, kMinElevationForSigma_rad);
    const double fact = systemErrorFactor(m.sat.system);
    const double var_code = fact * fact * options.code_phase_ratio * options.code_phase_ratio *
                            (options.err_a_m * options.err_a_m + options.err_b_m * options.err_b_m / std::sin(el));
    m.sigma_pr_m = std::sqrt(var_code + p.ephemeris_var_m2 + options.code_bias_sigma_m * options.code_bias_sigma_m +
                             var_iono + var_trop);
    out.push_back(m);
  }
  return out;
}

Result<std::vector<SatelliteMeasurement>> buildSatelliteMeasurements(const ObservationEpoch& epoch, const NavData& nav,
                                                                     const Eigen::Vector3d& p_e_approx_m,
                                                                     const MeasurementOptions& options,
                                                                     std::vector<SatelliteRejection>* rejected) {
  if (Status s = options.validate(); !s.ok()) return s;
  if (!terrestrial(p_e_approx_m)) {
    return Status(StatusCode::kInvalidArgument, "approximate receiver position must be 5000..10000 km from the Earth's centre");
  }
  const std::vector<PreparedSatellite> prepared = prepareSatellites(epoch, nav, options, rejected);
  return applyReceiverModels(prepared, p_e_approx_m, epoch.t_ns, nav, options, true, rejected);
}

bool parseSystems(const std::string& letters, std::array<bool, kNumSystems>* out) {
  std::array<bool, kNumSystems> s{};
  if (letters.empty()) return false;
  for (char c : letters) {
    System sys;
    if (!rinex::systemFromLetter(c, &sys)) return false;
    s[static_cast<int>(sys)] = true;
  }
  *out = s;
  return true;
}

}  // namespace rtfgo::gnss

#include "tools/replay/replay.h"

#include <algorithm>
#include <chrono>
#include <limits>
#include <optional>
#include <cmath>

#include "gnss/geodetic.h"
#include "gnss/rinex_nav.h"
#include "gnss/satellite_epoch_builder.h"
#include "io/imu_presets.h"
#include "io/truth_csv.h"
#include "rtfgo/io/config_json.h"
#include "rtfgo/io/gnss_file.h"
#include "rtfgo/io/imu_csv.h"

namespace rtfgo::replay {
namespace {

bool isValid(const Estimate& e) {
  return e.status == EstimateStatus::kFused || e.status == EstimateStatus::kPropagating;
}

// A point of dataset.json by name, as a lever arm from the IMU (body frame, m).
std::optional<Eigen::Vector3d> namedPoint(const std::string& name, const io::DatasetInfo& info) {
  if (name == "gnss_antenna") return info.l_b_ant_m;
  if (name == "truth_point") return info.l_b_truth_m;
  if (name == "imu") return Eigen::Vector3d::Zero();
  return std::nullopt;
}

Result<EstimatorOptions> buildOptions(const ReplayConfig& c, const io::DatasetInfo& info,
                                      std::vector<std::string>* warnings) {
  EstimatorOptions o;
  if (!c.config_path.empty()) {
    Result<EstimatorOptions> loaded = io::loadEstimatorOptions(c.config_path);
    if (!loaded.ok()) return loaded.status();
    o = loaded.value();
  }
  // The preset goes over the config file (which lists every key) and under the
  // explicit overrides and flags.
  if (!c.imu_preset.empty()) {
    const Status st = io::applyImuPreset(c.imu_preset, &o);
    if (!st.ok()) return st;
  }
  if (!c.config_overrides_json.empty()) {
    Result<EstimatorOptions> over = io::parseEstimatorOptions(c.config_overrides_json, o);
    if (!over.ok()) return over.status();
    o = over.value();
  }
  // Dataset facts: lever arms, IMU frame, and (on request) its noise figures.
  const std::optional<Eigen::Vector3d> l_ant = namedPoint(c.antenna_point, info);
  if (!l_ant) return Status(StatusCode::kInvalidArgument, "unknown --antenna-point '" + c.antenna_point + "'");
  const std::optional<Eigen::Vector3d> l_out = namedPoint(c.output_point, info);
  if (!l_out) return Status(StatusCode::kInvalidArgument, "unknown --output-point '" + c.output_point + "'");
  o.l_b_ant_m = *l_ant;
  o.l_b_out_m = *l_out;
  o.R_v_b = info.R_v_b;
  if (c.noise_set != "config") {
    auto it = info.imu_noise.find(c.noise_set);
    if (it == info.imu_noise.end()) {
      return Status(StatusCode::kNotFound, "dataset.json has no IMU noise set '" + c.noise_set + "'");
    }
    o.imu = it->second;
  }
  if (c.tau) o.smoothing_latency = *c.tau;
  if (c.lag_s) o.lag_s = *c.lag_s;
  if (c.max_propagation_s) o.max_propagation_s = *c.max_propagation_s;
  if (c.batch) {
    o.smoothing_latency = std::numeric_limits<int>::max();
    o.lag_s = std::numeric_limits<double>::infinity();
  }
  Status s = o.validate();
  if (!s.ok()) return s;
  (void)warnings;
  return o;
}

}  // namespace

namespace {

struct RawInput {
  gnss::ObservationFile obs;
  gnss::NavData nav;
  gnss::SppOptions spp;  // the receiver-side models of the tightly coupled path (defaults: rinex/spp.conf's)
};

Result<RawInput> readRaw(const ReplayConfig& c, std::vector<std::string>* warnings) {
  RawInput in;
  if (c.rinex_nav_paths.empty())
    return Status(StatusCode::kInvalidArgument, "--rinex-obs needs at least one --rinex-nav");
  Result<gnss::ObservationFile> obs = gnss::readRinexObs(c.rinex_obs_path);
  if (!obs.ok()) return obs.status();
  in.obs = std::move(obs.value());
  for (const std::string& w : in.obs.warnings) warnings->push_back("rinex obs: " + w);
  for (const std::string& path : c.rinex_nav_paths) {
    Result<gnss::NavFile> nav = gnss::readRinexNav(path);
    if (!nav.ok()) return nav.status();
    in.nav.merge(nav.value().data);
    for (const std::string& w : nav.value().warnings) warnings->push_back("rinex nav: " + w);
  }
  return in;
}

}  // namespace

Result<ReplayResult> runReplay(const ReplayConfig& c) {
  ReplayResult res;
  Result<io::DatasetInfo> info = io::readDatasetJson(c.dataset_dir);
  if (!info.ok()) return info.status();
  io::ReadReport imu_report, gnss_report;
  Result<std::vector<ImuSample>> imu = io::readImuCsv(c.dataset_dir + "/imu.csv", &imu_report);
  if (!imu.ok()) return imu.status();
  const bool tight = !c.rinex_obs_path.empty();
  const std::string gnss_path = c.gnss_path.empty() ? c.dataset_dir + "/gnss.pos" : c.gnss_path;
  Result<std::vector<GnssFix>> gnss =
      tight ? Result<std::vector<GnssFix>>(std::vector<GnssFix>{}) : io::readGnss(gnss_path, &gnss_report);
  if (!gnss.ok()) return gnss.status();
  Result<RawInput> raw = tight ? readRaw(c, &res.warnings) : Result<RawInput>(RawInput{});
  if (!raw.ok()) return raw.status();
  for (const auto& w : imu_report.warnings) res.warnings.push_back("imu: " + w);
  for (const auto& w : gnss_report.warnings) res.warnings.push_back("gnss: " + w);

  Result<EstimatorOptions> options = buildOptions(c, info.value(), &res.warnings);
  if (!options.ok()) return options.status();
  res.options = options.value();
  Result<std::unique_ptr<Estimator>> created = Estimator::create(res.options);
  if (!created.ok()) return created.status();
  Estimator& est = *created.value();

  const std::vector<ImuSample>& imu_v = imu.value();
  const std::vector<GnssFix>& gnss_v = gnss.value();
  res.imu_samples = imu_v.size();
  res.gnss_fixes = tight ? raw.value().obs.epochs.size() : gnss_v.size();
  const std::vector<gnss::ObservationEpoch>& obs_v = raw.value().obs.epochs;
  gnss::SatelliteEpochBuilder builder(raw.value().nav, raw.value().spp);
  std::size_t o = 0;
  const bool realtime = !c.batch && res.options.smoothing_latency == 0;
  const TimeNs tick_ns = secondsToNs(1.0 / c.output_rate_hz);
  TimeNs next_tick = imu_v.empty() ? 0 : (imu_v.front().t_ns / tick_ns + 1) * tick_ns;

  auto record = [&](const std::vector<UpdateSummary>& summaries) {
    for (const UpdateSummary& s : summaries) {
      res.updates.push_back(s);
      if (s.from_gnss && s.total_time_s > 0.0) res.update_times_s.push_back(s.total_time_s);
      res.build_time_s += s.build_time_s;
      res.solve_time_s += s.solve_time_s;
      res.marginalization_time_s += s.marginalization_time_s;
      res.solver_iterations += static_cast<std::size_t>(std::max(0, s.iterations));
    }
  };
  const auto t0 = std::chrono::steady_clock::now();
  std::size_t g = 0;
  // Real-time outputs at every tick, each computed with the data available at its
  // time (a fix at the tick time is folded in first) and queried as soon as the
  // stream has passed it.
  auto ticksBefore = [&](TimeNs t_end, bool inclusive) {
    if (!realtime) return;
    for (; next_tick < t_end || (inclusive && next_tick == t_end); next_tick += tick_ns) {
      Estimate e = est.current(next_tick);
      if (e.status != EstimateStatus::kInitializing) res.outputs.push_back(e);
    }
  };
  for (const ImuSample& s : imu_v) {
    // Ticks before this sample (and before the next fix) extrapolate from the previous sample.
    ticksBefore(g < gnss_v.size() ? std::min(s.t_ns, gnss_v[g].t_ns) : s.t_ns, false);
    Result<std::vector<UpdateSummary>> r = est.addImu(s);
    if (r.ok()) record(r.value());
    for (; g < gnss_v.size() && gnss_v[g].t_ns <= s.t_ns; ++g) {
      ticksBefore(gnss_v[g].t_ns, false);
      Result<std::vector<UpdateSummary>> rg = est.addGnss(gnss_v[g]);
      if (rg.ok()) record(rg.value());
    }
    for (; o < obs_v.size() && obs_v[o].t_ns <= s.t_ns; ++o) {
      ticksBefore(obs_v[o].t_ns, false);
      const Estimate now = est.current(obs_v[o].t_ns);
      std::optional<Eigen::Vector3d> p_e;
      if (now.status == EstimateStatus::kFused || now.status == EstimateStatus::kPropagating) {
        p_e = gnss::geodeticToEcef({now.lat_deg * M_PI / 180.0, now.lon_deg * M_PI / 180.0, now.h_m});
      }
      Result<std::vector<UpdateSummary>> rs = est.addSatellites(builder.build(obs_v[o], p_e));
      if (rs.ok()) record(rs.value());
    }
    ticksBefore(s.t_ns, true);
    if (!realtime && !c.batch) {
      for (Estimate& e : est.takeSmoothed()) res.outputs.push_back(e);
    }
  }
  est.finish();
  if (c.batch) {
    // Batch = smoothed node states; a node without a fix of its own (outage node)
    // counts as a solution only within max_propagation_s of a fused node, the same
    // validity rule as the real-time output.
    const std::vector<Estimate>& finals = est.finalStates();
    const TimeNs cap_ns = secondsToNs(res.options.max_propagation_s);
    TimeNs last_fused = std::numeric_limits<TimeNs>::min() / 2;
    std::vector<TimeNs> next_fused(finals.size(), std::numeric_limits<TimeNs>::max() / 2);
    for (std::size_t k = finals.size(); k-- > 0;) {
      const bool fused = finals[k].status == EstimateStatus::kFused;
      next_fused[k] = fused ? finals[k].t_ns : (k + 1 < finals.size() ? next_fused[k + 1] : next_fused[k]);
    }
    for (std::size_t k = 0; k < finals.size(); ++k) {
      const Estimate& e = finals[k];
      if (e.status == EstimateStatus::kFused) last_fused = e.t_ns;
      if (e.status == EstimateStatus::kNoSolution) continue;  // unbridged IMU extrapolation
      if (e.status == EstimateStatus::kFused || e.t_ns - last_fused <= cap_ns || next_fused[k] - e.t_ns <= cap_ns) {
        res.outputs.push_back(e);
      }
    }
  } else if (!realtime) {
    for (Estimate& e : est.takeSmoothed()) res.outputs.push_back(e);
  }
  res.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const Estimator::Counters n = est.counters();
  res.imu_rejected = static_cast<std::size_t>(n.imu_rejected);
  res.gnss_rejected = static_cast<std::size_t>(n.gnss_rejected_input);
  res.gnss_gated = static_cast<std::size_t>(n.gnss_gated);
  res.resets = static_cast<std::size_t>(n.resets);
  res.refinements = static_cast<std::size_t>(n.refinements);
  res.refine_iterations = static_cast<std::size_t>(n.refine_iterations);
  res.refinements_failed = static_cast<std::size_t>(n.refinements_failed);
  res.robust_window_updates = static_cast<std::size_t>(n.robust_window_updates);
  res.lever_arm_m = est.antennaLeverArm();
  res.mount_correction_rad = est.mountCorrection();
  res.time_offset_s = est.timeOffset();
  res.nhc_point_m = est.nhcPoint();

  // Score against the truth when the dataset has it.
  Result<std::vector<io::TruthSample>> truth = io::readTruthCsv(c.dataset_dir + "/truth.csv");
  if (truth.ok() && !truth.value().empty()) {
    std::vector<eval::TruthPoint> tp;
    for (const io::TruthSample& t : truth.value()) tp.push_back({t.t_ns, t.lat_deg, t.lon_deg, t.h_m});
    std::vector<eval::EstimatePoint> ep;
    for (const Estimate& e : res.outputs) {
      if (isValid(e)) ep.push_back({e.t_ns, e.lat_deg, e.lon_deg, e.h_m, e.cov_p_m2.diagonal().cwiseSqrt()});
    }
    std::vector<eval::SegmentSpec> segs;
    for (const io::Segment& s : info.value().segments) {
      eval::SegmentSpec spec;
      spec.name = s.name;
      for (const auto& w : s.windows) spec.windows.push_back({w.first, w.second});
      segs.push_back(spec);
    }
    eval::MetricsOptions mo;
    mo.truth_1hz = true;
    res.metrics = eval::evaluate(tp, ep, segs, mo);
  }
  return res;
}

}  // namespace rtfgo::replay

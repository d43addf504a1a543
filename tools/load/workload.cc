#include "tools/load/workload.h"

#include <algorithm>
#include <cmath>

#include "io/dataset.h"
#include "rtfgo/io/config_json.h"
#include "rtfgo/io/gnss_file.h"
#include "rtfgo/io/imu_csv.h"
#include "server/test_support.h"
#include "sim/simulator.h"

namespace rtfgo::load {
namespace {

Status bad(const std::string& m) { return Status(StatusCode::kInvalidArgument, m); }

// Session options: the estimator JSON if given, else the simulator-matched
// noise (server/test_support.h); the production solve-time cap on top.
Result<EstimatorOptions> optionsFor(const LoadConfig& c, const EstimatorOptions& data_matched) {
  EstimatorOptions o = data_matched;
  if (!c.estimator_config.empty()) {
    Result<EstimatorOptions> loaded = io::loadEstimatorOptions(c.estimator_config);
    if (!loaded.ok()) return loaded.status();
    EstimatorOptions l = loaded.value();
    l.l_b_ant_m = o.l_b_ant_m;  // data facts stay the data's
    l.R_v_b = o.R_v_b;
    l.l_b_out_m = o.l_b_out_m;
    o = l;
  }
  o.max_solve_time_s = c.max_solve_time_s;
  const Status s = o.validate();
  if (!s.ok()) return s;
  return o;
}

Result<std::vector<BaseStream>> simulatedStreams(const LoadConfig& c) {
  std::vector<BaseStream> out;
  for (int k = 0; k < c.variants; ++k) {
    sim::SimOptions so = server::testing::urbanSim(c.seed + static_cast<std::uint64_t>(k), 0.0);
    // Enough data for the run plus the largest start phase (one GNSS period).
    so.duration_s = c.duration_s + 1.0 / c.gnss_rate_hz + 2.0;
    so.imu_rate_hz = c.imu_rate_hz;
    so.gnss_rate_hz = c.gnss_rate_hz;
    const Status s = so.validate();
    if (!s.ok()) return s;
    sim::SimData d = sim::simulate(so);
    Result<EstimatorOptions> o = optionsFor(c, server::testing::matchedOptions(d));
    if (!o.ok()) return o.status();
    out.push_back({std::move(d.imu), std::move(d.gnss), o.value()});
  }
  return out;
}

Result<std::vector<BaseStream>> datasetStream(const LoadConfig& c) {
  Result<io::DatasetInfo> info = io::readDatasetJson(c.dataset_dir);
  if (!info.ok()) return info.status();
  Result<std::vector<ImuSample>> imu = io::readImuCsv(c.dataset_dir + "/imu.csv");
  if (!imu.ok()) return imu.status();
  Result<std::vector<GnssFix>> gnss = io::readGnss(c.gnss_path.empty() ? c.dataset_dir + "/gnss.pos" : c.gnss_path);
  if (!gnss.ok()) return gnss.status();
  EstimatorOptions matched;
  matched.l_b_ant_m = info.value().l_b_ant_m;
  matched.R_v_b = info.value().R_v_b;
  matched.l_b_out_m = info.value().l_b_truth_m;
  Result<EstimatorOptions> o = optionsFor(c, matched);
  if (!o.ok()) return o.status();
  std::vector<BaseStream> out;
  out.push_back({std::move(imu.value()), std::move(gnss.value()), o.value()});
  return out;
}

}  // namespace

void Workload::batch(std::size_t v, std::size_t j, std::vector<ImuSample>* imu, std::vector<GnssFix>* gnss) const {
  const VehiclePlan& p = vehicles[v];
  const BaseStream& s = streams[static_cast<std::size_t>(p.stream)];
  const std::size_t b = p.imu_begin + j * imu_per_batch;
  const std::size_t e = std::min(s.imu.size(), b + imu_per_batch);
  imu->assign(s.imu.begin() + static_cast<std::ptrdiff_t>(b), s.imu.begin() + static_cast<std::ptrdiff_t>(e));
  gnss->clear();
  if (b >= e) return;
  // Fixes in (t_before, t_last]; for the first batch t_before is just before its first sample.
  const TimeNs t_before = j == 0 ? s.imu[b].t_ns - 1 : s.imu[b - 1].t_ns;
  const TimeNs t_last = s.imu[e - 1].t_ns;
  auto byTime = [](const GnssFix& f, TimeNs t) { return f.t_ns <= t; };
  auto g0 = std::partition_point(s.gnss.begin(), s.gnss.end(), [&](const GnssFix& f) { return byTime(f, t_before); });
  auto g1 = std::partition_point(g0, s.gnss.end(), [&](const GnssFix& f) { return byTime(f, t_last); });
  gnss->assign(g0, g1);
}

Result<Workload> makeWorkload(const LoadConfig& c) {
  Result<std::vector<BaseStream>> streams = c.dataset_dir.empty() ? simulatedStreams(c) : datasetStream(c);
  if (!streams.ok()) return streams.status();
  Workload w;
  w.streams = std::move(streams.value());
  const BaseStream& s0 = w.streams.front();
  if (s0.imu.size() < 2) return bad("the IMU stream has fewer than 2 samples");
  // The data's own IMU rate (median spacing) sets the samples per batch.
  std::vector<TimeNs> dts;
  for (std::size_t i = 1; i < std::min<std::size_t>(s0.imu.size(), 2001); ++i) {
    dts.push_back(s0.imu[i].t_ns - s0.imu[i - 1].t_ns);
  }
  std::nth_element(dts.begin(), dts.begin() + static_cast<std::ptrdiff_t>(dts.size() / 2), dts.end());
  const double imu_rate = 1e9 / static_cast<double>(std::max<TimeNs>(1, dts[dts.size() / 2]));
  w.imu_per_batch = static_cast<std::size_t>(std::max(1.0, std::round(imu_rate / c.batch_rate_hz)));
  w.batch_period_ns = static_cast<std::int64_t>(std::llround(1e9 / c.batch_rate_hz));
  w.batches_per_vehicle = static_cast<std::size_t>(std::floor(c.duration_s * c.batch_rate_hz + 1e-9));
  const std::size_t need = w.batches_per_vehicle * w.imu_per_batch;
  const double gnss_period_s = 1.0 / c.gnss_rate_hz;
  const int n = c.sessions;
  for (int i = 0; i < n; ++i) {
    VehiclePlan p;
    p.id = c.vehicle_prefix + "-" + std::to_string(i);
    p.stream = i % static_cast<int>(w.streams.size());
    const BaseStream& s = w.streams[static_cast<std::size_t>(p.stream)];
    const double frac = static_cast<double>(i) / static_cast<double>(n);
    p.send_phase_ns = static_cast<std::int64_t>(frac * static_cast<double>(w.batch_period_ns));
    // Data start: the GNSS phase (spread: i/N of a GNSS period), plus for a
    // dataset i * dataset_offset_s wrapped into the span that still fits the run.
    double start_s = c.gnss_phase == GnssPhase::kSpread ? frac * gnss_period_s : 0.0;
    if (!c.dataset_dir.empty()) {
      const double span_s = 1e-9 * static_cast<double>(s.imu.back().t_ns - s.imu.front().t_ns);
      const double room_s = span_s - c.duration_s - gnss_period_s - 1.0;
      if (room_s < 0.0) return bad("the dataset is shorter than the run (duration + 2 s)");
      start_s += room_s > 0.0 ? std::fmod(static_cast<double>(i) * c.dataset_offset_s, room_s) : 0.0;
    }
    const TimeNs t_start = s.imu.front().t_ns + secondsToNs(start_s);
    p.imu_begin = static_cast<std::size_t>(
        std::partition_point(s.imu.begin(), s.imu.end(), [&](const ImuSample& x) { return x.t_ns < t_start; }) -
        s.imu.begin());
    if (p.imu_begin + need > s.imu.size()) return bad("not enough data for the run's duration");
    w.vehicles.push_back(std::move(p));
  }
  return w;
}

}  // namespace rtfgo::load

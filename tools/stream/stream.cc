#include "tools/stream/stream.h"

#include <algorithm>
#include <chrono>
#include <thread>
#include <tuple>

#include "io/dataset.h"
#include "io/imu_presets.h"
#include "io/truth_csv.h"
#include "rtfgo/io/config_json.h"
#include "rtfgo/io/gnss_file.h"
#include "rtfgo/io/imu_csv.h"
#include "tools/stream/outputs.h"

namespace rtfgo::stream {
namespace {

using Clock = std::chrono::steady_clock;

// Session options as rtfgo-replay builds them (tools/replay/replay.cc): config
// file (or defaults) + the dataset's lever arms and IMU frame, output at the
// truth point, then the command-line overrides.
Result<EstimatorOptions> sessionOptions(const StreamConfig& c, const io::DatasetInfo& info) {
  EstimatorOptions o;
  if (!c.config_path.empty()) {
    Result<EstimatorOptions> loaded = io::loadEstimatorOptions(c.config_path);
    if (!loaded.ok()) return loaded.status();
    o = loaded.value();
  }
  if (!c.imu_preset.empty()) {
    const Status st = io::applyImuPreset(c.imu_preset, &o);
    if (!st.ok()) return st;
  }
  o.l_b_ant_m = info.l_b_ant_m;
  o.R_v_b = info.R_v_b;
  o.l_b_out_m = info.l_b_truth_m;
  if (c.tau) o.smoothing_latency = *c.tau;
  if (c.lag_s) o.lag_s = *c.lag_s;
  if (c.max_propagation_s) o.max_propagation_s = *c.max_propagation_s;
  const Status s = o.validate();
  if (!s.ok()) return s;
  return o;
}

bool isSolution(const Estimate& e) {
  return e.status == EstimateStatus::kFused || e.status == EstimateStatus::kPropagating;
}

std::vector<eval::SegmentMetrics> scorePoints(const TruthTrack& truth, const std::vector<eval::SegmentSpec>& segs,
                                              std::vector<eval::EstimatePoint> ep) {
  if (truth.empty()) return {};
  std::sort(ep.begin(), ep.end(), [](const auto& a, const auto& b) { return a.t_ns < b.t_ns; });
  eval::MetricsOptions mo;
  mo.truth_1hz = true;
  return eval::evaluate(truth.points(), ep, segs, mo);
}

// Streams in batches of one period of IMU data, each with the fixes up to its
// newest sample; the last batch carries the remaining fixes and end_of_stream.
// The first `skip` batches are cut but not sent (the server has them: resume).
Status streamAll(const StreamConfig& c, Client& client, const std::vector<ImuSample>& imu,
                 const std::vector<GnssFix>& gnss, std::uint64_t skip, const ProgressFn& progress,
                 StreamResult* res) {
  const TimeNs period_ns = secondsToNs(1.0 / std::max(1e-3, c.batch_rate_hz));
  const TimeNs t_first = imu.front().t_ns;
  StreamProgress p;
  p.total_s = nsToSeconds(imu.back().t_ns - t_first);
  const auto wall0 = Clock::now();
  std::size_t g = 0;
  std::vector<ImuSample> batch_imu;
  std::vector<GnssFix> batch_gnss;
  std::uint64_t cut = 0;
  for (std::size_t i = 0; i < imu.size();) {
    batch_imu.clear();
    batch_gnss.clear();
    const TimeNs start = imu[i].t_ns;
    for (; i < imu.size() && (batch_imu.empty() || imu[i].t_ns - start < period_ns); ++i) batch_imu.push_back(imu[i]);
    for (; g < gnss.size() && gnss[g].t_ns <= batch_imu.back().t_ns; ++g) batch_gnss.push_back(gnss[g]);
    const bool last = i >= imu.size();
    if (last) {
      for (; g < gnss.size(); ++g) batch_gnss.push_back(gnss[g]);
    }
    if (++cut <= skip) continue;
    if (c.stop_after_batches > 0 && res->batches >= c.stop_after_batches) {
      res->stopped_early = true;
      break;
    }
    if (c.speed > 0.0) {  // pace: send when the batch's newest sample is due
      const double due_s = nsToSeconds(batch_imu.back().t_ns - t_first) / c.speed;
      std::this_thread::sleep_until(wall0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(due_s)));
    }
    const auto sent = Clock::now();
    Result<IngestReply> ack = client.sendMeasurements(c.vehicle_id, batch_imu, batch_gnss, last);
    if (!ack.ok()) return ack.status();
    const auto acked = Clock::now();
    res->ingest_latency_s.push_back(std::chrono::duration<double>(acked - sent).count());
    ++res->batches;
    res->imu_sent += batch_imu.size();
    res->gnss_sent += batch_gnss.size();
    res->imu_accepted += static_cast<std::size_t>(ack->imu_accepted);
    res->gnss_accepted += static_cast<std::size_t>(ack->gnss_accepted);
    res->rejected += static_cast<std::size_t>(ack->rejected);
    res->duplicates += ack->duplicate ? 1 : 0;
    if (progress) {
      p.data_s = nsToSeconds(batch_imu.back().t_ns - t_first);
      p.wall_s = std::chrono::duration<double>(acked - wall0).count();
      p.batches = res->batches;
      p.imu_sent = res->imu_sent;
      p.gnss_sent = res->gnss_sent;
      p.ingest_ms = 1e3 * res->ingest_latency_s.back();
      p.done = last;
      if (ack->current) {
        const Estimate& e = *ack->current;
        p.status = e.status;
        p.behind_s = nsToSeconds(batch_imu.back().t_ns - e.t_ns);
        p.error_m = isSolution(e) ? res->truth.error3dM(e.t_ns, e.lat_deg, e.lon_deg, e.h_m) : NAN;
      }
      progress(p);
    }
  }
  res->wall_time_s = std::chrono::duration<double>(Clock::now() - wall0).count();
  return Status::Ok();
}

Status fetchAndWrite(const StreamConfig& c, Client& client, StreamResult* res) {
  Result<std::vector<Estimate>> rt = client.trajectory(c.vehicle_id, TrajectoryKind::kRealtime);
  if (!rt.ok()) return rt.status();
  res->realtime = std::move(rt.value());
  Result<std::vector<Estimate>> sm = client.trajectory(c.vehicle_id, TrajectoryKind::kSmoothed);
  if (!sm.ok()) return sm.status();
  res->smoothed = std::move(sm.value());
  for (const auto& [paths, es, kind] : {std::tuple{&c.realtime_outputs, &res->realtime, "realtime"},
                                        std::tuple{&c.smoothed_outputs, &res->smoothed, "smoothed"}}) {
    for (const std::string& path : *paths) {
      const Status w = writeTrajectory(path, *es, c.vehicle_id, kind);
      if (!w.ok()) return w;
      res->files_written.push_back(path);
    }
  }
  for (const std::string& path : c.nmea_outputs) {
    Status w = writeTrajectory(path, res->realtime, c.vehicle_id, "realtime", OutputFormat::kNmea);
    if (!w.ok()) return w;
    res->files_written.push_back(path);
  }
  return Status::Ok();
}

}  // namespace

std::vector<eval::SegmentMetrics> scoreEstimates(const TruthTrack& truth, const std::vector<eval::SegmentSpec>& segs,
                                                 const std::vector<Estimate>& es) {
  std::vector<eval::EstimatePoint> ep;
  for (const Estimate& e : es) {
    // The claimed sigma (the transports carry the diagonal) feeds the integrity figures.
    if (isSolution(e)) ep.push_back({e.t_ns, e.lat_deg, e.lon_deg, e.h_m, e.cov_p_m2.diagonal().cwiseMax(0.0).cwiseSqrt()});
  }
  return scorePoints(truth, segs, std::move(ep));
}

std::vector<eval::SegmentMetrics> scoreGnss(const TruthTrack& truth, const std::vector<eval::SegmentSpec>& segs,
                                            const std::vector<GnssFix>& fixes) {
  std::vector<eval::EstimatePoint> ep;
  for (const GnssFix& f : fixes) {
    ep.push_back({f.t_ns, f.lat_deg, f.lon_deg, f.h_m, f.cov_enu_m2.diagonal().cwiseMax(0.0).cwiseSqrt()});
  }
  return scorePoints(truth, segs, std::move(ep));
}

Result<StreamResult> runStream(const StreamConfig& c, const ProgressFn& progress) {
  // Everything that can be checked before streaming is checked first.
  for (const auto* paths : {&c.realtime_outputs, &c.smoothed_outputs}) {
    for (const std::string& path : *paths) {
      Result<OutputFormat> f = outputFormatFor(path);
      if (!f.ok()) return f.status();
    }
  }
  Result<io::DatasetInfo> info = io::readDatasetJson(c.dataset_dir);
  if (!info.ok()) return info.status();
  Result<std::vector<ImuSample>> imu = io::readImuCsv(c.dataset_dir + "/imu.csv");
  if (!imu.ok()) return imu.status();
  if (imu->empty()) return Status(StatusCode::kNotFound, "no IMU samples in " + c.dataset_dir + "/imu.csv");
  Result<std::vector<GnssFix>> gnss = io::readGnss(c.gnss_path.empty() ? c.dataset_dir + "/gnss.pos" : c.gnss_path);
  if (!gnss.ok()) return gnss.status();
  Result<EstimatorOptions> options = sessionOptions(c, info.value());
  if (!options.ok()) return options.status();

  StreamResult res;
  res.options = options.value();
  res.gnss = std::move(gnss.value());
  // Truth (optional): rtfgo-replay scores against it; here also the live error.
  Result<std::vector<io::TruthSample>> truth = io::readTruthCsv(c.dataset_dir + "/truth.csv");
  if (truth.ok() && !truth->empty()) {
    std::vector<eval::TruthPoint> tp;
    for (const io::TruthSample& t : truth.value()) tp.push_back({t.t_ns, t.lat_deg, t.lon_deg, t.h_m});
    res.truth = TruthTrack(std::move(tp));
  }
  for (const io::Segment& seg : info->segments) {
    eval::SegmentSpec spec;
    spec.name = seg.name;
    for (const auto& w : seg.windows) spec.windows.push_back({w.first, w.second});
    res.segments.push_back(spec);
  }

  Client client(c.url, c.client);
  const Status created = client.createSession(c.vehicle_id, io::estimatorOptionsToJson(res.options));
  // HTTP 409 "session 'x' exists": with resume, continue it where the server is.
  const bool exists = created.code() == StatusCode::kFailedPrecondition &&
                      created.message().find("exists") != std::string::npos;
  if (!created.ok() && !(c.resume && exists)) return created;
  if (!created.ok()) {
    // One batch is one seq over HTTP only (over DDS a mixed batch takes one or two).
    if (client.transport() != TransportKind::kHttp) {
      return Status(StatusCode::kFailedPrecondition, "--resume needs HTTP: " + created.message());
    }
    Result<std::uint64_t> last = client.resumeSession(c.vehicle_id);
    if (!last.ok()) return last.status();
    res.resumed_after_seq = last.value();
  }
  Status s = streamAll(c, client, imu.value(), res.gnss, res.resumed_after_seq, progress, &res);
  if (s.ok() && res.stopped_early) {
    res.retries = client.retries();
    return res;  // left open on purpose: nothing to fetch, delete or score yet
  }
  if (s.ok()) s = fetchAndWrite(c, client, &res);
  res.retries = client.retries();
  if (c.delete_session) {
    const Status d = client.deleteSession(c.vehicle_id);
    if (s.ok() && !d.ok()) return d;
  }
  if (!s.ok()) return s;

  res.realtime_metrics = scoreEstimates(res.truth, res.segments, res.realtime);
  res.smoothed_metrics = scoreEstimates(res.truth, res.segments, res.smoothed);
  res.gnss_metrics = scoreGnss(res.truth, res.segments, res.gnss);
  return res;
}

}  // namespace rtfgo::stream

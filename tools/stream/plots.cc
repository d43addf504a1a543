#include "tools/stream/plots.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include "eval/metrics.h"
#include "eval/trajectory.h"
#include "tools/plot/error_vs_sigma.h"
#include "tools/plot/plot.h"

namespace rtfgo::stream {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kMaxGapS = 1.5;  // the evaluator's interpolation limit: lines do not bridge longer gaps

bool isSolution(const Estimate& e) {
  return e.status == EstimateStatus::kFused || e.status == EstimateStatus::kPropagating;
}

// East/north of the estimates with a solution; a NaN point (a gap in the line)
// where the track has no solution or jumps in time.
plot::Series enuTrack(const std::string& title, const std::vector<Estimate>& es, const LocalFrame& frame,
                      std::vector<TimeNs>* t_ns) {
  plot::Series s{title, {}, {}, "lines"};
  TimeNs last_ns = 0;
  bool open = false;
  for (const Estimate& e : es) {
    const bool gap = !isSolution(e) || e.t_ns - last_ns > secondsToNs(kMaxGapS);
    if (open && gap) {  // a NaN point breaks the line
      s.x.push_back(kNaN);
      s.y.push_back(kNaN);
      t_ns->push_back(e.t_ns);
      open = false;
    }
    if (!isSolution(e)) continue;
    const Eigen::Vector3d p = frame.toEnu(e.lat_deg, e.lon_deg, e.h_m);
    s.x.push_back(p.x());
    s.y.push_back(p.y());
    t_ns->push_back(e.t_ns);
    last_ns = e.t_ns;
    open = true;
  }
  return s;
}

std::vector<eval::EstimatePoint> points(const std::vector<Estimate>& es) {
  std::vector<eval::EstimatePoint> ep;
  for (const Estimate& e : es) {
    if (isSolution(e)) ep.push_back({e.t_ns, e.lat_deg, e.lon_deg, e.h_m, e.cov_p_m2.diagonal().cwiseMax(0.0).cwiseSqrt()});
  }
  std::sort(ep.begin(), ep.end(), [](const auto& a, const auto& b) { return a.t_ns < b.t_ns; });
  return ep;
}

std::vector<eval::EstimatePoint> points(const std::vector<GnssFix>& fixes) {
  std::vector<eval::EstimatePoint> ep;
  for (const GnssFix& f : fixes) {
    ep.push_back({f.t_ns, f.lat_deg, f.lon_deg, f.h_m, f.cov_enu_m2.diagonal().cwiseMax(0.0).cwiseSqrt()});
  }
  std::sort(ep.begin(), ep.end(), [](const auto& a, const auto& b) { return a.t_ns < b.t_ns; });
  return ep;
}

// 3D error over time, NaN (a gap) at the epochs without a solution; errors
// below kErrorFloorM are drawn at it (a log axis has no 0: GNSS input that IS
// the truth would vanish).
constexpr double kErrorFloorM = 1e-3;
plot::Series errorSeries(const std::string& title, const std::vector<eval::EpochError>& epochs, TimeNs t0_ns) {
  plot::Series s{title, {}, {}, "lines"};
  for (const eval::EpochError& e : epochs) {
    s.x.push_back(nsToSeconds(e.t_ns - t0_ns));
    s.y.push_back(e.solved ? std::max(kErrorFloorM, e.err_enu_m.norm()) : kNaN);
  }
  return s;
}

// The points of `s` whose time (t_s, parallel to s.x) lies in [t0, t1].
plot::Series window(const plot::Series& s, const std::vector<TimeNs>& t_ns, TimeNs t0, TimeNs t1) {
  plot::Series w{s.title, {}, {}, s.style};
  for (std::size_t k = 0; k < s.x.size(); ++k) {
    if (t_ns[k] >= t0 && t_ns[k] <= t1) {
      w.x.push_back(s.x[k]);
      w.y.push_back(s.y[k]);
    }
  }
  return w;
}

std::string fileSafe(const std::string& name) {
  std::string out;
  for (char c : name) out += std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' ? c : '_';
  return out.empty() ? "segment" : out;
}

}  // namespace

std::vector<std::pair<TimeNs, TimeNs>> gnssOutages(const std::vector<GnssFix>& fixes, double min_gap_s) {
  std::vector<TimeNs> t;
  for (const GnssFix& f : fixes) t.push_back(f.t_ns);
  std::sort(t.begin(), t.end());
  std::vector<TimeNs> dt;
  for (std::size_t k = 1; k < t.size(); ++k) dt.push_back(t[k] - t[k - 1]);
  std::vector<std::pair<TimeNs, TimeNs>> out;
  if (dt.empty()) return out;
  std::vector<TimeNs> sorted = dt;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
  const TimeNs limit = std::max(secondsToNs(min_gap_s), 3 * sorted[sorted.size() / 2]);
  for (std::size_t k = 0; k < dt.size(); ++k) {
    if (dt[k] > limit) out.emplace_back(t[k], t[k + 1]);
  }
  return out;
}

std::vector<double> availabilityCurve(const std::vector<eval::EpochError>& epochs, const eval::SegmentSpec& segment,
                                      const std::vector<double>& thetas_m) {
  std::vector<double> errors;  // solved epochs of the segment
  std::size_t total = 0;
  const TimeNs tol_ns = secondsToNs(eval::MetricsOptions{}.window_tol_s);
  for (const eval::EpochError& e : epochs) {
    if (!eval::inSegment(e.t_ns, segment, tol_ns)) continue;
    ++total;
    if (e.solved) errors.push_back(e.err_enu_m.norm());
  }
  std::sort(errors.begin(), errors.end());
  std::vector<double> out;
  for (double theta : thetas_m) {
    const auto n = std::upper_bound(errors.begin(), errors.end(), theta) - errors.begin();
    out.push_back(total == 0 ? kNaN : 100.0 * static_cast<double>(n) / static_cast<double>(total));
  }
  return out;
}

std::vector<NamedFigure> streamFigures(const StreamResult& r, const std::string& title) {
  std::vector<NamedFigure> figures;
  auto render = [&](const plot::Figure& fig, const std::string& name) { figures.push_back({name, fig}); };

  // Trajectory in ENU.
  LocalFrame frame = r.truth.frame();
  if (!frame.valid() && !r.gnss.empty()) frame = LocalFrame(r.gnss.front().lat_deg, r.gnss.front().lon_deg, r.gnss.front().h_m);
  if (!frame.valid()) return figures;  // nothing to draw
  plot::Figure traj;
  traj.title = title + ": trajectory (ENU at the " + (r.truth.empty() ? "first fix)" : "first truth point)");
  traj.x_label = "east [m]";
  traj.y_label = "north [m]";
  traj.equal_axes = true;
  traj.width_px = 1100;
  traj.height_px = 900;
  // Series k and the times of its points: truth, GNSS, real-time, smoothed.
  std::vector<std::vector<TimeNs>> times(4);
  plot::Series t{"truth", {}, {}, "lines"};
  for (std::size_t k = 0; k < r.truth.enu().size(); ++k) {
    t.x.push_back(r.truth.enu()[k].x());
    t.y.push_back(r.truth.enu()[k].y());
    times[0].push_back(r.truth.points()[k].t_ns);
  }
  traj.series.push_back(t);
  plot::Series g{"GNSS fixes", {}, {}, "points"};
  for (const GnssFix& f : r.gnss) {
    const Eigen::Vector3d p = frame.toEnu(f.lat_deg, f.lon_deg, f.h_m);
    g.x.push_back(p.x());
    g.y.push_back(p.y());
    times[1].push_back(f.t_ns);
  }
  traj.series.push_back(g);
  traj.series.push_back(enuTrack("real-time", r.realtime, frame, &times[2]));
  traj.series.push_back(enuTrack("smoothed", r.smoothed, frame, &times[3]));
  render(traj, "trajectory_enu.png");

  // A close-up of the outage where the real-time track drifts furthest from
  // the truth (the longest outage without truth), 5 s before to 10 s after.
  const std::vector<std::pair<TimeNs, TimeNs>> outages = gnssOutages(r.gnss);
  if (!outages.empty()) {
    std::size_t worst = 0;
    double worst_score = -1.0;
    for (std::size_t k = 0; k < outages.size(); ++k) {
      double score = nsToSeconds(outages[k].second - outages[k].first) * 1e-6;  // tie-break: length
      for (const Estimate& e : r.realtime) {
        if (e.t_ns < outages[k].first || e.t_ns > outages[k].second || !isSolution(e)) continue;
        const double err = r.truth.error3dM(e.t_ns, e.lat_deg, e.lon_deg, e.h_m);
        if (std::isfinite(err)) score = std::max(score, err);
      }
      if (score > worst_score) {
        worst_score = score;
        worst = k;
      }
    }
    const TimeNs a = outages[worst].first - secondsToNs(5.0), b = outages[worst].second + secondsToNs(10.0);
    plot::Figure zoom = traj;
    zoom.series.clear();
    for (std::size_t k = 0; k < traj.series.size(); ++k) zoom.series.push_back(window(traj.series[k], times[k], a, b));
    const double t_ref = r.truth.empty() ? nsToSeconds(r.gnss.front().t_ns) : nsToSeconds(r.truth.points().front().t_ns);
    char buf[160];
    std::snprintf(buf, sizeof(buf), ": GNSS outage %.0f-%.0f s (%.0f s long), 5 s before to 10 s after",
                  nsToSeconds(outages[worst].first) - t_ref, nsToSeconds(outages[worst].second) - t_ref,
                  nsToSeconds(outages[worst].second - outages[worst].first));
    zoom.title = title + buf + (worst_score >= 1e-3 ? ", worst real-time drift" : "");
    // The outage itself: the real-time estimates between the last fix before it and
    // the first fix after it, drawn over the track.
    plot::Series during = window(traj.series[2], times[2], outages[worst].first, outages[worst].second);
    during.title = "real-time during the outage";
    during.style = "points";
    zoom.series.push_back(during);
    zoom.width_px = 1100;
    zoom.height_px = 800;
    render(zoom, "trajectory_outage.png");
  }
  if (r.truth.empty()) return figures;

  // Error over time with the outages shaded.
  eval::MetricsOptions mo;
  mo.truth_1hz = true;
  const std::vector<eval::EpochError> e_rt = eval::epochErrors(r.truth.points(), points(r.realtime), mo);
  const std::vector<eval::EpochError> e_sm = eval::epochErrors(r.truth.points(), points(r.smoothed), mo);
  const std::vector<eval::EpochError> e_gn = eval::epochErrors(r.truth.points(), points(r.gnss), mo);
  const TimeNs t0 = r.truth.points().front().t_ns;
  plot::Figure err;
  err.title = title + ": 3D position error vs truth (1 Hz truth grid)";
  err.x_label = "time since the first truth epoch [s]";
  err.y_label = "3D error [m] (log scale; < 1 mm drawn at 1 mm)";
  err.log_y = true;
  err.width_px = 1400;
  err.height_px = 650;
  // An empty first series keeps the colours of the trajectory figure (series k = colour k).
  err.series.push_back({});
  // When the truth was made from the GNSS input itself (an RTK track as its own
  // truth), its error is zero and the line lies on the floor: the legend says so.
  std::vector<double> gnss_err;
  for (const eval::EpochError& e : e_gn) {
    if (e.solved) gnss_err.push_back(e.err_enu_m.norm());
  }
  std::sort(gnss_err.begin(), gnss_err.end());
  const bool gnss_is_truth = !gnss_err.empty() && gnss_err[gnss_err.size() / 2] < kErrorFloorM;
  err.series.push_back(errorSeries(
      gnss_is_truth ? "GNSS input (= the truth source: 0 m, drawn at the 1 mm floor)" : "GNSS input", e_gn, t0));
  err.series.push_back(errorSeries("real-time", e_rt, t0));
  err.series.push_back(errorSeries("smoothed", e_sm, t0));
  for (const auto& [a, b] : outages) err.shaded.push_back({nsToSeconds(a - t0), nsToSeconds(b - t0)});
  err.shaded_title = "GNSS outage";
  render(err, "error_time.png");

  // A(theta) per segment.
  std::vector<double> thetas;
  for (double lg = -2.0; lg <= 2.0 + 1e-9; lg += 0.01) thetas.push_back(std::pow(10.0, lg));
  std::vector<eval::SegmentSpec> segs = r.segments;
  if (segs.empty()) segs.push_back({"whole", {}});
  for (const eval::SegmentSpec& seg : segs) {
    plot::Figure av;
    av.title = title + ": availability A(theta), segment '" + seg.name + "'";
    av.x_label = "theta: 3D error bound [m] (log scale)";
    av.y_label = "A(theta): truth epochs solved within theta [%]";
    av.log_x = true;
    av.y_min = 0.0;  // every segment's figure on the same 0-100 % scale
    av.y_max = 100.0;
    av.series.push_back({});  // colours as in the trajectory figure
    for (const auto& [name, epochs] : {std::pair{"GNSS input", &e_gn}, std::pair{"real-time", &e_rt},
                                       std::pair{"smoothed", &e_sm}}) {
      av.series.push_back({name, thetas, availabilityCurve(*epochs, seg, thetas), "lines"});
    }
    render(av, "availability_" + fileSafe(seg.name) + ".png");
  }

  // Does the claimed sigma cover the error: 3D error vs claimed 3D sd per track.
  for (const auto& [name, epochs] : {std::pair{"gnss", &e_gn}, std::pair{"realtime", &e_rt},
                                     std::pair{"smoothed", &e_sm}}) {
    render(plot::errorVsSigmaFigure(title + ": 3D error vs claimed 3D sd (" + name + ")", *epochs),
           std::string("integrity_") + name + ".png");
  }
  return figures;
}

Result<std::vector<std::string>> writeStreamPlots(const std::string& dir, const StreamResult& r,
                                                  const std::string& title) {
  if (!plot::gnuplotAvailable()) {
    return Status(StatusCode::kFailedPrecondition, "--plot needs gnuplot on PATH (Debian gnuplot-nox)");
  }
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (!std::filesystem::is_directory(dir, ec)) return Status(StatusCode::kIoError, "cannot create '" + dir + "'");
  std::vector<std::string> written;
  for (const NamedFigure& f : streamFigures(r, title)) {
    const std::string path = (std::filesystem::path(dir) / f.file_name).string();
    const Status s = plot::renderPng(f.figure, path);
    if (!s.ok()) return s;
    written.push_back(path);
  }
  return written;
}

}  // namespace rtfgo::stream

// Accuracy table (the paper's Table: GNSS-only, batch, real time, per segment),
// error-vs-time figure and the service-availability curves A(theta).
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "tools/experiments/analyses.h"
#include "tools/experiments/integrity.h"
#include "tools/plot/error_vs_sigma.h"

namespace rtfgo::experiments {

namespace detail {

double availabilityAt(const eval::SegmentMetrics& m, double theta_m) {
  for (std::size_t i = 0; i < m.thresholds_m.size() && i < m.availability_at_pct.size(); ++i) {
    if (std::abs(m.thresholds_m[i] - theta_m) < 1e-9) return m.availability_at_pct[i];
  }
  return NAN;
}

const eval::SegmentMetrics* segmentOf(const RunOutcome& r, std::size_t k) {
  return r.ok && k < r.scored.metrics.size() ? &r.scored.metrics[k] : nullptr;
}

std::string fixed(double v, int digits) {
  char buf[48];
  std::snprintf(buf, sizeof(buf), "%.*f", digits, v);
  return buf;
}

plot::Series hline(const std::string& title, double x0, double x1, double y) {
  return plot::Series{title, {x0, x1}, {y, y}, "lines"};
}

}  // namespace detail

void FigureSink::add(const plot::Figure& fig, const std::string& name, Section* section) {
  if (!enabled_) return;
  const std::string file = name + ".png";
  plot::Figure sized = fig;  // one size for every figure of a results folder (keeps it small)
  sized.width_px = 860;
  sized.height_px = 560;
  Status s = plot::renderPng(sized, dir_ + "/" + file);
  if (s.ok()) {
    section->figures.push_back(file);
  } else {
    errors_.push_back(file + ": " + s.toString());
  }
}

namespace {

using detail::availabilityAt;
using detail::segmentOf;

void metricCells(const eval::SegmentMetrics* m, std::vector<Cell>* row) {
  auto v = [&](double x) { return Cell::num(m ? x : NAN); };
  row->push_back(v(m ? m->rmse_3d_m : NAN));
  row->push_back(v(m ? m->rmse_h_m : NAN));
  row->push_back(v(m ? m->rmse_v_m : NAN));
  row->push_back(v(m ? m->p95_3d_m : NAN));
  row->push_back(Cell::num(m ? m->availability_pct : NAN, 1));
  row->push_back(Cell::num(m ? availabilityAt(*m, 5.0) : NAN, 1));
  row->push_back(Cell::num(m ? availabilityAt(*m, 10.0) : NAN, 1));
  integrityCells(m, row);
}

// Seconds since the first truth epoch of the 1 Hz grid.
double relS(TimeNs t, TimeNs t0) { return 1e-9 * static_cast<double>(t - t0); }

}  // namespace

Section accuracySection(const DatasetRuns& d, const RunCache& cache, FigureSink& figs) {
  Section s;
  s.heading = "Accuracy";
  const RunOutcome& rt = cache.get(d.rt);
  const RunOutcome& batch = cache.get(d.batch);
  Table t;
  t.id = "accuracy";
  t.title = d.spec.label + ": 3D RMSE and availability on the 1 Hz truth grid";
  t.columns = {"segment", "method", "3D RMSE [m]", "H RMSE [m]", "V RMSE [m]", "p95 3D [m]",
               "availability [%]", "A(5 m) [%]", "A(10 m) [%]"};
  for (const std::string& c : integrityColumns()) t.columns.push_back(c);
  const std::string rt_name = "real time (tau 0, cap " + detail::fixed(rt.options.max_propagation_s, 0) + " s, lag " +
                              detail::fixed(rt.options.lag_s, 0) + " s)";
  for (std::size_t k = 0; k < d.truth.segments.size(); ++k) {
    const std::string seg = d.truth.segments[k].name;
    const std::pair<std::string, const eval::SegmentMetrics*> rows[] = {
        {"GNSS-only", k < d.gnss_only.metrics.size() ? &d.gnss_only.metrics[k] : nullptr},
        {"batch (tau max, lag inf)", segmentOf(batch, k)},
        {rt_name, segmentOf(rt, k)}};
    for (const auto& [name, m] : rows) {
      std::vector<Cell> row{Cell::str(seg), Cell::str(name)};
      metricCells(m, &row);
      t.rows.push_back(row);
    }
  }
  s.tables.push_back(t);
  for (const RunOutcome* r : {&rt, &batch}) {
    if (!r->ok) s.notes.push_back("Run failed: " + r->error);
  }
  char buf[200];
  std::snprintf(buf, sizeof(buf), "Real time: %zu fixes gated, %zu resets, estimator %.2f s; batch: %zu gated, %zu resets, %.2f s.",
                rt.gnss_gated, rt.resets, rt.wall_time_s, batch.gnss_gated, batch.resets, batch.wall_time_s);
  s.notes.push_back(buf);

  // 3D error vs time; GNSS gaps (truth epochs without a GNSS-only solution) shaded.
  const std::vector<eval::EpochError>& g = d.gnss_only.errors;
  if (!g.empty()) {
    plot::Figure f;
    f.title = d.spec.label + " (whole): 3D error vs time";
    f.x_label = "time since the first truth epoch [s]";
    f.y_label = "3D error [m]";
    const TimeNs t0 = g.front().t_ns;
    double gnss_rmse = d.gnss_only.metrics.empty() ? NAN : d.gnss_only.metrics.front().rmse_3d_m;
    f.log_y = std::isfinite(gnss_rmse) && gnss_rmse > 2.0;
    auto series = [&](const std::string& title, const std::vector<eval::EpochError>& e) {
      plot::Series out{title, {}, {}, "lines"};
      for (const eval::EpochError& x : e) {
        out.x.push_back(relS(x.t_ns, t0));
        out.y.push_back(x.solved ? x.err_enu_m.norm() : NAN);
      }
      return out;
    };
    f.series.push_back(series("GNSS-only", g));
    if (batch.ok) f.series.push_back(series("batch", batch.scored.errors));
    if (rt.ok) f.series.push_back(series("real time", rt.scored.errors));
    for (std::size_t i = 0; i < g.size();) {
      if (g[i].solved) {
        ++i;
        continue;
      }
      std::size_t j = i;
      while (j + 1 < g.size() && !g[j + 1].solved) ++j;
      f.shaded.push_back({relS(g[i].t_ns, t0) - 0.5, relS(g[j].t_ns, t0) + 0.5});
      i = j + 1;
    }
    f.shaded_title = "no GNSS solution";
    figs.add(f, "error_vs_time", &s);
  }

  // Stanford-style: 3D error vs claimed 3D sd per run, whole track.
  const std::pair<const char*, const Scored*> integrity_runs[] = {
      {"gnss_only", &d.gnss_only}, {"batch", batch.ok ? &batch.scored : nullptr}, {"realtime", rt.ok ? &rt.scored : nullptr}};
  for (const auto& [name, scored] : integrity_runs) {
    if (scored == nullptr) continue;
    figs.add(plot::errorVsSigmaFigure(d.spec.label + " (whole, " + name + "): 3D error vs claimed 3D sd", scored->errors),
             std::string("integrity_") + name, &s);
  }
  s.notes.push_back(
      "Integrity: misleading = NEES (sum over E/N/U of (error/sd)^2) > chi2(3, 0.99) = 11.34 (1 % for a consistent "
      "estimate), hazardous = 3D error > 10 m while the 3D sd < 3.33 m, over the solved epochs with a claimed sd "
      "(GNSS-only: the receiver's own sd). Figures integrity_*.png: 3D error vs claimed 3D sd per epoch, with the "
      "lines error = sd and error = 3 sd.");
  return s;
}

Section curvesSection(const DatasetRuns& d, const RunCache& cache, FigureSink& figs) {
  Section s;
  s.heading = "Service availability A(theta)";
  Table t;
  t.id = "availability_curves";
  t.title = d.spec.label + ": A(theta) = % of all truth epochs solved with 3D error <= theta";
  t.columns = {"segment", "method"};
  for (double th : curveThresholdsM()) t.columns.push_back("A(" + detail::fixed(th, th < 1 ? 1 : 0) + " m) [%]");
  std::vector<std::pair<std::string, const RunOutcome*>> methods;
  methods.push_back({"real time", &cache.get(d.rt)});
  for (const auto& [tau, key] : d.curves) methods.push_back({"smoothed tau " + std::to_string(tau), &cache.get(key)});
  methods.push_back({"batch", &cache.get(d.batch)});
  for (std::size_t k = 0; k < d.truth.segments.size(); ++k) {
    const std::string seg = d.truth.segments[k].name;
    plot::Figure f;
    f.title = d.spec.label + " (" + seg + "): service availability A(theta)";
    f.x_label = "3D error threshold theta [m]";
    f.y_label = "A(theta) [% of truth epochs]";
    f.log_x = true;
    auto addRow = [&](const std::string& name, const eval::SegmentMetrics* m) {
      std::vector<Cell> row{Cell::str(seg), Cell::str(name)};
      plot::Series ser{name, {}, {}, "linespoints"};
      for (double th : curveThresholdsM()) {
        const double a = m ? availabilityAt(*m, th) : NAN;
        row.push_back(Cell::num(a, 1));
        ser.x.push_back(th);
        ser.y.push_back(a);
      }
      t.rows.push_back(row);
      f.series.push_back(ser);
    };
    addRow("GNSS-only", k < d.gnss_only.metrics.size() ? &d.gnss_only.metrics[k] : nullptr);
    for (const auto& [name, r] : methods) addRow(name, segmentOf(*r, k));
    figs.add(f, "availability_" + seg, &s);
  }
  s.tables.push_back(t);
  s.notes.push_back("Smoothed tau runs use the default lag; batch = tau max, lag inf.");
  return s;
}

}  // namespace rtfgo::experiments

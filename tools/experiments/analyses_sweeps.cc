// The sweeps of issue 5: smoothing latency tau (with the per-state figure),
// marginalization lag, propagation cap; and the ablations of what goes beyond
// the paper. Each gives a wide table (one row per parameter value, columns per
// segment) and its figures.
#include <algorithm>
#include <cmath>
#include <limits>

#include "tools/experiments/analyses.h"
#include "tools/experiments/integrity.h"

namespace rtfgo::experiments {
namespace {

using detail::availabilityAt;
using detail::fixed;
using detail::hline;
using detail::segmentOf;

double rmseOf(const RunOutcome& r, std::size_t k) {
  const eval::SegmentMetrics* m = segmentOf(r, k);
  return m ? m->rmse_3d_m : NAN;
}
double availOf(const RunOutcome& r, std::size_t k) {
  const eval::SegmentMetrics* m = segmentOf(r, k);
  return m ? m->availability_pct : NAN;
}

// The state's own optimization cost (½Σρ(|r|²) of the factors touching it, at
// its release; EstimateLatency::state_cost) of the output nearest to t_ns, NaN
// if none within 0.6 s.
double stateCostAt(const RunOutcome& r, TimeNs t_ns) {
  const TimeNs tol = 600'000'000;
  TimeNs best_dt = std::numeric_limits<TimeNs>::max();
  double cost = NAN;
  auto it = std::lower_bound(r.output_state_cost.begin(), r.output_state_cost.end(),
                             std::make_pair(t_ns - tol, -std::numeric_limits<double>::infinity()));
  for (; it != r.output_state_cost.end() && it->first <= t_ns + tol; ++it) {
    const TimeNs dt = std::abs(it->first - t_ns);
    if (dt < best_dt) best_dt = dt, cost = it->second;
  }
  return cost;
}

std::vector<plot::Series> perSegmentSeries(const DatasetRuns& d, const std::string& suffix) {
  std::vector<plot::Series> out;
  for (const eval::SegmentSpec& s : d.truth.segments) out.push_back({s.name + suffix, {}, {}, "linespoints"});
  return out;
}

std::string lagName(double lag_s) { return std::isfinite(lag_s) ? fixed(lag_s, 0) : "inf"; }

}  // namespace

Section tauSweepSection(const DatasetRuns& d, const RunCache& cache, FigureSink& figs) {
  Section s;
  s.heading = "Smoothing-latency sweep (lag inf, no IMU propagation)";
  Table t;
  t.id = "tau_sweep";
  t.title = d.spec.label + ": 3D RMSE [m] / availability [%] vs smoothing latency tau (GNSS epochs)";
  t.columns = {"tau"};
  for (const eval::SegmentSpec& seg : d.truth.segments) {
    t.columns.push_back("3D RMSE " + seg.name + " [m]");
    t.columns.push_back("avail " + seg.name + " [%]");
    for (const std::string& c : integrityColumns(" " + seg.name)) t.columns.push_back(c);
  }
  std::vector<plot::Series> ser = perSegmentSeries(d, "");
  double tau_last = 1.0;
  auto addRow = [&](const std::string& name, const RunOutcome& r, double tau) {
    std::vector<Cell> row{Cell::str(name)};
    for (std::size_t k = 0; k < d.truth.segments.size(); ++k) {
      row.push_back(Cell::num(rmseOf(r, k)));
      row.push_back(Cell::num(availOf(r, k), 1));
      integrityCells(segmentOf(r, k), &row);
      if (std::isfinite(tau)) {
        ser[k].x.push_back(tau);
        ser[k].y.push_back(rmseOf(r, k));
      }
    }
    t.rows.push_back(row);
  };
  for (const auto& [tau, key] : d.taus) {
    addRow(std::to_string(tau), cache.get(key), tau);
    tau_last = std::max(tau_last, static_cast<double>(tau));
  }
  const RunOutcome& rmax = cache.get(d.tau_max);
  addRow("max", rmax, NAN);
  plot::Figure f;
  f.title = d.spec.label + ": 3D RMSE vs smoothing latency (lag inf, no propagation)";
  f.x_label = "smoothing latency tau [GNSS epochs]";
  f.y_label = "3D RMSE [m]";
  f.series = ser;
  for (std::size_t k = 0; k < d.truth.segments.size(); ++k) {
    f.series.push_back(hline(d.truth.segments[k].name + ", tau max", 0.0, tau_last, rmseOf(rmax, k)));
  }
  figs.add(f, "tau_sweep", &s);
  s.tables.push_back(t);

  // Per-state figure: two epochs of the whole track solved at every tau: the one
  // with the largest real-time (tau 0) error and the one nearest the median.
  std::vector<const RunOutcome*> runs;
  std::vector<int> taus;
  for (const auto& [tau, key] : d.taus) {
    runs.push_back(&cache.get(key));
    taus.push_back(tau);
  }
  if (runs.empty() || !runs.front()->ok) return s;
  const std::size_t n_epochs = runs.front()->scored.errors.size();
  std::vector<std::size_t> common;
  for (std::size_t i = 0; i < n_epochs; ++i) {
    bool all = true;
    for (const RunOutcome* r : runs) all = all && r->ok && i < r->scored.errors.size() && r->scored.errors[i].solved;
    if (all) common.push_back(i);
  }
  if (common.empty()) {
    s.notes.push_back("Per-state figure: no truth epoch is solved at every tau.");
    return s;
  }
  auto err0 = [&](std::size_t i) { return runs.front()->scored.errors[i].err_enu_m.norm(); };
  std::vector<std::size_t> by_err = common;
  std::sort(by_err.begin(), by_err.end(), [&](std::size_t a, std::size_t b) { return err0(a) < err0(b); });
  std::vector<std::size_t> chosen{by_err.back()};
  if (by_err.size() > 1) chosen.push_back(by_err[by_err.size() / 2]);
  Table st;
  st.id = "tau_states";
  st.title = d.spec.label + ": error and optimization cost of two states vs tau";
  st.columns = {"epoch [GPS s]", "tau", "3D error [m]", "state cost"};
  plot::Figure fe, fc;
  fe.title = d.spec.label + ": 3D error of two states vs tau (lag inf)";
  fe.x_label = "smoothing latency tau [GNSS epochs]";
  fe.y_label = "3D error of the state [m]";
  fc.title = d.spec.label + ": optimization cost of two states vs tau (lag inf)";
  fc.x_label = fe.x_label;
  fc.y_label = "cost of the state: 1/2 sum rho(|r|^2) of its factors [1]";
  fc.log_y = true;
  const TimeNs t0 = runs.front()->scored.errors.front().t_ns;
  for (std::size_t i : chosen) {
    const TimeNs t_ns = runs.front()->scored.errors[i].t_ns;
    const std::string name = "t = " + fixed(1e-9 * static_cast<double>(t_ns - t0), 0) + " s";
    plot::Series se{name, {}, {}, "linespoints"}, sc{name, {}, {}, "linespoints"};
    for (std::size_t r = 0; r < runs.size(); ++r) {
      const double e = runs[r]->scored.errors[i].err_enu_m.norm();
      const double c = stateCostAt(*runs[r], t_ns);
      st.rows.push_back({Cell::num(1e-9 * static_cast<double>(t_ns), 3), Cell::num(taus[r], 0), Cell::num(e, 3),
                         Cell::num(c, 1)});
      se.x.push_back(taus[r]);
      se.y.push_back(e);
      sc.x.push_back(taus[r]);
      sc.y.push_back(c);
    }
    fe.series.push_back(se);
    fc.series.push_back(sc);
    const RunOutcome& rm = cache.get(d.tau_max);
    if (rm.ok && i < rm.scored.errors.size() && rm.scored.errors[i].solved) {
      const double e_max = rm.scored.errors[i].err_enu_m.norm();
      fe.series.push_back(hline(name + ", tau max", 0.0, taus.back(), e_max));
      st.rows.push_back({Cell::num(1e-9 * static_cast<double>(t_ns), 3), Cell::str("max"), Cell::num(e_max, 3),
                         Cell::num(stateCostAt(rm, t_ns), 1)});
    }
  }
  figs.add(fe, "tau_states_error", &s);
  figs.add(fc, "tau_states_cost", &s);
  s.tables.push_back(st);
  s.notes.push_back(
      "Per-state figure: the states at the whole-track truth epochs with the largest and the median real-time "
      "error. The cost is the state's own share of the objective when it is released: 1/2 sum rho(|r|^2) over the "
      "factors touching it (IMU and bias factors to its neighbours, its GNSS/ZUPT/NHC factors, a prior on it).");
  return s;
}

Section lagSweepSection(const DatasetRuns& d, const RunCache& cache, FigureSink& figs) {
  Section s;
  s.heading = "Marginalization-lag sweep (tau 0, no IMU propagation)";
  Table t;
  t.id = "lag_sweep";
  t.title = d.spec.label + ": 3D RMSE and GNSS-epoch update time vs lag";
  t.columns = {"lag [s]"};
  for (const eval::SegmentSpec& seg : d.truth.segments) {
    t.columns.push_back("3D RMSE " + seg.name + " [m]");
    t.columns.push_back("avail " + seg.name + " [%]");
    for (const std::string& c : integrityColumns(" " + seg.name)) t.columns.push_back(c);
  }
  for (const char* c : {"mean update [ms]", "median update [ms]", "p99 update [ms]", "estimator wall [s]"}) t.columns.push_back(c);
  std::vector<plot::Series> ser = perSegmentSeries(d, "");
  plot::Series mean{"mean update", {}, {}, "linespoints"}, p99{"p99 update", {}, {}, "linespoints"};
  std::vector<std::pair<double, std::string>> all = d.lags;
  all.push_back({std::numeric_limits<double>::infinity(), d.lag_inf});
  double lag_min = 1e9, lag_max = 1.0;
  for (const auto& [lag, key] : all) {
    const RunOutcome& r = cache.get(key);
    std::vector<Cell> row{Cell::str(lagName(lag))};
    for (std::size_t k = 0; k < d.truth.segments.size(); ++k) {
      row.push_back(Cell::num(rmseOf(r, k)));
      row.push_back(Cell::num(availOf(r, k), 1));
      integrityCells(segmentOf(r, k), &row);
      if (std::isfinite(lag)) {
        ser[k].x.push_back(lag);
        ser[k].y.push_back(rmseOf(r, k));
      }
    }
    row.push_back(Cell::num(r.update_mean_ms, 3));
    row.push_back(Cell::num(r.update_median_ms, 3));
    row.push_back(Cell::num(r.update_p99_ms, 3));
    row.push_back(Cell::num(r.wall_time_s, 2));
    t.rows.push_back(row);
    if (std::isfinite(lag)) {
      mean.x.push_back(lag), mean.y.push_back(r.update_mean_ms);
      p99.x.push_back(lag), p99.y.push_back(r.update_p99_ms);
      lag_min = std::min(lag_min, lag), lag_max = std::max(lag_max, lag);
    }
  }
  s.tables.push_back(t);
  if (lag_min > lag_max) return s;
  const RunOutcome& inf = cache.get(d.lag_inf);
  plot::Figure fr;
  fr.title = d.spec.label + ": 3D RMSE vs marginalization lag (tau 0, no propagation)";
  fr.x_label = "marginalization lag [s]";
  fr.y_label = "3D RMSE [m]";
  fr.log_x = true;
  fr.series = ser;
  for (std::size_t k = 0; k < d.truth.segments.size(); ++k) {
    fr.series.push_back(hline(d.truth.segments[k].name + ", lag inf", lag_min, lag_max, rmseOf(inf, k)));
  }
  figs.add(fr, "lag_rmse", &s);
  plot::Figure ft;
  ft.title = d.spec.label + ": GNSS-epoch update time vs marginalization lag";
  ft.x_label = "marginalization lag [s]";
  ft.y_label = "update time [ms]";
  ft.log_x = ft.log_y = true;
  ft.series = {mean, p99, hline("mean, lag inf", lag_min, lag_max, inf.update_mean_ms),
               hline("p99, lag inf", lag_min, lag_max, inf.update_p99_ms)};
  figs.add(ft, "lag_time", &s);
  return s;
}

Section propagationSection(const DatasetRuns& d, const RunCache& cache, FigureSink& figs) {
  Section s;
  s.heading = "Propagation-cap sweep (real time, tau 0)";
  Table t;
  t.id = "propagation_sweep";
  t.title = d.spec.label + ": availability and 3D RMSE vs max_propagation_s";
  t.columns = {"cap [s]"};
  for (const eval::SegmentSpec& seg : d.truth.segments) {
    t.columns.push_back("avail " + seg.name + " [%]");
    t.columns.push_back("3D RMSE " + seg.name + " [m]");
    t.columns.push_back("A(10 m) " + seg.name + " [%]");
    for (const std::string& c : integrityColumns(" " + seg.name)) t.columns.push_back(c);
  }
  std::vector<plot::Series> av = perSegmentSeries(d, ""), rm = perSegmentSeries(d, "");
  for (const auto& [cap, key] : d.caps) {
    const RunOutcome& r = cache.get(key);
    std::vector<Cell> row{Cell::num(cap, 0)};
    for (std::size_t k = 0; k < d.truth.segments.size(); ++k) {
      const eval::SegmentMetrics* m = segmentOf(r, k);
      row.push_back(Cell::num(availOf(r, k), 1));
      row.push_back(Cell::num(rmseOf(r, k)));
      row.push_back(Cell::num(m ? availabilityAt(*m, 10.0) : NAN, 1));
      integrityCells(m, &row);
      av[k].x.push_back(cap), av[k].y.push_back(availOf(r, k));
      rm[k].x.push_back(cap), rm[k].y.push_back(rmseOf(r, k));
    }
    t.rows.push_back(row);
  }
  s.tables.push_back(t);
  plot::Figure fa;
  fa.title = d.spec.label + ": availability vs IMU propagation cap (real time)";
  fa.x_label = "max_propagation_s [s]";
  fa.y_label = "availability [% of truth epochs]";
  fa.series = av;
  figs.add(fa, "propagation_availability", &s);
  plot::Figure fr = fa;
  fr.title = d.spec.label + ": 3D RMSE vs IMU propagation cap (real time)";
  fr.y_label = "3D RMSE [m]";
  fr.series = rm;
  figs.add(fr, "propagation_rmse", &s);
  s.notes.push_back("Cap 0 runs as 1 ms (the estimator requires a positive cap): only the output at a fix's own time counts.");
  return s;
}

Section ablationSection(const DatasetRuns& d, const RunCache& cache, FigureSink& figs) {
  (void)figs;
  Section s;
  s.heading = "Ablations (real time, tau 0, default lag and cap)";
  Table t;
  t.id = "ablations";
  t.title = d.spec.label + ": effect of each addition beyond the paper (real time)";
  t.columns = {"variant", "change"};
  for (const eval::SegmentSpec& seg : d.truth.segments) {
    t.columns.push_back("3D RMSE " + seg.name + " [m]");
    t.columns.push_back("delta " + seg.name + " [m]");
    t.columns.push_back("avail " + seg.name + " [%]");
    for (const std::string& c : integrityColumns(" " + seg.name)) t.columns.push_back(c);
  }
  t.columns.push_back("gated");
  t.columns.push_back("resets");
  const RunOutcome* base = d.ablations.empty() ? nullptr : &cache.get(d.ablations.front().second);
  for (const auto& [ab, key] : d.ablations) {
    const RunOutcome& r = cache.get(key);
    std::vector<Cell> row{Cell::str(ab.name), Cell::str(ab.description)};
    for (std::size_t k = 0; k < d.truth.segments.size(); ++k) {
      row.push_back(Cell::num(rmseOf(r, k)));
      row.push_back(Cell::num(base ? rmseOf(r, k) - rmseOf(*base, k) : NAN));
      row.push_back(Cell::num(availOf(r, k), 1));
      integrityCells(segmentOf(r, k), &row);
    }
    row.push_back(Cell::num(static_cast<double>(r.gnss_gated), 0));
    row.push_back(Cell::num(static_cast<double>(r.resets), 0));
    t.rows.push_back(row);
    if (!r.ok) s.notes.push_back(ab.name + " failed: " + r.error);
  }
  s.tables.push_back(t);
  return s;
}

}  // namespace rtfgo::experiments

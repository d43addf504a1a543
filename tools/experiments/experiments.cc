#include "tools/experiments/experiments.h"

#include <chrono>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

#include "rtfgo/io/config_json.h"
#include "rtfgo/io/gnss_file.h"

namespace rtfgo::experiments {
namespace {

namespace fs = std::filesystem;

// Writes <out>/configs/<name>.json = base config with the overrides merged in.
Result<std::string> writeVariantConfig(const std::string& base_path, const Ablation& ab, const std::string& dir) {
  nlohmann::json base;
  if (base_path.empty()) {
    base = nlohmann::json::parse(io::estimatorOptionsToJson(EstimatorOptions{}), nullptr, false);
  } else {
    std::ifstream in(base_path);
    if (!in) return Status(StatusCode::kIoError, "cannot open config '" + base_path + "'");
    base = nlohmann::json::parse(in, nullptr, false);
  }
  if (base.is_discarded() || !base.is_object()) return Status(StatusCode::kParseError, "config is not a JSON object");
  const nlohmann::json over = nlohmann::json::parse(ab.overrides_json, nullptr, false);
  if (over.is_discarded() || !over.is_object()) {
    return Status(StatusCode::kParseError, "ablation '" + ab.name + "': overrides are not a JSON object");
  }
  base.merge_patch(over);
  const std::string path = dir + "/" + ab.name + ".json";
  std::ofstream out(path);
  out << base.dump(2) << "\n";
  if (!out.good()) return Status(StatusCode::kIoError, "cannot write " + path);
  // The config must parse (a typo in an override key fails here, not silently).
  Result<EstimatorOptions> check = io::loadEstimatorOptions(path);
  if (!check.ok()) return check.status();
  return path;
}

}  // namespace

Result<ExperimentReport> runExperiments(const ExperimentOptions& o) {
  const auto t_start = std::chrono::steady_clock::now();
  if (o.datasets.empty()) return Status(StatusCode::kInvalidArgument, "no dataset to run");
  if (o.out_dir.empty()) return Status(StatusCode::kInvalidArgument, "no output folder (--out)");
  std::error_code ec;
  fs::create_directories(o.out_dir + "/configs", ec);
  if (ec) return Status(StatusCode::kIoError, "cannot create " + o.out_dir + ": " + ec.message());

  // Ablation configs (the default row first).
  std::vector<std::pair<Ablation, std::string>> variants{
      {Ablation{"default", "config as given", "{}"}, o.config_path}};
  for (const Ablation& ab : o.grid.ablations) {
    Result<std::string> path = writeVariantConfig(o.config_path, ab, o.out_dir + "/configs");
    if (!path.ok()) return path.status();
    variants.push_back({ab, path.value()});
  }

  // Plan every run.
  RunCache cache;
  ExperimentReport report;
  std::vector<DatasetRuns> plans;
  const double inf = std::numeric_limits<double>::infinity();
  for (const DatasetSpec& spec : o.datasets) {
    Result<DatasetTruth> truth = loadDatasetTruth(spec.dir, spec.segments);
    Result<std::vector<GnssFix>> fixes = io::readGnss(spec.gnss_path);
    if (!truth.ok() || !fixes.ok()) {
      DatasetReport bad;
      bad.spec = spec;
      bad.error = !truth.ok() ? truth.status().toString() : fixes.status().toString();
      report.datasets.push_back(bad);
      continue;
    }
    DatasetRuns d;
    d.spec = spec;
    d.truth = truth.value();
    std::vector<eval::EstimatePoint> g;
    // The receiver's own sigma (.pos sd columns, NMEA GST) scores its integrity.
    for (const GnssFix& f : fixes.value()) {
      g.push_back({f.t_ns, f.lat_deg, f.lon_deg, f.h_m, f.cov_enu_m2.diagonal().cwiseMax(0.0).cwiseSqrt()});
    }
    d.gnss_only = score(d.truth, g);
    plans.push_back(std::move(d));
  }
  for (DatasetRuns& d : plans) {  // plans no longer grows: the truth pointers stay valid
    replay::ReplayConfig base;
    base.dataset_dir = d.spec.dir;
    base.gnss_path = d.spec.gnss_path;
    base.rinex_obs_path = d.spec.rinex_obs_path;
    base.rinex_nav_paths = d.spec.rinex_nav_paths;
    base.config_path = o.config_path;
    // "No propagation" (cap kZeroCapS) runs score the fused GNSS-epoch states only.
    auto with = [&](std::optional<int> tau, std::optional<double> lag, std::optional<double> cap, bool batch) {
      replay::ReplayConfig c = base;
      c.tau = tau;
      c.lag_s = lag;
      c.max_propagation_s = cap;
      c.batch = batch;
      return cache.request(c, &d.truth, cap && *cap == kZeroCapS);
    };
    d.rt = with(0, std::nullopt, std::nullopt, false);
    d.batch = with(std::nullopt, std::nullopt, std::nullopt, true);
    for (int tau : o.grid.curve_taus) d.curves.push_back({tau, with(tau, std::nullopt, std::nullopt, false)});
    for (int tau : o.grid.sweep_taus) d.taus.push_back({tau, with(tau, inf, kZeroCapS, false)});
    d.tau_max = with(std::nullopt, std::nullopt, kZeroCapS, true);
    for (double lag : o.grid.lags_s) d.lags.push_back({lag, with(0, lag, kZeroCapS, false)});
    d.lag_inf = with(0, inf, kZeroCapS, false);
    for (double cap : o.grid.caps_s) d.caps.push_back({cap, with(0, std::nullopt, cap > 0 ? cap : kZeroCapS, false)});
    for (const auto& [ab, path] : variants) {
      replay::ReplayConfig c = base;
      c.config_path = path;
      c.tau = 0;
      d.ablations.push_back({ab, cache.request(c, &d.truth)});
    }
  }
  if (!o.quiet) std::fprintf(stderr, "rtfgo-experiments: %zu distinct runs over %zu datasets\n", cache.size(), plans.size());
  cache.execute(o.jobs, o.quiet);
  report.runs = cache.size();

  // Analyses, files and figures per dataset.
  nlohmann::json all = nlohmann::json::object();
  for (const DatasetRuns& d : plans) {
    const std::string dir = o.out_dir + "/" + d.spec.id;
    fs::create_directories(dir, ec);
    if (ec) return Status(StatusCode::kIoError, "cannot create " + dir);
    FigureSink figs(dir, o.figures);
    DatasetReport dr;
    dr.spec = d.spec;
    dr.sections.push_back(accuracySection(d, cache, figs));
    dr.sections.push_back(curvesSection(d, cache, figs));
    dr.sections.push_back(tauSweepSection(d, cache, figs));
    dr.sections.push_back(lagSweepSection(d, cache, figs));
    dr.sections.push_back(propagationSection(d, cache, figs));
    dr.sections.push_back(ablationSection(d, cache, figs));
    nlohmann::json tables = nlohmann::json::object();
    for (const Section& s : dr.sections) {
      for (const Table& t : s.tables) {
        Status w = writeTable(t, dir);
        if (!w.ok()) return w;
        tables[t.id] = toJson(t);
      }
    }
    all[d.spec.id] = {{"label", d.spec.label}, {"dataset", d.spec.dir}, {"gnss", d.spec.gnss_path}, {"tables", tables}};
    for (const std::string& e : figs.errors()) report.figure_errors.push_back(d.spec.id + "/" + e);
    report.datasets.push_back(std::move(dr));
  }
  report.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();

  std::ofstream(o.out_dir + "/results.json") << all.dump(1) << "\n";
  std::ofstream md(o.out_dir + "/summary.md");
  md << summaryMarkdown(o, report);
  if (!md.good()) return Status(StatusCode::kIoError, "cannot write " + o.out_dir + "/summary.md");
  return report;
}

}  // namespace rtfgo::experiments

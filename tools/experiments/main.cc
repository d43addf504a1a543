// rtfgo-experiments: the analysis of issue 5 over a grid of configurations, as a
// results folder (CSV/JSON, PNG figures, summary.md). See --help.
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "tools/experiments/experiments.h"
#include "tools/plot/plot.h"

namespace {

const char* kUsage = R"(usage: rtfgo-experiments (--suite default | --dataset DIR [--gnss FILE] ...) --out DIR [options]

Runs the estimator in-process over a grid of configurations and writes a results folder:
summary.md, results.json, <dataset>/<table>.csv|.json and <dataset>/<figure>.png
(accuracy table, A(theta) curves, tau sweep + per-state figure, lag sweep, propagation-cap
sweep, ablations).

  --suite default        the repository's datasets: tests/data/drive-0708 (coast, urban) under
                         --root, urbannav-hk-mu1 (F9P, M8T) and walk-0827 under --shared-data
  --dataset DIR          a dataset folder (repeatable); --gnss after it picks its GNSS file
  --gnss FILE            GNSS input of the preceding --dataset (default DIR/gnss.pos)
  --config FILE          base estimator config (default: config/estimator.json under --root)
  --out DIR              results folder (required)
  --grid small|full      small = a reduced grid (1 curve tau, 2 lags, 4 propagation caps,
                         2 ablations per dataset), full = the docs/RESULTS.md grid (default small)
  --jobs N               runs in parallel (default 1; timings are cleanest with 1)
  --root DIR             repository root (default .)
  --shared-data DIR      shared data folder (default ROOT/../shared/data)
  --no-figures           tables only
  --quiet                no progress lines
  --help                 this text

Exit codes: 0 every run done and the folder written (or --help); 1 a dataset,
a config or the results folder failed (the message names it); 2 bad command line.
)";

}  // namespace

int main(int argc, char** argv) {
  namespace ex = rtfgo::experiments;
  ex::ExperimentOptions o;
  std::string root = ".", shared, grid = "small", config;
  bool suite = false, config_given = false;
  std::vector<ex::DatasetSpec> explicit_sets;
  std::string cmd = "rtfgo-experiments";
  for (int i = 1; i < argc; ++i) cmd += std::string(" ") + argv[i];
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](std::string* out) {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "rtfgo-experiments: %s needs a value\n", a.c_str());
        return false;
      }
      *out = argv[++i];
      return true;
    };
    std::string v;
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (a == "--suite") {
      if (!value(&v)) return 2;
      if (v != "default") {
        std::fprintf(stderr, "rtfgo-experiments: unknown suite '%s' (default)\n", v.c_str());
        return 2;
      }
      suite = true;
    } else if (a == "--dataset") {
      if (!value(&v)) return 2;
      explicit_sets.push_back(ex::datasetFromPaths(v, ""));
    } else if (a == "--gnss") {
      if (!value(&v)) return 2;
      if (explicit_sets.empty()) {
        std::fprintf(stderr, "rtfgo-experiments: --gnss must follow a --dataset\n");
        return 2;
      }
      explicit_sets.back() = ex::datasetFromPaths(explicit_sets.back().dir, v);
    } else if (a == "--config") {
      if (!value(&config)) return 2;
      config_given = true;
    } else if (a == "--out") {
      if (!value(&o.out_dir)) return 2;
    } else if (a == "--grid") {
      if (!value(&grid)) return 2;
    } else if (a == "--jobs") {
      if (!value(&v)) return 2;
      o.jobs = std::atoi(v.c_str());
      if (o.jobs < 1 || o.jobs > 64) {
        std::fprintf(stderr, "rtfgo-experiments: --jobs wants 1..64\n");
        return 2;
      }
    } else if (a == "--root") {
      if (!value(&root)) return 2;
    } else if (a == "--shared-data") {
      if (!value(&shared)) return 2;
    } else if (a == "--no-figures") {
      o.figures = false;
    } else if (a == "--quiet") {
      o.quiet = true;
    } else {
      std::fprintf(stderr, "rtfgo-experiments: unknown argument '%s' (see --help)\n", a.c_str());
      return 2;
    }
  }
  if (shared.empty()) shared = root + "/../shared/data";
  o.config_path = config_given ? config : root + "/config/estimator.json";
  o.command_line = cmd;
  rtfgo::Result<ex::Grid> g = ex::gridByName(grid);
  if (!g.ok()) {
    std::fprintf(stderr, "rtfgo-experiments: %s\n", g.status().toString().c_str());
    return 2;
  }
  o.grid = g.value();
  if (suite) {
    std::vector<std::string> missing;
    o.datasets = ex::defaultSuite(root, shared, &missing);
    for (const std::string& m : missing) std::fprintf(stderr, "rtfgo-experiments: skipping %s (not found)\n", m.c_str());
  }
  for (const ex::DatasetSpec& d : explicit_sets) o.datasets.push_back(d);
  if (o.datasets.empty() || o.out_dir.empty()) {
    std::fputs(kUsage, stderr);
    return 2;
  }
  if (o.figures && !rtfgo::plot::gnuplotAvailable()) {
    std::fprintf(stderr, "rtfgo-experiments: gnuplot not on PATH, writing tables only\n");
    o.figures = false;
  }
  rtfgo::Result<ex::ExperimentReport> r = ex::runExperiments(o);
  if (!r.ok()) {
    std::fprintf(stderr, "rtfgo-experiments: %s\n", r.status().toString().c_str());
    return 1;
  }
  for (const std::string& e : r->figure_errors) std::fprintf(stderr, "rtfgo-experiments: figure %s\n", e.c_str());
  std::printf("rtfgo-experiments: %zu runs, %.1f s; results in %s/summary.md\n", r->runs, r->wall_time_s,
              o.out_dir.c_str());
  return r->figure_errors.empty() ? 0 : 1;
}

// rtfgo-experiments: runs the estimator in-process (rtfgo::replay) over a grid of
// configurations on each dataset and writes a results folder:
//   <out>/summary.md                 Markdown: every table, every figure
//   <out>/results.json               every table of every dataset
//   <out>/configs/<variant>.json     the ablation configs that ran
//   <out>/<dataset id>/<table>.csv|.json and <figure>.png
// Tables: accuracy, availability_curves, tau_sweep, tau_states, lag_sweep,
// propagation_sweep, ablations (see analyses.h).
#pragma once

#include <string>
#include <vector>

#include "rtfgo/status.h"
#include "tools/experiments/analyses.h"
#include "tools/experiments/suite.h"

namespace rtfgo::experiments {

struct ExperimentOptions {
  std::vector<DatasetSpec> datasets;
  std::string config_path;     // base estimator config ("" = built-in defaults)
  std::string out_dir;
  Grid grid;
  int jobs = 1;                // runs in parallel (timings are cleanest with 1)
  bool figures = true;         // render PNGs (needs gnuplot)
  bool quiet = false;
  std::string command_line;    // recorded in summary.md
};

struct DatasetReport {
  DatasetSpec spec;
  std::vector<Section> sections;
  std::string error;           // non-empty: the dataset could not be loaded
};

struct ExperimentReport {
  std::vector<DatasetReport> datasets;
  std::size_t runs = 0;        // distinct estimator runs
  double wall_time_s = 0.0;
  std::vector<std::string> figure_errors;
};

Result<ExperimentReport> runExperiments(const ExperimentOptions& options);

// The Markdown summary of a report (what summary.md holds); figure links are
// relative to the results folder.
std::string summaryMarkdown(const ExperimentOptions& options, const ExperimentReport& report);

}  // namespace rtfgo::experiments

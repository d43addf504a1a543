// rtfgo-experiments: the analyses of issue 5, each from finished runs to a
// Section (tables + figures) of one dataset. Private to tools/experiments.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "tools/experiments/runs.h"
#include "tools/experiments/suite.h"
#include "tools/experiments/table.h"
#include "tools/plot/plot.h"

namespace rtfgo::experiments {

// The runs of one dataset (keys into the RunCache) and its GNSS-only scores.
struct DatasetRuns {
  DatasetSpec spec;
  DatasetTruth truth;
  Scored gnss_only;
  std::string rt, batch;                                 // accuracy table
  std::vector<std::pair<int, std::string>> curves;       // A(theta): smoothed tau, default lag
  std::vector<std::pair<int, std::string>> taus;         // tau sweep: lag inf, no propagation
  std::string tau_max;                                   // batch, no propagation
  std::vector<std::pair<double, std::string>> lags;      // lag sweep: tau 0, no propagation
  std::string lag_inf;
  std::vector<std::pair<double, std::string>> caps;      // propagation-cap sweep (0 = kZeroCapS)
  std::vector<std::pair<Ablation, std::string>> ablations;  // real time per variant ("default" first)
};

struct Section {
  std::string heading;
  std::vector<std::string> notes;        // Markdown paragraphs
  std::vector<Table> tables;
  std::vector<std::string> figures;      // file names, relative to the dataset folder
};

// Renders figures into one folder, collecting file names and errors.
class FigureSink {
 public:
  FigureSink(std::string dir, bool enabled) : dir_(std::move(dir)), enabled_(enabled) {}
  // Renders fig as <dir>/<name>.png and records it in *section (or an error).
  void add(const plot::Figure& fig, const std::string& name, Section* section);
  const std::vector<std::string>& errors() const { return errors_; }

 private:
  std::string dir_;
  bool enabled_;
  std::vector<std::string> errors_;
};

Section accuracySection(const DatasetRuns& d, const RunCache& cache, FigureSink& figs);
Section curvesSection(const DatasetRuns& d, const RunCache& cache, FigureSink& figs);
Section tauSweepSection(const DatasetRuns& d, const RunCache& cache, FigureSink& figs);
Section lagSweepSection(const DatasetRuns& d, const RunCache& cache, FigureSink& figs);
Section propagationSection(const DatasetRuns& d, const RunCache& cache, FigureSink& figs);
Section ablationSection(const DatasetRuns& d, const RunCache& cache, FigureSink& figs);

// --- small helpers shared by the analyses ---
namespace detail {

// A(theta) of a segment at one of curveThresholdsM(), NaN if absent.
double availabilityAt(const eval::SegmentMetrics& m, double theta_m);
// Segment k's metrics of a run, nullptr if the run failed.
const eval::SegmentMetrics* segmentOf(const RunOutcome& r, std::size_t k);
// "%.<digits>f".
std::string fixed(double v, int digits);
// A horizontal line from x0 to x1 at y (a reference level in a sweep figure).
plot::Series hline(const std::string& title, double x0, double x1, double y);

}  // namespace detail

}  // namespace rtfgo::experiments

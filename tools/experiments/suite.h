// rtfgo-experiments: what to run. A DatasetSpec names one dataset folder with one
// GNSS input; a Grid lists the parameter values of every experiment of issue 5
// (accuracy table, A(theta) curves, tau sweep, lag sweep, propagation-cap sweep,
// ablations). gridByName("small") is what CI runs; "full" regenerates docs/RESULTS.md.
#pragma once

#include <string>
#include <vector>

#include "rtfgo/status.h"

namespace rtfgo::experiments {

struct DatasetSpec {
  std::string id;                     // folder name in the results, e.g. "drive-0708-coast"
  std::string label;                  // figure/table title, e.g. "drive-0708 coast (RTK + 15 s outages)"
  std::string dir;                    // dataset folder (imu.csv, truth.csv, dataset.json)
  std::string gnss_path;              // GNSS input file
  std::vector<std::string> segments;  // segments to report (empty = all of dataset.json)
  // Tightly coupled rows: RINEX observations and navigation instead of gnss_path's
  // fixes, which then stand only for the GNSS-only comparison (RTKLIB's single point
  // solution of the same observations).
  std::string rinex_obs_path;
  std::vector<std::string> rinex_nav_paths;
};

// One ablation: a name, what it changes, and the config keys it overrides
// (JSON text of an object merged over the base config).
struct Ablation {
  std::string name, description, overrides_json;
};

struct Grid {
  std::string name;
  std::vector<int> curve_taus;         // A(theta) curves: smoothed tau (default lag), epochs
  std::vector<int> sweep_taus;         // tau sweep, lag inf, no propagation (tau max is always added)
  std::vector<double> lags_s;          // lag sweep, tau 0, no propagation (inf is always added), s
  std::vector<double> caps_s;          // propagation-cap sweep, tau 0, default lag, s (0 = 1 ms, see kZeroCapS)
  std::vector<Ablation> ablations;     // real-time rows against the default config
};

// The estimator rejects max_propagation_s <= 0; "no propagation" runs use this
// cap: at 10 Hz output only the tick at a fix's own time (0 s after it) counts.
constexpr double kZeroCapS = 1e-3;

// "small" (CI: seconds on the shipped dataset) or "full"; kInvalidArgument otherwise.
Result<Grid> gridByName(const std::string& name);

// The repository's datasets: the shipped tests/data/drive-0708 (coast and urban
// GNSS variants) under source_dir, and urbannav-hk-mu1 (F9P, M8T) and walk-0827
// under shared_data_dir. Entries whose files are missing are left out and named
// in *missing.
std::vector<DatasetSpec> defaultSuite(const std::string& source_dir, const std::string& shared_data_dir,
                                      std::vector<std::string>* missing);

// A spec for a --dataset DIR [--gnss FILE] pair (default GNSS: DIR/gnss.pos);
// id = folder name + "-" + GNSS file stem.
DatasetSpec datasetFromPaths(const std::string& dir, const std::string& gnss_path);

}  // namespace rtfgo::experiments

// rtfgo-experiments: one estimator run (an in-process rtfgo::replay) and a cache
// that runs each distinct configuration once, optionally on several threads, and
// keeps only what the experiments need (scores, epoch errors, update costs and
// times), not the whole trajectory.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "eval/types.h"
#include "tools/replay/replay.h"

namespace rtfgo::experiments {

// A(theta) thresholds of every experiment, m (log-spaced: the M8T errors reach 500 m).
const std::vector<double>& curveThresholdsM();

// The truth and segments of one dataset, loaded once, and the scoring of a track.
struct DatasetTruth {
  std::vector<eval::TruthPoint> truth;
  std::vector<eval::SegmentSpec> segments;  // as selected by the DatasetSpec, in its order
};
Result<DatasetTruth> loadDatasetTruth(const std::string& dir, const std::vector<std::string>& segment_names);

struct Scored {
  std::vector<eval::SegmentMetrics> metrics;  // per DatasetTruth::segments, thresholds curveThresholdsM()
  std::vector<eval::EpochError> errors;       // every 1 Hz truth epoch of the whole track
};
Scored score(const DatasetTruth& truth, const std::vector<eval::EstimatePoint>& est);

struct RunOutcome {
  bool ok = false;
  std::string error;                     // why not ok
  Scored scored;
  EstimatorOptions options;              // what ran
  double wall_time_s = 0.0;              // estimator only
  double update_mean_ms = 0.0, update_median_ms = 0.0, update_p99_ms = 0.0;  // GNSS-epoch updates
  std::size_t gnss_gated = 0, resets = 0, outputs = 0;
  // For the per-state figure: (output time, the state's own cost at its
  // release: EstimateLatency::state_cost), in output order.
  std::vector<std::pair<TimeNs, double>> output_state_cost;
};

// Key of a configuration: equal keys give the same run.
std::string runKey(const replay::ReplayConfig& c, bool fused_only = false);

class RunCache {
 public:
  // Registers a run (once per key) and returns its key. fused_only: score only the
  // smoothed/final states of GNSS epochs with an accepted fix (status fused) -
  // "no IMU propagation" for smoothed outputs, which otherwise include outage
  // nodes; real-time outputs obey max_propagation_s already.
  std::string request(const replay::ReplayConfig& config, const DatasetTruth* truth, bool fused_only = false);
  // Runs every registered run not yet done, on `jobs` threads; `progress` (may be
  // null) gets one line per finished run.
  void execute(int jobs, bool quiet);
  // A finished run (assert: requested and executed).
  const RunOutcome& get(const std::string& key) const;
  std::size_t size() const { return runs_.size(); }

 private:
  struct Entry {
    replay::ReplayConfig config;
    const DatasetTruth* truth = nullptr;
    bool fused_only = false;
    bool done = false;
    RunOutcome outcome;
  };
  std::map<std::string, Entry> runs_;
};

}  // namespace rtfgo::experiments

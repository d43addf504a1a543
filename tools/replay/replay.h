// The replay engine behind rtfgo-replay: runs the estimator in-process over a
// dataset folder (../shared/data layout) and scores it against the truth.
#pragma once

#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "eval/metrics.h"
#include "eval/table.h"
#include "io/dataset.h"
#include "rtfgo/estimator.h"

namespace rtfgo::replay {

struct ReplayConfig {
  std::string dataset_dir;                 // folder with imu.csv, gnss*.pos, truth.csv, dataset.json
  std::string gnss_path;                   // GNSS input file (default: <dataset>/gnss.pos)
  std::string config_path;                 // estimator JSON config (default: built-in defaults)
  std::string config_overrides_json;       // JSON object of estimator keys applied over the config (benchmarks, sweeps)
  std::optional<int> tau;                  // override smoothing_latency, GNSS epochs
  std::optional<double> lag_s;             // override lag, s
  std::optional<double> max_propagation_s; // override propagation cap, s
  double output_rate_hz = 10.0;            // real-time output rate, Hz
  bool batch = false;                      // tau max, lag inf, no propagation outputs
  std::string output_point = "truth_point";// "truth_point", "imu", "gnss_antenna"
  std::string antenna_point = "gnss_antenna"; // where the GNSS antenna is taken to be: dataset.json's
                                           // "gnss_antenna" lever arm, or "truth_point" / "imu" when it is doubted
  std::string imu_preset;                  // "" or an IMU grade preset (io/imu_presets.h), after the config
  std::string noise_set = "config";        // "config" or a dataset.json noise set name
  // Tightly coupled: RINEX observations and navigation files instead of gnss_path's fixes
  // (gnss/satellite_epoch_builder.h). Empty: the fixes.
  std::string rinex_obs_path;
  std::vector<std::string> rinex_nav_paths;
};

struct ReplayResult {
  EstimatorOptions options;                // what ran
  std::vector<Estimate> outputs;           // the trajectory that is scored (time order)
  std::vector<eval::SegmentMetrics> metrics;  // empty without truth
  std::size_t imu_samples = 0, gnss_fixes = 0;  // gnss_fixes: satellite epochs when tightly coupled
  std::size_t imu_rejected = 0, gnss_rejected = 0, gnss_gated = 0, resets = 0;
  std::size_t refinements = 0, refine_iterations = 0, refinements_failed = 0;  // batch refinements that ended a window
  std::size_t robust_window_updates = 0;  // fixed-lag updates re-solved in the robust window
  Eigen::Vector3d lever_arm_m = Eigen::Vector3d::Zero();  // antenna lever arm at the end (estimated if enabled), body, m
  double time_offset_s = 0.0;  // IMU-to-GNSS time offset at the end (estimated if enabled), s
  Eigen::Vector3d mount_correction_rad = Eigen::Vector3d::Zero();  // R_v_b correction at the end, vehicle frame, rad
  Eigen::Vector3d nhc_point_m = Eigen::Vector3d::Zero();           // IMU -> NHC point at the end, body frame, m
  double wall_time_s = 0.0;                // estimator only (after loading)
  std::vector<double> update_times_s;      // per GNSS-epoch update (whole update), s
  std::vector<UpdateSummary> updates;      // every update, in order (rtfgo-replay --log)
  double build_time_s = 0.0, solve_time_s = 0.0, marginalization_time_s = 0.0;  // sums over updates, s
  std::size_t solver_iterations = 0;       // sum over updates
  std::vector<std::string> warnings;
};

// Loads, runs and scores. Errors (missing files, bad config) come back as Status.
Result<ReplayResult> runReplay(const ReplayConfig& config);

}  // namespace rtfgo::replay

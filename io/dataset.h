// dataset.json of a data-pack folder: frames, lever arms, IMU noise sets,
// evaluation segments (see ../shared/data/README.md).
//
// Mapping:
//  * R_v_b (IMU body -> vehicle forward-right-down): "R_vehicle_frd_from_imu"
//    as is; "R_vehicle_from_imu" (UrbanNav: vehicle = x right, y forward,
//    z up) and "R_vehicle_rfu_from_imu" are converted RFU -> FRD;
//    "R_vehicle_flu_from_imu" FLU -> FRD. The matrix must be a rotation to
//    1e-3 (else kParseError) and is re-orthonormalized (nearest rotation, SVD).
//  * l_b_ant_m / l_b_truth_m: lever_arms_imu_frame_m.gnss_antenna /
//    .truth_point (IMU frame, m). Truth point missing -> antenna lever.
//  * imu_noise: every noise set found. A top-level object whose key starts
//    with "imu_noise" is a set of that name; an object nested in a set that
//    has noise keys is a set named by its own key (e.g.
//    "peer_filter_effective", "random_walk_equivalent_for_filters",
//    "measured_static_white_density"), its missing fields taken from the parent
//    (merged). Top-level sets other than "imu_noise" start from "imu_noise".
//    Keys: *white_noise_density_<unit>, *bias_random_walk_density_<unit>
//    (SI units only: radps_per_sqrtHz, mps2_per_sqrtHz, radps2_per_sqrtHz,
//    mps3_per_sqrtHz), turn_on_bias_sigma.{gyro_radps, accel_mps2}, the
//    per-axis *_per_sqrtHz_xyz arrays (white = RMS over the axes), and
//    {gyro,accel}_bias_instability_gauss_markov {sigma_radps | sigma_mps2,
//    tau_s}, folded into the set's bias random walk as sqrt(rw^2 + 2 sigma^2/tau)
//    (the estimator's bias is a random walk; same drift for t << tau).
//  * segments: "segments" {name: {start, end}} or {name: {windows: [[s, e]...]}}
//    (inclusive, GPS s). "whole" is always present (first): from segments,
//    else time_span, else imu t_first/t_last, else all time (with a warning).
// Missing or mistyped keys never fail the read: sensible defaults (identity,
// zero lever arms, ImuNoise{} defaults) and a message in `warnings`.
// Errors: dataset.json cannot be opened -> kIoError; not JSON / not an object
// -> kParseError; R not a rotation -> kParseError.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "rtfgo/options.h"
#include "rtfgo/status.h"
#include "rtfgo/time.h"

namespace rtfgo::io {

struct Segment {
  std::string name;
  std::vector<std::pair<TimeNs, TimeNs>> windows;  // inclusive [start, end], GPS ns
  bool contains(TimeNs t_ns) const;
};

struct DatasetInfo {
  std::string name, dir;
  Eigen::Vector3d l_b_ant_m = Eigen::Vector3d::Zero();    // GNSS antenna lever arm, IMU frame, m
  Eigen::Vector3d l_b_truth_m = Eigen::Vector3d::Zero();  // truth point lever arm, IMU frame, m
  Eigen::Matrix3d R_v_b = Eigen::Matrix3d::Identity();     // IMU body -> vehicle FRD
  std::map<std::string, ImuNoise> imu_noise;               // keyed by set name (see above)
  std::vector<Segment> segments;                           // "whole" first
  bool imu_synthetic = false;                              // imu_real_or_synthetic == "synthetic"
  std::string truth_attitude_convention;                   // e.g. "novatel_rfu", "" if none
  std::int64_t imu_samples = -1;                           // imu.samples, -1 if absent
  double imu_rate_hz = 0.0;                                // imu_rate_hz, 0 if absent
  double gnss_rate_hz = 0.0;                               // gnss_rate_hz, 0 if absent
  std::vector<std::string> warnings;                       // defaults taken, keys ignored

  // Segment by name, nullptr if absent.
  const Segment* segment(const std::string& name) const;
};

// Copies the dataset facts into `options`: imu = imu_noise[noise_set],
// l_b_ant_m, R_v_b (other fields untouched). kNotFound if the set is absent.
Status applyDatasetToOptions(const DatasetInfo& info, const std::string& noise_set, EstimatorOptions* options);

// Reads <dataset_dir>/dataset.json.
Result<DatasetInfo> readDatasetJson(const std::string& dataset_dir);

// The same from JSON text (dir is stored as given; used by readDatasetJson).
Result<DatasetInfo> parseDatasetJson(const std::string& json_text, const std::string& dataset_dir);

}  // namespace rtfgo::io

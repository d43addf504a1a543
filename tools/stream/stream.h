// The streaming engine behind rtfgo-stream: sends a dataset folder
// (../shared/data layout) to an rtfgo-server through rtfgo::Client as one
// vehicle, paced in data time (or as fast as the server takes it), fetches the
// real-time and smoothed trajectories at the end, writes them (format by
// extension, tools/stream/outputs.h) and scores them against the truth exactly
// like rtfgo-replay (tools/replay/replay.cc: eval::evaluate on the 1 Hz truth
// grid, per dataset.json segment).
//
// Transport: whatever rtfgo::Client makes of `url`: "http://HOST:PORT" or the
// DDS domain "dds://N" (loopback only). The engine uses only createSession,
// sendMeasurements, trajectory and deleteSession, all native on both.
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "eval/metrics.h"
#include "rtfgo/client.h"
#include "rtfgo/options.h"
#include "tools/stream/truth_track.h"

namespace rtfgo::stream {

struct StreamConfig {
  std::string url = "http://127.0.0.1:8080";
  std::string dataset_dir;          // imu.csv, gnss*.pos, truth.csv, dataset.json
  std::string gnss_path;            // GNSS file (RTKLIB .pos or NMEA); default <dataset>/gnss.pos
  std::string config_path;          // estimator JSON config sent as the session options ("" = defaults)
  std::string imu_preset;           // "" or an IMU grade preset applied over it (io/imu_presets.h)
  std::string vehicle_id = "rtfgo-stream";
  std::optional<int> tau = 2;       // smoothing latency override, GNSS epochs
  std::optional<double> lag_s;              // marginalization lag override, s
  std::optional<double> max_propagation_s;  // IMU-only propagation cap override, s
  double speed = 0.0;               // data seconds per wall second; 0 = as fast as possible
  double batch_rate_hz = 10.0;      // IMU batches per data second
  std::vector<std::string> realtime_outputs;  // files for the real-time trajectory (.pos/.csv/.geojson)
  std::vector<std::string> smoothed_outputs;  // files for the smoothed trajectory
  std::vector<std::string> nmea_outputs;      // the real-time trajectory as NMEA, whatever the extension
  bool delete_session = true;       // DELETE the session at the end
  // The session exists already (409; e.g. this tool was restarted mid-stream):
  // continue it after the batches the server has (its last_seq) instead of failing. HTTP only.
  bool resume = false;
  // Stop after this many batches were acknowledged, leaving the session open
  // and unfinished (a client stopped mid-stream; resume it later); 0 = stream all.
  std::size_t stop_after_batches = 0;
  ClientOptions client;             // timeouts, retries
};

// Live figures, reported after every batch (the printer throttles).
struct StreamProgress {
  double data_s = 0.0, total_s = 0.0;   // data time streamed / to stream, s from the first IMU sample
  double wall_s = 0.0;                  // since the first batch
  std::size_t batches = 0, imu_sent = 0, gnss_sent = 0;
  double ingest_ms = 0.0;               // last batch: request to acknowledgement
  std::optional<EstimateStatus> status; // of the current estimate in the last ack
  double error_m = NAN;                 // that estimate's 3D error vs the truth (NaN: no truth / no solution)
  double behind_s = NAN;                // newest sample sent - that estimate's time (data s)
  bool done = false;                    // the last batch was acknowledged
};
using ProgressFn = std::function<void(const StreamProgress&)>;

struct StreamResult {
  EstimatorOptions options;                        // sent as the session options
  std::size_t imu_sent = 0, gnss_sent = 0, batches = 0;
  std::size_t imu_accepted = 0, gnss_accepted = 0, duplicates = 0, rejected = 0;
  std::uint64_t resumed_after_seq = 0;             // --resume: batches the server had already (skipped)
  bool stopped_early = false;                      // stop_after_batches reached: nothing fetched
  std::uint64_t retries = 0;
  double wall_time_s = 0.0;                        // streaming, first batch to last ack
  std::vector<double> ingest_latency_s;            // per batch, request to ack
  std::vector<Estimate> realtime, smoothed;        // fetched at the end
  std::vector<GnssFix> gnss;                       // the GNSS input as read
  TruthTrack truth;                                // empty without truth.csv
  std::vector<eval::SegmentSpec> segments;         // dataset.json segments
  // Empty without truth: per segment, as rtfgo-replay prints them.
  std::vector<eval::SegmentMetrics> realtime_metrics, smoothed_metrics, gnss_metrics;
  std::vector<std::string> files_written;
};

// Errors (files, bad output extensions, server) come back as Status; the
// session is deleted on error too when configured. `progress` may be empty.
Result<StreamResult> runStream(const StreamConfig& config, const ProgressFn& progress = {});

// The scoring rtfgo-replay does: fused/propagating estimates only, 1 Hz truth grid.
std::vector<eval::SegmentMetrics> scoreEstimates(const TruthTrack& truth, const std::vector<eval::SegmentSpec>& segments,
                                                 const std::vector<Estimate>& estimates);
std::vector<eval::SegmentMetrics> scoreGnss(const TruthTrack& truth, const std::vector<eval::SegmentSpec>& segments,
                                            const std::vector<GnssFix>& fixes);

}  // namespace rtfgo::stream

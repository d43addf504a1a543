// Trajectory files written by rtfgo-stream, the format chosen by the file's
// extension:
//   .pos                RTKLIB .pos (io::writeRtklibPos; re-reads with io::readRtklibPos)
//   .csv                the rtfgo-replay CSV (io::writeEstimatesCsv: covariance, status, latency)
//   .geojson / .json    GeoJSON (RFC 7946): one Feature, a MultiLineString of
//                       [lon, lat, h] whose parts break where the trajectory has
//                       no solution or a gap longer than max_gap_s (so a map
//                       does not draw a straight line across an outage), with
//                       properties vehicle_id, kind, count, t_start_gps_s, t_end_gps_s.
//   .nmea               NMEA 0183 GGA/RMC/GST per estimate (io::writeNmea).
// Only fused/propagating estimates go into .pos and GeoJSON; the CSV has all.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "rtfgo/status.h"
#include "rtfgo/types.h"

namespace rtfgo::stream {

enum class OutputFormat { kPos, kCsv, kGeoJson, kNmea };

// The format for `path` by its extension (case-insensitive); kInvalidArgument
// naming the accepted extensions otherwise.
Result<OutputFormat> outputFormatFor(const std::string& path);

// GeoJSON text as described above.
std::string trajectoryGeoJson(const std::vector<Estimate>& estimates, const std::string& vehicle_id,
                              const std::string& kind, double max_gap_s = 1.5);

// Writes `estimates` (time order) to `path` in the format of its extension.
// The .pos file starts with "% rtfgo-stream VEHICLE KIND"; kind ("realtime" /
// "smoothed") also goes into the GeoJSON properties.
// `format` overrides the extension.
Status writeTrajectory(const std::string& path, const std::vector<Estimate>& estimates, const std::string& vehicle_id,
                       const std::string& kind, std::optional<OutputFormat> format = std::nullopt);

}  // namespace rtfgo::stream

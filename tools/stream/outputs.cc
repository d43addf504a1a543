#include "tools/stream/outputs.h"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <nlohmann/json.hpp>

#include "io/estimate_writers.h"
#include "io/nmea_writer.h"

namespace rtfgo::stream {
namespace {

bool endsWith(const std::string& s, const std::string& suffix) {
  if (s.size() < suffix.size()) return false;
  return std::equal(suffix.rbegin(), suffix.rend(), s.rbegin(),
                    [](char a, char b) { return a == std::tolower(static_cast<unsigned char>(b)); });
}

bool isSolution(const Estimate& e) {
  return e.status == EstimateStatus::kFused || e.status == EstimateStatus::kPropagating;
}

}  // namespace

Result<OutputFormat> outputFormatFor(const std::string& path) {
  if (endsWith(path, ".pos")) return OutputFormat::kPos;
  if (endsWith(path, ".csv")) return OutputFormat::kCsv;
  if (endsWith(path, ".geojson") || endsWith(path, ".json")) return OutputFormat::kGeoJson;
  if (endsWith(path, ".nmea")) return OutputFormat::kNmea;
  return Status(StatusCode::kInvalidArgument,
                "output '" + path + "': unknown extension (want .pos, .csv, .geojson, .json or .nmea)");
}

std::string trajectoryGeoJson(const std::vector<Estimate>& estimates, const std::string& vehicle_id,
                              const std::string& kind, double max_gap_s) {
  using nlohmann::json;
  const TimeNs max_gap_ns = secondsToNs(max_gap_s);
  json lines = json::array();
  json part = json::array();
  TimeNs last_ns = 0;
  std::size_t count = 0;
  double t0 = 0.0, t1 = 0.0;
  auto close = [&]() {
    if (part.size() >= 2) lines.push_back(part);  // a LineString needs two positions
    part = json::array();
  };
  for (const Estimate& e : estimates) {
    if (!isSolution(e)) {
      close();
      continue;
    }
    if (!part.empty() && e.t_ns - last_ns > max_gap_ns) close();
    part.push_back({e.lon_deg, e.lat_deg, e.h_m});
    last_ns = e.t_ns;
    if (count == 0) t0 = nsToSeconds(e.t_ns);
    t1 = nsToSeconds(e.t_ns);
    ++count;
  }
  close();
  const json feature = {{"type", "Feature"},
                        {"geometry", {{"type", "MultiLineString"}, {"coordinates", lines}}},
                        {"properties",
                         {{"vehicle_id", vehicle_id},
                          {"kind", kind},
                          {"count", count},
                          {"t_start_gps_s", t0},
                          {"t_end_gps_s", t1}}}};
  return json{{"type", "FeatureCollection"}, {"features", json::array({feature})}}.dump() + "\n";
}

Status writeTrajectory(const std::string& path, const std::vector<Estimate>& estimates, const std::string& vehicle_id,
                       const std::string& kind, std::optional<OutputFormat> forced) {
  Result<OutputFormat> format = forced ? Result<OutputFormat>(*forced) : outputFormatFor(path);
  if (!format.ok()) return format.status();
  switch (format.value()) {
    case OutputFormat::kPos:
      return io::writeRtklibPos(path, estimates, "rtfgo-stream " + vehicle_id + " " + kind);
    case OutputFormat::kCsv:
      return io::writeEstimatesCsv(path, estimates);
    case OutputFormat::kNmea: return io::writeNmea(path, estimates);
    case OutputFormat::kGeoJson: {
      std::ofstream out(path, std::ios::binary);
      if (!out) return Status(StatusCode::kIoError, "cannot write '" + path + "'");
      out << trajectoryGeoJson(estimates, vehicle_id, kind);
      return out ? Status::Ok() : Status(StatusCode::kIoError, "write failed: '" + path + "'");
    }
  }
  return Status(StatusCode::kInvalidArgument, "unknown output format");
}

}  // namespace rtfgo::stream

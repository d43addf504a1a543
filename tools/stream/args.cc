#include "tools/stream/args.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <cstdlib>
#include <limits>

namespace rtfgo::stream {
namespace {

bool parseNumber(const std::string& text, double* out) {
  if (text == "inf") {
    *out = std::numeric_limits<double>::infinity();
    return true;
  }
  char* end = nullptr;
  *out = std::strtod(text.c_str(), &end);
  return !text.empty() && end != nullptr && *end == '\0' && std::isfinite(*out);
}

Status bad(const std::string& flag, const std::string& what) {
  return Status(StatusCode::kInvalidArgument, flag + ": " + what + " (see --help)");
}

}  // namespace

const char* usageText() {
  return R"(usage: rtfgo-stream --dataset DIR [options]

Streams DIR (imu.csv, gnss.pos, dataset.json, optional truth.csv; the layout of
../shared/data/README.md) to an rtfgo-server as one vehicle: IMU in batches
(default 10 per data second), each GNSS fix in the batch that reaches its
timestamp, paced by --speed. At the end it fetches the real-time and smoothed
trajectories, writes them and, with truth present, prints per segment the
availability, 3D/horizontal/vertical RMSE and A(theta) on the 1 Hz truth grid
(rtfgo-replay's table) for the real-time, smoothed and GNSS-input tracks.

Server:
  --url URL              http://HOST:PORT (default http://127.0.0.1:8080)
  --dds                  use DDS (loopback-only domain 0) instead of HTTP: URL dds://0
  --dds-domain N         use DDS domain N (implies --dds)
  --token TOKEN          bearer token, if the server wants one
Data and session:
  --dataset DIR          dataset folder (required)
  --gnss FILE            GNSS input, RTKLIB .pos or NMEA (default DIR/gnss.pos)
  --vehicle ID           session / vehicle id (default rtfgo-stream)
  --config FILE          estimator JSON config (config/estimator.json format); the
                         session gets it (default: the built-in defaults) plus the
                         dataset's lever arms and IMU frame, whatever the server's own defaults
  --imu-preset NAME      IMU grade preset over the config: consumer | industrial | tactical |
                         navigation (config/imu-presets/)
  --tau N                smoothing latency, GNSS epochs (default 2)
  --lag S                marginalization lag, s
  --max-propagation S    IMU-only propagation cap after the last fix, s
  --keep-session         do not delete the session at the end
  --resume               if the session exists (e.g. this tool was restarted),
                         continue it after the batches the server has (its
                         last_seq) instead of failing (HTTP only)
  --stop-after N         stop after N acknowledged batches, leaving the session
                         open (resume it later with --resume)
  --retry-for S          ride out a server restart: retry a failed request
                         (no connection, 429, 503) for S seconds (default 30)
Pacing:
  --speed X              data seconds per wall second; 1 = real time, 0 = as
                         fast as the server takes it (default 0)
  --batch-rate HZ        IMU batches per data second (default 10)
Outputs (format by extension: .pos RTKLIB, .csv with covariance/status/latency,
.geojson or .json GeoJSON; each flag may be given several times):
  --out FILE             the real-time trajectory
  --smoothed-out FILE    the smoothed trajectory
  --nmea-out FILE        the real-time trajectory as NMEA 0183 GGA/RMC/GST (any
                         extension; --out FILE.nmea does the same)
  --plot DIR             PNG figures (gnuplot): trajectory_enu.png, error_time.png,
                         availability_<segment>.png
  --json                 print one JSON object instead of the tables
  --quiet                no progress display (default: a live bar on a terminal,
                         a line every 10 % otherwise)
  --help                 this text

Exit codes: 0 streamed (or --stop-after reached, or --help); 1 the server, the
data or an output failed (the message says which; the session is deleted unless
--keep-session, or left open after --stop-after); 2 bad command line.
)";
}

Result<CliOptions> parseArgs(const std::vector<std::string>& args) {
  CliOptions o;
  StreamConfig& c = o.stream;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    std::string v;
    auto take = [&]() -> bool {
      if (i + 1 >= args.size()) return false;
      v = args[++i];
      return true;
    };
    static const char* const kSwitches[] = {"--help", "-h", "--dds", "--keep-session", "--json", "--quiet", "--resume"};
    static const char* const kValued[] = {
        "--url",          "--dds-domain", "--token", "--dataset",         "--gnss",     "--vehicle",    "--config",
        "--imu-preset",   "--tau",        "--lag",   "--max-propagation", "--speed",    "--batch-rate", "--out",
        "--smoothed-out", "--nmea-out",   "--plot",  "--stop-after",      "--retry-for"};
    const auto in = [&a](const auto& list) { return std::find(std::begin(list), std::end(list), a) != std::end(list); };
    if (!in(kSwitches) && !in(kValued)) return Status(StatusCode::kInvalidArgument, "unknown argument '" + a + "' (see --help)");
    if (in(kValued) && !take()) return bad(a, "needs a value");
    double x = 0.0;
    if (a == "--help" || a == "-h") {
      o.help = true;
    } else if (a == "--url") {
      c.url = v;
    } else if (a == "--dds") {
      c.url = "dds://0";
    } else if (a == "--dds-domain") {
      if (!parseNumber(v, &x) || x < 0 || x > 232 || x != std::floor(x)) return bad(a, "wants a domain id 0..232");
      c.url = "dds://" + std::to_string(static_cast<int>(x));
    } else if (a == "--token") {
      c.client.bearer_token = v;
    } else if (a == "--dataset") {
      c.dataset_dir = v;
    } else if (a == "--gnss") {
      c.gnss_path = v;
    } else if (a == "--vehicle") {
      if (v.empty()) return bad(a, "wants a non-empty id");
      c.vehicle_id = v;
    } else if (a == "--config") {
      c.config_path = v;
    } else if (a == "--imu-preset") {
      c.imu_preset = v;
    } else if (a == "--tau") {
      if (!parseNumber(v, &x) || x < 0 || x > 1e6 || x != std::floor(x)) return bad(a, "wants a non-negative integer");
      c.tau = static_cast<int>(x);
    } else if (a == "--lag") {
      if (!parseNumber(v, &x) || !(x > 0)) return bad(a, "wants seconds > 0");
      c.lag_s = x;
    } else if (a == "--max-propagation") {
      if (!parseNumber(v, &x) || x < 0 || !std::isfinite(x)) return bad(a, "wants seconds >= 0");
      c.max_propagation_s = x;
    } else if (a == "--speed") {
      if (!parseNumber(v, &x) || x < 0 || !std::isfinite(x)) return bad(a, "wants a number >= 0");
      c.speed = x;
    } else if (a == "--batch-rate") {
      if (!parseNumber(v, &x) || !(x > 0) || x > 1000) return bad(a, "wants a rate in (0, 1000] Hz");
      c.batch_rate_hz = x;
    } else if (a == "--out") {
      c.realtime_outputs.push_back(v);
    } else if (a == "--smoothed-out") {
      c.smoothed_outputs.push_back(v);
    } else if (a == "--nmea-out") {
      c.nmea_outputs.push_back(v);
    } else if (a == "--plot") {
      o.plot_dir = v;
    } else if (a == "--resume") {
      c.resume = true;
    } else if (a == "--stop-after") {
      if (!parseNumber(v, &x) || x < 1 || x > 1e12 || x != std::floor(x)) return bad(a, "wants a batch count >= 1");
      c.stop_after_batches = static_cast<std::size_t>(x);
    } else if (a == "--retry-for") {
      if (!parseNumber(v, &x) || x < 0 || x > 86400) return bad(a, "wants seconds in [0, 86400]");
      c.client.retry_for_s = x;
    } else if (a == "--keep-session") {
      c.delete_session = false;
    } else if (a == "--json") {
      o.json = true;
    } else if (a == "--quiet") {
      o.quiet = true;
    } else {
      return Status(StatusCode::kInvalidArgument, "unknown argument '" + a + "' (see --help)");
    }
  }
  if (!o.help && c.dataset_dir.empty()) return Status(StatusCode::kInvalidArgument, "--dataset DIR is required (see --help)");
  return o;
}

}  // namespace rtfgo::stream

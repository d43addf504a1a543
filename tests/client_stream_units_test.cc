// The parts of rtfgo-stream (tools/stream) that need no server: the command
// line, the progress display, the output formats, GNSS outage detection, the
// A(theta) curve and the truth interpolation behind the live error.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "tools/stream/args.h"
#include "tools/stream/outputs.h"
#include "tools/stream/plots.h"
#include "tools/stream/progress.h"
#include "tools/stream/truth_track.h"

namespace rtfgo::stream {
namespace {

constexpr TimeNs kT0 = 1436038458 * kNsPerS;

Result<CliOptions> parse(std::vector<std::string> args) { return parseArgs(args); }

TEST(StreamArgs, FlagsFillTheConfig) {
  Result<CliOptions> o = parse({"--dataset", "d", "--gnss", "g.pos", "--url", "http://127.0.0.1:9", "--vehicle", "car-7",
                                "--speed", "1", "--batch-rate", "20", "--tau", "5", "--lag", "12.5",
                                "--max-propagation", "15", "--config", "c.json", "--out", "a.pos", "--out", "a.geojson",
                                "--smoothed-out", "b.csv", "--plot", "figs", "--json", "--quiet", "--keep-session",
                                "--token", "s3"});
  ASSERT_TRUE(o.ok()) << o.status().toString();
  const StreamConfig& c = o->stream;
  EXPECT_EQ(c.dataset_dir, "d");
  EXPECT_EQ(c.gnss_path, "g.pos");
  EXPECT_EQ(c.url, "http://127.0.0.1:9");
  EXPECT_EQ(c.vehicle_id, "car-7");
  EXPECT_DOUBLE_EQ(c.speed, 1.0);
  EXPECT_DOUBLE_EQ(c.batch_rate_hz, 20.0);
  EXPECT_EQ(c.tau, 5);
  EXPECT_EQ(c.lag_s, 12.5);
  EXPECT_EQ(c.max_propagation_s, 15.0);
  EXPECT_EQ(c.config_path, "c.json");
  EXPECT_EQ(c.realtime_outputs, (std::vector<std::string>{"a.pos", "a.geojson"}));
  EXPECT_EQ(c.smoothed_outputs, (std::vector<std::string>{"b.csv"}));
  EXPECT_EQ(c.client.bearer_token, "s3");
  EXPECT_FALSE(c.delete_session);
  EXPECT_EQ(o->plot_dir, "figs");
  EXPECT_TRUE(o->json);
  EXPECT_TRUE(o->quiet);
  EXPECT_FALSE(o->help);
}

TEST(StreamArgs, DefaultsAndDds) {
  Result<CliOptions> o = parse({"--dataset", "d"});
  ASSERT_TRUE(o.ok());
  EXPECT_EQ(o->stream.url, "http://127.0.0.1:8080");
  EXPECT_DOUBLE_EQ(o->stream.speed, 0.0);
  EXPECT_DOUBLE_EQ(o->stream.batch_rate_hz, 10.0);
  EXPECT_EQ(o->stream.tau, 2);
  EXPECT_FALSE(o->stream.max_propagation_s.has_value());
  EXPECT_TRUE(o->stream.delete_session);
  EXPECT_EQ(parse({"--dataset", "d", "--dds"})->stream.url, "dds://0");
  EXPECT_EQ(parse({"--dataset", "d", "--dds-domain", "7"})->stream.url, "dds://7");
  EXPECT_TRUE(parse({"--help"})->help);  // --help needs no dataset
  EXPECT_FALSE(o->stream.resume);
  EXPECT_EQ(o->stream.stop_after_batches, 0u);
  EXPECT_DOUBLE_EQ(o->stream.client.retry_for_s, 30.0);  // rides out a server restart by default
}

TEST(StreamArgs, ResumeStopAndRetry) {
  Result<CliOptions> o = parse({"--dataset", "d", "--resume", "--stop-after", "40", "--retry-for", "5"});
  ASSERT_TRUE(o.ok()) << o.status().toString();
  EXPECT_TRUE(o->stream.resume);
  EXPECT_EQ(o->stream.stop_after_batches, 40u);
  EXPECT_DOUBLE_EQ(o->stream.client.retry_for_s, 5.0);
  EXPECT_FALSE(parse({"--dataset", "d", "--stop-after", "0"}).ok());
  EXPECT_FALSE(parse({"--dataset", "d", "--retry-for", "-1"}).ok());
}

TEST(StreamArgs, BadValuesNameTheFlag) {
  const std::vector<std::pair<std::vector<std::string>, std::string>> bad = {
      {{}, "--dataset"},  // no dataset
      {{"--dataset"}, "--dataset: needs a value"},
      {{"--dataset", "d", "--speed", "-1"}, "--speed"},
      {{"--dataset", "d", "--speed", "fast"}, "--speed"},
      {{"--dataset", "d", "--batch-rate", "0"}, "--batch-rate"},
      {{"--dataset", "d", "--tau", "1.5"}, "--tau"},
      {{"--dataset", "d", "--max-propagation", "inf"}, "--max-propagation"},
      {{"--dataset", "d", "--dds-domain", "300"}, "--dds-domain"},
      {{"--dataset", "d", "--vehicle", ""}, "--vehicle"},
      {{"--dataset", "d", "--bogus"}, "'--bogus'"},
  };
  for (const auto& [args, expected] : bad) {
    Result<CliOptions> o = parse(args);
    ASSERT_FALSE(o.ok()) << ::testing::PrintToString(args);
    EXPECT_EQ(o.status().code(), StatusCode::kInvalidArgument);
    EXPECT_NE(o.status().message().find(expected), std::string::npos) << o.status().message();
  }
}

StreamProgress progressAt(double data_s, double total_s) {
  StreamProgress p;
  p.data_s = data_s;
  p.total_s = total_s;
  p.wall_s = data_s / 100.0;
  p.imu_sent = static_cast<std::size_t>(100 * data_s);
  p.gnss_sent = static_cast<std::size_t>(data_s);
  p.ingest_ms = 0.8;
  return p;
}

TEST(StreamProgressDisplay, FiguresAndBar) {
  StreamProgress p = progressAt(274.5, 549.0);
  EXPECT_EQ(formatProgressFigures(p), " 50.0%  t 274.5/549.0 s  x100.0  imu 27450  gnss 274  ingest 0.8 ms");
  p.status = EstimateStatus::kFused;
  p.error_m = 0.123;
  p.behind_s = 0.1;
  EXPECT_EQ(formatProgressFigures(p),
            " 50.0%  t 274.5/549.0 s  x100.0  imu 27450  gnss 274  err 0.12 m  ingest 0.8 ms  behind 0.10 s  fused");
  EXPECT_EQ(formatProgressBar(0.5, 10), "[#####-----]");
  EXPECT_EQ(formatProgressBar(1.5, 4), "[####]");
  EXPECT_EQ(formatProgressBar(-1.0, 3), "[---]");
}

TEST(StreamProgressDisplay, LineModePrintsEveryTenthAndQuietNothing) {
  std::ostringstream lines, quiet;
  ProgressPrinter line_printer(&lines, ProgressMode::kLines);
  ProgressPrinter quiet_printer(&quiet, ProgressMode::kOff);
  for (int k = 1; k <= 1000; ++k) {
    StreamProgress p = progressAt(0.549 * k, 549.0);
    p.done = k == 1000;
    line_printer(p);
    quiet_printer(p);
  }
  std::size_t n = 0;
  for (char ch : lines.str()) n += ch == '\n' ? 1 : 0;
  EXPECT_EQ(n, 11u) << lines.str();  // 0 %, 10 %, ..., 100 %
  EXPECT_NE(lines.str().find("100.0%"), std::string::npos);
  EXPECT_EQ(lines.str().find('\r'), std::string::npos);
  EXPECT_TRUE(quiet.str().empty());

  std::ostringstream bar;
  ProgressPrinter bar_printer(&bar, ProgressMode::kBar);
  StreamProgress last = progressAt(549.0, 549.0);
  last.done = true;
  bar_printer(last);
  EXPECT_EQ(bar.str().front(), '\r');
  EXPECT_EQ(bar.str().back(), '\n');
  EXPECT_NE(bar.str().find("[####################] 100.0%"), std::string::npos) << bar.str();
  // On a narrow terminal the line is cut to width - 1 so '\r' redraws it in place.
  std::ostringstream narrow;
  ProgressPrinter narrow_printer(&narrow, ProgressMode::kBar, 40);
  narrow_printer(last);
  EXPECT_EQ(narrow.str(), "\r" + (formatProgressBar(1.0, 20) + ' ' + formatProgressFigures(last)).substr(0, 39) + "\033[K\n");
}

Estimate estimateAt(double t_s, double lat, EstimateStatus status = EstimateStatus::kFused) {
  Estimate e;
  e.t_ns = kT0 + secondsToNs(t_s);
  e.status = status;
  e.lat_deg = lat;
  e.lon_deg = -105.0;
  e.h_m = 1600.0;
  return e;
}

TEST(StreamOutputs, FormatByExtension) {
  EXPECT_EQ(outputFormatFor("a/rt.pos").value(), OutputFormat::kPos);
  EXPECT_EQ(outputFormatFor("rt.CSV").value(), OutputFormat::kCsv);
  EXPECT_EQ(outputFormatFor("rt.geojson").value(), OutputFormat::kGeoJson);
  EXPECT_EQ(outputFormatFor("rt.json").value(), OutputFormat::kGeoJson);
  EXPECT_EQ(outputFormatFor("rt.txt").status().code(), StatusCode::kInvalidArgument);
  EXPECT_FALSE(outputFormatFor("pos").ok());
}

TEST(StreamOutputs, GeoJsonBreaksAtNoSolutionAndGaps) {
  std::vector<Estimate> es;
  for (int k = 0; k < 5; ++k) es.push_back(estimateAt(0.1 * k, 40.0 + 1e-6 * k));      // part 1
  es.push_back(estimateAt(0.6, 40.1, EstimateStatus::kNoSolution));                     // break
  for (int k = 0; k < 3; ++k) es.push_back(estimateAt(1.0 + 0.1 * k, 40.2));            // part 2
  for (int k = 0; k < 2; ++k) es.push_back(estimateAt(5.0 + 0.1 * k, 40.3, EstimateStatus::kPropagating));  // gap > 1.5 s: part 3
  es.push_back(estimateAt(9.0, 40.4));                                                  // a single point: no LineString
  const nlohmann::json j = nlohmann::json::parse(trajectoryGeoJson(es, "car-1", "realtime"));
  EXPECT_EQ(j["type"], "FeatureCollection");
  ASSERT_EQ(j["features"].size(), 1u);
  const nlohmann::json& f = j["features"][0];
  EXPECT_EQ(f["geometry"]["type"], "MultiLineString");
  const nlohmann::json& parts = f["geometry"]["coordinates"];
  ASSERT_EQ(parts.size(), 3u);
  EXPECT_EQ(parts[0].size(), 5u);
  EXPECT_EQ(parts[1].size(), 3u);
  EXPECT_EQ(parts[2].size(), 2u);
  EXPECT_DOUBLE_EQ(parts[0][1][0].get<double>(), -105.0);  // [lon, lat, h]
  EXPECT_DOUBLE_EQ(parts[0][1][1].get<double>(), 40.0 + 1e-6);
  EXPECT_DOUBLE_EQ(parts[0][1][2].get<double>(), 1600.0);
  EXPECT_EQ(f["properties"]["count"], 11);
  EXPECT_EQ(f["properties"]["vehicle_id"], "car-1");
  EXPECT_EQ(f["properties"]["kind"], "realtime");
  EXPECT_NEAR(f["properties"]["t_end_gps_s"].get<double>() - f["properties"]["t_start_gps_s"].get<double>(), 9.0, 1e-6);
}

TEST(StreamPlots, OutagesAreGapsLongerThanTheNormalInterval) {
  std::vector<GnssFix> fixes;
  auto add = [&](double t_s) {
    GnssFix f;
    f.t_ns = kT0 + secondsToNs(t_s);
    fixes.push_back(f);
  };
  for (int k = 0; k < 20; ++k) add(k);          // 1 Hz
  for (int k = 36; k < 50; ++k) add(k);         // 16 s outage after t = 19
  add(51.5);                                    // 2.5 s: not an outage (< 3 x median 1 s)
  for (int k = 60; k < 62; ++k) add(k);         // 8.5 s outage
  const auto out = gnssOutages(fixes);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].first, kT0 + 19 * kNsPerS);
  EXPECT_EQ(out[0].second, kT0 + 36 * kNsPerS);
  EXPECT_EQ(out[1].first, kT0 + secondsToNs(51.5));
  EXPECT_TRUE(gnssOutages({}).empty());
}

TEST(StreamPlots, AvailabilityCurveCountsAllEpochsOfTheSegment) {
  std::vector<eval::EpochError> epochs;
  for (int k = 0; k < 10; ++k) {
    eval::EpochError e;
    e.t_ns = kT0 + k * kNsPerS;
    e.solved = k < 8;                                   // 2 unsolved
    e.err_enu_m = Eigen::Vector3d(0.5 * k, 0.0, 0.0);   // 0, 0.5, ..., 3.5 m
    epochs.push_back(e);
  }
  const std::vector<double> thetas{0.1, 1.0, 3.5, 100.0};
  EXPECT_EQ(availabilityCurve(epochs, {"whole", {}}, thetas), (std::vector<double>{10.0, 30.0, 80.0, 80.0}));
  eval::SegmentSpec late{"late", {{kT0 + 5 * kNsPerS, kT0 + 9 * kNsPerS}}};  // k = 5..9: 2.5, 3, 3.5 m + 2 unsolved
  EXPECT_EQ(availabilityCurve(epochs, late, thetas), (std::vector<double>{0.0, 0.0, 60.0, 60.0}));
}

TEST(StreamTruthTrack, InterpolatesInsideGapsOnly) {
  std::vector<eval::TruthPoint> pts;
  const double dlat = 1e-5;  // ~1.11 m north per step
  for (int k : {2, 0, 1, 5}) pts.push_back({kT0 + k * kNsPerS, 40.0 + dlat * k, -105.0, 1600.0});  // unsorted; 1 -> 2 -> 5 has a 3 s gap
  const TruthTrack t(pts);
  ASSERT_FALSE(t.empty());
  EXPECT_EQ(t.points().front().t_ns, kT0);
  EXPECT_NEAR(t.enu().front().norm(), 0.0, 1e-9);  // the origin is the first point
  const auto mid = t.enuAt(kT0 + kNsPerS / 2);
  ASSERT_TRUE(mid.has_value());
  EXPECT_NEAR(mid->y(), 0.5 * t.enu()[1].y(), 1e-6);
  EXPECT_GT(t.enu()[1].y(), 1.0);
  EXPECT_FALSE(t.enuAt(kT0 + 3 * kNsPerS).has_value());   // 2 -> 5 is longer than 1.5 s
  EXPECT_FALSE(t.enuAt(kT0 - 1).has_value());             // no extrapolation
  EXPECT_TRUE(t.enuAt(kT0 + 5 * kNsPerS).has_value());    // on the last sample
  // 2 m east of the truth at t = 1 s.
  const LocalFrame& f = t.frame();
  double lat = 0, lon = 0, h = 0;
  f.toLlh(t.enu()[1] + Eigen::Vector3d(2.0, 0.0, 0.0), &lat, &lon, &h);
  EXPECT_NEAR(t.error3dM(kT0 + kNsPerS, lat, lon, h), 2.0, 1e-6);
  EXPECT_TRUE(std::isnan(t.error3dM(kT0 + 4 * kNsPerS, lat, lon, h)));
  EXPECT_TRUE(TruthTrack().empty());
}

}  // namespace
}  // namespace rtfgo::stream

// An outside project's use of the installed rtfgo client (find_package(rtfgo):
// rtfgo::client, rtfgo::io), built by tests/client_install_test.cc against a
// `cmake --install` prefix and by .ci/package-check against the extracted
// Debian packages.
//   consumer DATASET_DIR NMEA_FILE [http://HOST:PORT]
// Reads DATASET_DIR/imu.csv and gnss.pos and the NMEA log with the installed
// readers, round-trips typed EstimatorOptions through JSON, shows that an HTTP
// client maps no Cyclone DDS while a dds:// client loads the plugin; with a
// server URL it also streams the first 60 s of the data set to a session created
// with those typed options and prints how many smoothed states came back.
// Prints "|key value|" fields the callers look for; exit 0 = all steps worked.
#include <rtfgo/buffered_sender.h>
#include <rtfgo/client.h>
#include <rtfgo/io/config_json.h>
#include <rtfgo/io/imu_csv.h>
#include <rtfgo/io/nmea.h>
#include <rtfgo/io/rtklib_pos.h>
#include <rtfgo/options.h>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

bool mapped(const char* name) {
  std::ifstream maps("/proc/self/maps");
  for (std::string line; std::getline(maps, line);) {
    if (line.find(name) != std::string::npos) return true;
  }
  return false;
}

int main(int argc, char** argv) {
  if (argc != 3 && argc != 4) return 2;
  const std::string dir = argv[1];
  rtfgo::Client bad("dds://999");  // malformed: an error value, no throw
  rtfgo::Client http("http://127.0.0.1:1");
  std::printf("%s|http %d|\n", bad.initStatus().toString().c_str(), http.transport() == rtfgo::TransportKind::kHttp);

  rtfgo::io::ReadReport report;
  rtfgo::Result<std::vector<rtfgo::ImuSample>> imu = rtfgo::io::readImuCsv(dir + "/imu.csv", &report);
  rtfgo::Result<std::vector<rtfgo::GnssFix>> pos = rtfgo::io::readRtklibPos(dir + "/gnss.pos");
  rtfgo::Result<std::vector<rtfgo::GnssFix>> nmea = rtfgo::io::readNmea(argv[2]);
  if (!imu.ok() || !pos.ok() || !nmea.ok() || nmea->empty()) return 3;
  int q1 = 0;
  for (const rtfgo::GnssFix& f : pos.value()) q1 += f.quality == 1;
  const Eigen::Matrix3d& c = nmea->front().cov_enu_m2;
  std::printf("|imu %zu skipped %zu|\n|pos %zu q1 %d|\n|nmea %zu sd_e %.2f sd_n %.2f sd_u %.2f|\n", imu->size(),
              report.skipped, pos->size(), q1, nmea->size(), std::sqrt(c(0, 0)), std::sqrt(c(1, 1)),
              std::sqrt(c(2, 2)));

  rtfgo::EstimatorOptions o;  // typed options, to and from the JSON the server takes
  o.lag_s = 5.0;
  o.gnss_loss = rtfgo::RobustLoss::kCauchy;
  rtfgo::Result<rtfgo::EstimatorOptions> back = rtfgo::io::parseEstimatorOptions(rtfgo::io::estimatorOptionsToJson(o));
  rtfgo::Result<rtfgo::EstimatorOptions> refused = rtfgo::io::parseEstimatorOptions(R"json({"lag_s": -1})json");
  if (!back.ok() || refused.ok()) return 4;
  std::printf("|options lag_s %.1f cauchy %d bad '%s'|\n", back->lag_s, back->gnss_loss == rtfgo::RobustLoss::kCauchy,
              refused.status().toString().c_str());

  rtfgo::GnssFix unset = pos->front();  // a fix whose covariance was never set
  unset.cov_enu_m2 = rtfgo::GnssFix{}.cov_enu_m2;
  std::printf("|unset covariance refused: %s|\n", http.sendGnss("car", {unset}).status().toString().c_str());

  if (argc == 4) {  // a live server: a session with the typed options, 60 s of the data in time order
    rtfgo::Client server(argv[3]);
    const std::string id = "consumer";
    if (rtfgo::Status s = server.createSession(id, rtfgo::io::estimatorOptionsToJson(o)); !s.ok()) {
      std::printf("createSession: %s\n", s.toString().c_str());
      return 6;
    }
    {
      rtfgo::BufferedSender sender(server, id);
      const rtfgo::TimeNs end_ns = imu->front().t_ns + rtfgo::secondsToNs(60.0);
      std::size_t g = 0;
      for (const rtfgo::ImuSample& s : imu.value()) {
        if (s.t_ns > end_ns) break;
        for (; g < pos->size() && pos.value()[g].t_ns <= s.t_ns; ++g) {
          if (!sender.addGnss(pos.value()[g]).ok()) return 7;
        }
        if (!sender.addImu(s).ok()) return 7;
      }
      rtfgo::Result<rtfgo::IngestReply> end = sender.finish();
      if (!end.ok()) {
        std::printf("finish: %s\n", end.status().toString().c_str());
        return 7;
      }
    }
    rtfgo::Result<std::vector<rtfgo::Estimate>> smoothed = server.trajectory(id, rtfgo::TrajectoryKind::kSmoothed);
    std::printf("|smoothed %zu|\n", smoothed.ok() ? smoothed->size() : 0);
    if (!smoothed.ok() || smoothed->empty() || !server.deleteSession(id).ok()) return 8;
  }

  const bool before = mapped("libddsc");
  rtfgo::Client dds("dds://0");  // loads rtfgo/librtfgo_client_dds.so (and so Cyclone DDS)
  std::printf("|dds mapped before %d after %d| %s\n", before, mapped("librtfgo_client_dds.so") && mapped("libddsc"),
              dds.initStatus().toString().c_str());
  return bad.initStatus().code() == rtfgo::StatusCode::kInvalidArgument ? 0 : 5;
}

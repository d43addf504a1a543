// The README's client example, verbatim below the first blank line (built as
// rtfgo-client-example; tests/client_install_test.cc checks the README copy).
//   build/rtfgo-server --http-port 8080 &  then  build/rtfgo-client-example http://127.0.0.1:8080

#include <rtfgo/buffered_sender.h>
#include <rtfgo/client.h>

#include <cmath>
#include <cstdio>

int main(int argc, char** argv) {
  rtfgo::Client client(argc > 1 ? argv[1] : "http://127.0.0.1:8080");  // or "dds://0"
  if (rtfgo::Status s = client.createSession("car-1"); !s.ok()) {
    std::fprintf(stderr, "%s\n", s.toString().c_str());  // the server's message, e.g. HTTP 409
    return 1;
  }
  auto sub = client.subscribe("car-1", rtfgo::EstimateKind::kCurrent, [](const std::string&, const rtfgo::Estimate& e) {
    std::printf("t %.2f s  status %s\n", rtfgo::nsToSeconds(e.t_ns), rtfgo::toString(e.status));
  });
  {
    rtfgo::BufferedSender sender(client, "car-1");  // batches at most 0.1 s old
    for (int i = 0; i <= 3000; ++i) {               // 30 s driving east at 5 m/s: IMU 100 Hz, GNSS 1 Hz
      rtfgo::ImuSample imu;                         // body = forward-right-down, level
      imu.t_ns = rtfgo::secondsToNs(1.4e9) + i * 10'000'000LL;
      imu.f_b = {0.0, 0.0, -9.79 + 0.05 * std::sin(0.7 * i)};  // gravity + a little vibration
      sender.addImu(imu);
      if (i % 100 == 0) {
        rtfgo::GnssFix fix;
        fix.t_ns = imu.t_ns;
        fix.lat_deg = 22.3;
        fix.lon_deg = 114.2 + 5.0 * 0.01 * i / 102'900.0;  // ~102.9 km per degree of longitude here
        fix.cov_enu_m2 = Eigen::Vector3d(0.01, 0.01, 0.04).asDiagonal();  // E, N, U variances, m^2 (required)
        sender.addGnss(fix);
      }
    }
    rtfgo::Result<rtfgo::IngestReply> end = sender.finish();  // end of stream: the smoother flushes
    if (!end.ok()) std::fprintf(stderr, "%s\n", end.status().toString().c_str());
  }
  if (sub.ok()) client.unsubscribe(sub.value());
  rtfgo::Result<std::vector<rtfgo::Estimate>> smoothed = client.trajectory("car-1", rtfgo::TrajectoryKind::kSmoothed);
  std::printf("%zu smoothed states\n", smoothed.ok() ? smoothed->size() : 0);
  return client.deleteSession("car-1").ok() ? 0 : 1;
}

// Estimate writers: .pos re-read by readRtklibPos (times, Q mapping,
// signed-sqrt covariance, velocity, skipped kNoSolution), the CSV columns and
// the ZYX Euler convention.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "io/csv_util.h"
#include "io/estimate_writers.h"
#include "rtfgo/io/rtklib_pos.h"
#include "tests/support/test_files.h"

namespace rtfgo::io {
namespace {

// Per-process temporary files, removed when the binary exits.
std::string tempPath(const std::string& name) { return test::tempPath("wr", name); }

Estimate makeEstimate(TimeNs t_ns, EstimateStatus status) {
  Estimate e;
  e.t_ns = t_ns;
  e.status = status;
  e.kind = EstimateKind::kSmoothed;
  e.state_id = 42;
  e.lat_deg = 22.301232512;
  e.lon_deg = 114.179033047;
  e.h_m = 7.3812;
  e.p_w_b = Eigen::Vector3d(1.25, -2.5, 0.125);
  e.v_w = Eigen::Vector3d(3.5, -1.25, 0.05);  // E, N, U
  e.cov_p_m2 << 0.09, -0.01, 0.004, -0.01, 0.16, -0.009, 0.004, -0.009, 0.25;
  e.cov_v_m2ps2 = Eigen::Vector3d(0.0025, 0.0036, 0.0049).asDiagonal();
  e.cov_theta_rad2 = Eigen::Vector3d(1e-4, 4e-4, 9e-4).asDiagonal();
  e.q_w_b = Eigen::AngleAxisd(30.0 * M_PI / 180.0, Eigen::Vector3d::UnitZ()) *
            Eigen::AngleAxisd(10.0 * M_PI / 180.0, Eigen::Vector3d::UnitY()) *
            Eigen::AngleAxisd(5.0 * M_PI / 180.0, Eigen::Vector3d::UnitX());
  e.b_a = Eigen::Vector3d(0.01, -0.02, 0.03);
  e.b_g = Eigen::Vector3d(1e-4, -2e-4, 3e-4);
  e.latency.measurement_t_ns = t_ns - 250000000;
  e.latency.since_last_fix_s = 0.25;
  e.latency.lag_s = 10.0;
  e.latency.tau = 2;
  e.gnss_quality = 1;
  return e;
}

TEST(EstimateWriters, EulerZyx) {
  const Eigen::Vector3d rpy = eulerZyxFromRotation(makeEstimate(0, EstimateStatus::kFused).q_w_b.toRotationMatrix());
  EXPECT_NEAR(rpy[0] * 180.0 / M_PI, 5.0, 1e-12);
  EXPECT_NEAR(rpy[1] * 180.0 / M_PI, 10.0, 1e-12);
  EXPECT_NEAR(rpy[2] * 180.0 / M_PI, 30.0, 1e-12);
  // Gimbal lock does not produce NaN.
  const Eigen::Matrix3d up = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  EXPECT_TRUE(eulerZyxFromRotation(up).allFinite());
}

TEST(EstimateWriters, PosRereadsWithQualityCovarianceAndVelocity) {
  const TimeNs t0 = 1305253993 * kNsPerS;
  std::vector<Estimate> est = {makeEstimate(t0, EstimateStatus::kFused),
                               makeEstimate(t0 + 10000000, EstimateStatus::kPropagating),
                               makeEstimate(t0 + 20000000, EstimateStatus::kNoSolution),
                               makeEstimate(t0 + 30000000, EstimateStatus::kInitializing)};
  est[1].gnss_quality = 4;    // propagated from a DGPS fix: stays DGPS, not "float"
  est[3].cov_p_m2.setZero();  // still re-readable (floored sd)
  est[3].cov_v_m2ps2.setZero();
  const std::string path = tempPath("a.pos");
  ASSERT_TRUE(writeRtklibPos(path, est, "run: unit test\nsecond line").ok());
  std::ifstream in(path);
  std::string first, second;
  std::getline(in, first);
  std::getline(in, second);
  EXPECT_EQ(first, "% run: unit test");
  EXPECT_EQ(second, "% second line");
  // A header line says what the sd columns hold and where the integrity is.
  std::string line, sd_note;
  while (std::getline(in, line) && line.rfind("%", 0) == 0) {
    if (line.rfind("% sd*:", 0) == 0) sd_note = line;
  }
  EXPECT_NE(sd_note.find("consider term"), std::string::npos) << sd_note;
  EXPECT_NE(sd_note.find("HPL = 6.0 x horizontal semi-major sd"), std::string::npos) << sd_note;
  EXPECT_NE(sd_note.find("VPL = 5.33 x sdu"), std::string::npos) << sd_note;
  std::ifstream again(path);
  std::string header;
  while (std::getline(again, line) && line.rfind('%', 0) == 0) header += line + "\n";
  EXPECT_NE(header.find("IMU-propagated rows keep the class of the last fused input with ratio 0"), std::string::npos)
      << header;

  ReadReport rep;
  auto r = readRtklibPos(path, &rep);
  ASSERT_TRUE(r.ok()) << r.status().toString();
  ASSERT_EQ(r->size(), 3u) << "kNoSolution must be skipped";
  EXPECT_EQ(rep.skipped, 0u);
  EXPECT_EQ(r.value()[0].t_ns, t0);
  EXPECT_EQ(r.value()[1].t_ns, t0 + 10000000);
  EXPECT_EQ(r.value()[2].t_ns, t0 + 30000000);
  EXPECT_EQ(r.value()[0].quality, 1);
  EXPECT_EQ(r.value()[1].quality, 4);
  EXPECT_EQ(r.value()[2].quality, 5);
  const GnssFix& f = r.value()[0];
  EXPECT_NEAR(f.lat_deg, est[0].lat_deg, 1e-9);
  EXPECT_NEAR(f.lon_deg, est[0].lon_deg, 1e-9);
  EXPECT_NEAR(f.h_m, est[0].h_m, 1e-4);
  // sd printed with 4 decimals: the covariance comes back to ~1e-4 relative.
  EXPECT_LT((f.cov_enu_m2 - est[0].cov_p_m2).cwiseAbs().maxCoeff(), 2e-4);
  EXPECT_LT(f.cov_enu_m2(0, 1), 0.0);  // signed cross term survives
  ASSERT_TRUE(f.has_velocity);
  EXPECT_LT((f.v_enu_mps - est[0].v_w).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_NEAR(f.cov_v_enu_m2ps2(1, 1), 0.0036, 1e-6);
  EXPECT_NEAR(r.value()[2].cov_enu_m2(0, 0), 1e-8, 1e-12);  // 0.1 mm floor
}

TEST(EstimateWriters, PosUsesMicrosecondsWhenNeeded) {
  const TimeNs t = 1440437440967001000LL;  // walk-0827 IMU time, not a whole ms
  const std::string path = tempPath("us.pos");
  ASSERT_TRUE(writeRtklibPos(path, {makeEstimate(t, EstimateStatus::kFused)}, "").ok());
  auto r = readRtklibPos(path);
  ASSERT_TRUE(r.ok()) << r.status().toString();
  EXPECT_EQ(r->front().t_ns, t);
}

TEST(EstimateWriters, CsvColumns) {
  const TimeNs t = 1436038458999000001LL;
  std::vector<Estimate> est = {makeEstimate(t, EstimateStatus::kFused), makeEstimate(t + 1, EstimateStatus::kNoSolution)};
  est[1].latency.lag_s = std::numeric_limits<double>::infinity();
  const std::string path = tempPath("e.csv");
  ASSERT_TRUE(writeEstimatesCsv(path, est).ok());
  std::ifstream in(path);
  std::string header, row0, row1;
  std::getline(in, header);
  std::getline(in, row0);
  std::getline(in, row1);
  const auto h = splitChar(header, ',');
  const auto c = splitChar(row0, ',');
  ASSERT_EQ(c.size(), h.size());
  ASSERT_EQ(splitChar(row1, ',').size(), h.size());  // kNoSolution rows are written too
  auto cell = [&](const char* name) {
    const int k = findColumn(h, name);
    EXPECT_GE(k, 0) << name;
    return k >= 0 ? std::string(c[k]) : std::string();
  };
  EXPECT_EQ(cell("t_gps_s"), "1436038458.999000001");  // exact ns
  EXPECT_EQ(cell("kind"), "smoothed");
  EXPECT_EQ(cell("status"), "fused");
  EXPECT_EQ(cell("state_id"), "42");
  EXPECT_EQ(cell("lat_deg"), "22.301232512");
  EXPECT_EQ(cell("v_e_mps"), "3.5000");
  EXPECT_EQ(cell("roll_deg"), "5.00000");
  EXPECT_EQ(cell("pitch_deg"), "10.00000");
  EXPECT_EQ(cell("yaw_deg"), "30.00000");
  EXPECT_EQ(cell("sd_p_u_m"), "0.5");
  EXPECT_EQ(cell("sd_theta_z_rad"), "0.03");
  EXPECT_EQ(cell("meas_t_gps_s"), "1436038458.749000001");
  EXPECT_EQ(cell("tau"), "2");
  EXPECT_EQ(cell("gnss_quality"), "1");
  EXPECT_NE(row1.find(",no_solution,"), std::string::npos);
  EXPECT_NE(row1.find(",inf,"), std::string::npos);
}

// RTKLIB's meaning of Q: the class of the fused input, for fused and propagated
// rows alike; an unknown class is not promoted above single point.
TEST(EstimateWriters, QualityIsTheInputClass) {
  Estimate e = makeEstimate(0, EstimateStatus::kFused);
  for (int q : {1, 2, 4, 5}) {
    e.gnss_quality = q;
    e.status = EstimateStatus::kFused;
    EXPECT_EQ(rtklibQualityOf(e), q);
    e.status = EstimateStatus::kPropagating;
    EXPECT_EQ(rtklibQualityOf(e), q);
  }
  e.gnss_quality = 0;
  EXPECT_EQ(rtklibQualityOf(e), 5);
  e.status = EstimateStatus::kNoSolution;
  EXPECT_EQ(rtklibQualityOf(e), 0);
}

// RTKLIB's own pos2kml reads the .pos and names the fix type in its GPX: a run fed
// single-point fixes must not come out as "fix" (RTK fixed).
TEST(EstimateWriters, Pos2kmlReportsTheInputClass) {
  if (std::system("command -v pos2kml >/dev/null 2>&1") != 0) GTEST_SKIP() << "pos2kml (Debian rtklib) not installed";
  const TimeNs t0 = 1305253993 * kNsPerS;
  std::vector<Estimate> est;
  const int classes[] = {5, 5, 4, 2, 1};
  for (int k = 0; k < 5; ++k) {
    est.push_back(makeEstimate(t0 + k * kNsPerS, k == 1 ? EstimateStatus::kPropagating : EstimateStatus::kFused));
    est.back().gnss_quality = classes[k];
  }
  const std::string pos = tempPath("p2k.pos");
  const std::string gpx = tempPath("p2k.gpx");
  ASSERT_TRUE(writeRtklibPos(pos, est, "").ok());
  ASSERT_EQ(std::system(("pos2kml -gpx -o " + gpx + " " + pos + " >/dev/null 2>&1").c_str()), 0);
  std::ifstream in(gpx);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::string> fixes;
  for (std::size_t at = text.find("<fix>"); at != std::string::npos; at = text.find("<fix>", at + 1)) {
    fixes.push_back(text.substr(at + 5, text.find("</fix>", at) - at - 5));
  }
  // pos2kml's GPX names: single -> "3d", dgps, float, fix.
  EXPECT_EQ(fixes, (std::vector<std::string>{"3d", "3d", "dgps", "float", "fix"})) << text;
}

TEST(EstimateWriters, UnwritablePath) {
  EXPECT_EQ(writeEstimatesCsv("/nonexistent-dir/x.csv", {}).code(), StatusCode::kIoError);
  EXPECT_EQ(writeRtklibPos("/nonexistent-dir/x.pos", {}, "").code(), StatusCode::kIoError);
}

}  // namespace
}  // namespace rtfgo::io

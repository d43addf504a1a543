// dataset.json (frames, lever arms, noise sets, segments, defaults) and
// truth.csv, on inline text and on the three shared data sets.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <string>

#include "io/dataset.h"
#include "io/truth_csv.h"
#include "tests/support/test_files.h"

namespace rtfgo::io {
namespace {

// Per-process temporary files, removed when the binary exits.
std::string writeTemp(const std::string& name, const std::string& text) {
  return test::writeTemp("ds", name, text);
}

bool hasWarning(const DatasetInfo& d, const std::string& part) {
  for (const auto& w : d.warnings) {
    if (w.find(part) != std::string::npos) return true;
  }
  return false;
}

TEST(DatasetJson, RfuVehicleFrameConvertedToFrd) {
  // UrbanNav style: vehicle = IMU = x right, y forward, z up.
  auto r = parseDatasetJson(R"({"name": "u", "R_vehicle_from_imu": [[1,0,0],[0,1,0],[0,0,1]]})", "/x/u");
  ASSERT_TRUE(r.ok()) << r.status().toString();
  const Eigen::Matrix3d& R = r->R_v_b;
  EXPECT_TRUE((R * Eigen::Vector3d::UnitY()).isApprox(Eigen::Vector3d::UnitX()));    // forward -> FRD x
  EXPECT_TRUE((R * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY()));    // right -> FRD y
  EXPECT_TRUE((R * Eigen::Vector3d::UnitZ()).isApprox(-Eigen::Vector3d::UnitZ()));   // up -> -down
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
}

TEST(DatasetJson, FrdRotationIsOrthonormalized) {
  // drive-0708's 6-decimal matrix.
  auto r = parseDatasetJson(R"({"R_vehicle_frd_from_imu": [[-0.98866,-0.092586,0.118231],
      [-0.093239,0.995644,0.0],[-0.117716,-0.011024,-0.992986]]})", "d");
  ASSERT_TRUE(r.ok()) << r.status().toString();
  const Eigen::Matrix3d& R = r->R_v_b;
  EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_NEAR(R(0, 0), -0.98866, 1e-5);
  EXPECT_NEAR(R(2, 2), -0.992986, 1e-5);
  // A reflection or a scaled matrix is refused, naming the key.
  auto refl = parseDatasetJson(R"({"R_vehicle_frd_from_imu": [[1,0,0],[0,1,0],[0,0,-1]]})", "d");
  EXPECT_EQ(refl.status().code(), StatusCode::kParseError);
  EXPECT_NE(refl.status().message().find("R_vehicle_frd_from_imu"), std::string::npos);
  EXPECT_FALSE(parseDatasetJson(R"({"R_vehicle_frd_from_imu": [[2,0,0],[0,2,0],[0,0,2]]})", "d").ok());
  EXPECT_FALSE(parseDatasetJson(R"({"R_vehicle_frd_from_imu": [[1,0],[0,1]]})", "d").ok());
}

TEST(DatasetJson, MissingKeysGiveDefaultsAndWarnings) {
  auto r = parseDatasetJson("{}", "/data/some-set/");
  ASSERT_TRUE(r.ok()) << r.status().toString();
  EXPECT_EQ(r->name, "some-set");
  EXPECT_EQ(r->R_v_b, Eigen::Matrix3d::Identity());
  EXPECT_EQ(r->l_b_ant_m, Eigen::Vector3d::Zero());
  ASSERT_EQ(r->imu_noise.count("imu_noise"), 1u);
  EXPECT_EQ(r->imu_noise.at("imu_noise").gyro_white_radps_sqrthz, ImuNoise{}.gyro_white_radps_sqrthz);
  ASSERT_FALSE(r->segments.empty());
  EXPECT_EQ(r->segments[0].name, "whole");
  EXPECT_TRUE(r->segments[0].contains(123 * kNsPerS));
  EXPECT_EQ(r->imu_samples, -1);
  EXPECT_FALSE(r->imu_synthetic);
  for (const char* w : {"R_v_b", "gnss_antenna", "truth_point", "imu_noise", "whole", "imu_real_or_synthetic", "name"}) {
    EXPECT_TRUE(hasWarning(r.value(), w)) << w;
  }
  EXPECT_EQ(parseDatasetJson("[1, 2]", "d").status().code(), StatusCode::kParseError);
  EXPECT_EQ(parseDatasetJson("{\"a\": ", "d").status().code(), StatusCode::kParseError);
  EXPECT_EQ(readDatasetJson(::testing::TempDir() + "/rtfgo_no_such_dir").status().code(), StatusCode::kIoError);
}

TEST(DatasetJson, NoiseSetsMergeAndSegments) {
  const char* text = R"({
    "imu_real_or_synthetic": "synthetic",
    "truth_attitude_convention": {"name": "novatel_rfu"},
    "lever_arms_imu_frame_m": {"gnss_antenna": [0.1, 0.2, 0.3]},
    "imu_noise": {
      "gyro_white_noise_density_radps_per_sqrtHz": 1e-3,
      "accel_white_noise_density_mps2_per_sqrtHz": 2e-3,
      "gyro_bias_random_walk_density_radps2_per_sqrtHz": 3e-5,
      "accel_bias_random_walk_density_mps3_per_sqrtHz": 4e-5,
      "turn_on_bias_sigma": {"gyro_radps": 0.01, "accel_mps2": 0.05},
      "inflated": {"gyro_white_noise_density_radps_per_sqrtHz": 1e-2},
      "measured": {"accel_mps2_per_sqrtHz_xyz": [0.03, 0.04, 0.12]},
      "bad_unit": {"gyro_white_noise_density_dps_per_sqrtHz": 5.0},
      "scale_factor_sigma": {"gyro": 0.001}
    },
    "imu_noise_published": {"gyro_white_noise_density_radps_per_sqrtHz": 0.5},
    "time_span": {"start": 100.0, "end": 200.0},
    "segments": {
      "loop": {"start": 110.25, "end": 150.5},
      "gaps": {"windows": [[120, 121], [130.000000001, 131], [5, 1]]}
    }
  })";
  auto r = parseDatasetJson(text, "d");
  ASSERT_TRUE(r.ok()) << r.status().toString();
  const auto& n = r->imu_noise;
  ASSERT_EQ(n.size(), 4u);  // imu_noise, inflated, measured, imu_noise_published (bad_unit has no valid key)
  EXPECT_EQ(n.at("imu_noise").accel_bias_rw_mps3_sqrthz, 4e-5);
  EXPECT_EQ(n.at("imu_noise").gyro_bias_prior_radps, 0.01);
  EXPECT_EQ(n.at("inflated").gyro_white_radps_sqrthz, 1e-2);
  EXPECT_EQ(n.at("inflated").accel_white_mps2_sqrthz, 2e-3);  // merged from the parent
  EXPECT_EQ(n.at("inflated").accel_bias_prior_mps2, 0.05);
  EXPECT_NEAR(n.at("measured").accel_white_mps2_sqrthz, std::sqrt((0.03 * 0.03 + 0.04 * 0.04 + 0.12 * 0.12) / 3), 1e-15);
  EXPECT_EQ(n.at("imu_noise_published").gyro_white_radps_sqrthz, 0.5);
  EXPECT_EQ(n.at("imu_noise_published").gyro_bias_rw_radps2_sqrthz, 3e-5);  // from imu_noise
  EXPECT_TRUE(hasWarning(r.value(), "unit not recognized"));
  EXPECT_TRUE(r->imu_synthetic);
  EXPECT_EQ(r->truth_attitude_convention, "novatel_rfu");
  EXPECT_EQ(r->l_b_truth_m, Eigen::Vector3d(0.1, 0.2, 0.3));  // defaults to the antenna

  ASSERT_EQ(r->segments.size(), 3u);
  EXPECT_EQ(r->segments[0].name, "whole");  // from time_span
  EXPECT_TRUE(r->segments[0].contains(100 * kNsPerS));
  EXPECT_TRUE(r->segments[0].contains(200 * kNsPerS));      // inclusive
  EXPECT_FALSE(r->segments[0].contains(200 * kNsPerS + 1));
  const Segment* loop = r->segment("loop");
  ASSERT_NE(loop, nullptr);
  EXPECT_EQ(loop->windows[0].first, 110250000000LL);
  EXPECT_EQ(loop->windows[0].second, 150500000000LL);
  const Segment* gaps = r->segment("gaps");
  ASSERT_NE(gaps, nullptr);
  ASSERT_EQ(gaps->windows.size(), 2u);                      // [5, 1] refused
  EXPECT_EQ(gaps->windows[1].first, 130 * kNsPerS + 1);     // decimal recovered exactly
  EXPECT_TRUE(gaps->contains(120500000000LL));
  EXPECT_FALSE(gaps->contains(125 * kNsPerS));
  EXPECT_EQ(r->segment("nope"), nullptr);

  EstimatorOptions o;
  ASSERT_TRUE(applyDatasetToOptions(r.value(), "inflated", &o).ok());
  EXPECT_EQ(o.imu.gyro_white_radps_sqrthz, 1e-2);
  EXPECT_EQ(o.l_b_ant_m, Eigen::Vector3d(0.1, 0.2, 0.3));
  EXPECT_EQ(applyDatasetToOptions(r.value(), "missing", &o).code(), StatusCode::kNotFound);
}

// A Gauss-Markov bias instability joins the set's random walk as
// sqrt(rw^2 + 2 sigma^2 / tau), whatever the key order; a broken entry warns.
TEST(DatasetJson, GaussMarkovBiasInstabilityFoldsIntoTheRandomWalk) {
  const char* text = R"({
    "imu_noise": {
      "gyro_bias_instability_gauss_markov": {"sigma_radps": 5e-5, "tau_s": 300.0},
      "gyro_white_noise_density_radps_per_sqrtHz": 1e-3,
      "accel_white_noise_density_mps2_per_sqrtHz": 2e-3,
      "gyro_bias_random_walk_density_radps2_per_sqrtHz": 3e-6,
      "accel_bias_random_walk_density_mps3_per_sqrtHz": 4e-5,
      "accel_bias_instability_gauss_markov": {"sigma_mps2": 4e-4},
      "turn_on_bias_sigma": {"gyro_radps": 0.01, "accel_mps2": 0.05}
    }
  })";
  auto r = parseDatasetJson(text, "gm");
  ASSERT_TRUE(r.ok()) << r.status().toString();
  const ImuNoise& n = r->imu_noise.at("imu_noise");
  EXPECT_NEAR(n.gyro_bias_rw_radps2_sqrthz, std::sqrt(3e-6 * 3e-6 + 2.0 * 5e-5 * 5e-5 / 300.0), 1e-15);
  EXPECT_EQ(n.accel_bias_rw_mps3_sqrthz, 4e-5);  // no tau_s: ignored, with a warning
  EXPECT_TRUE(hasWarning(r.value(), "accel_bias_instability_gauss_markov"));
}

TEST(DatasetJson, SharedDataSets) {
  const std::string root = test::sharedDataDir();
  auto drive = readDatasetJson(root + "/drive-0708");
  auto walk = readDatasetJson(root + "/walk-0827");
  auto urban = readDatasetJson(root + "/urbannav-hk-mu1");
  if (!drive.ok() && !walk.ok() && !urban.ok()) GTEST_SKIP() << "shared data not found at " << root;
  if (drive.ok()) {
    EXPECT_EQ(drive->name, "drive-0708");
    EXPECT_EQ(drive->imu_samples, 54858);
    EXPECT_FALSE(drive->imu_synthetic);
    EXPECT_NEAR(drive->R_v_b(0, 0), -0.98866, 1e-5);  // IMU x ~ backward
    EXPECT_EQ(drive->l_b_ant_m, Eigen::Vector3d(-0.0047, 0.0498, 0.0));
    EXPECT_EQ(drive->imu_noise.count("peer_filter_effective"), 1u);
    EXPECT_EQ(drive->imu_noise.count("measured_static_white_density"), 1u);
    EXPECT_NEAR(drive->imu_noise.at("peer_filter_effective").accel_white_mps2_sqrthz, 0.01372931, 1e-8);
    const Segment* coast = drive->segment("coast");
    ASSERT_NE(coast, nullptr);
    EXPECT_EQ(coast->windows.size(), 11u);
    EXPECT_TRUE(drive->segment("whole")->contains(1436038458499000000LL));  // first truth epoch
    EXPECT_TRUE(drive->warnings.empty()) << drive->warnings.front();
  }
  if (walk.ok()) {
    EXPECT_EQ(walk->imu_samples, 20455);
    const Eigen::Vector3d fwd = walk->R_v_b.transpose() * Eigen::Vector3d::UnitX();
    EXPECT_TRUE(fwd.isApprox(-Eigen::Vector3d::UnitY()));  // IMU y = backward
  }
  if (urban.ok()) {
    EXPECT_TRUE(urban->imu_synthetic);
    EXPECT_EQ(urban->truth_attitude_convention, "novatel_rfu");
    EXPECT_EQ(urban->imu_samples, 78601);
    EXPECT_EQ(urban->l_b_truth_m, Eigen::Vector3d(0.0, 0.0, 0.14));
    for (const char* set : {"imu_noise", "imu_noise_published", "random_walk_equivalent_for_filters"}) {
      EXPECT_EQ(urban->imu_noise.count(set), 1u) << set;
    }
    EXPECT_NEAR(urban->imu_noise.at("imu_noise_published").gyro_white_radps_sqrthz, 0.010270904839480961, 1e-15);
    EXPECT_EQ(urban->imu_noise.at("imu_noise_published").accel_bias_prior_mps2, 0.05);  // merged turn-on bias
    EXPECT_NEAR(urban->imu_noise.at("random_walk_equivalent_for_filters").accel_bias_rw_mps3_sqrthz,
                3.411629347629645e-05, 1e-18);
    // The generating model's Gauss-Markov bias folded into its random walk gives
    // the equivalent the dataset itself states for filters.
    EXPECT_NEAR(urban->imu_noise.at("imu_noise").gyro_bias_rw_radps2_sqrthz, 9.95628857596654e-06, 1e-15);
    EXPECT_NEAR(urban->imu_noise.at("imu_noise").accel_bias_rw_mps3_sqrthz, 3.411629347629645e-05, 1e-15);
    const Eigen::Vector3d fwd_imu = urban->R_v_b.transpose() * Eigen::Vector3d::UnitX();
    EXPECT_TRUE(fwd_imu.isApprox(Eigen::Vector3d::UnitY()));  // IMU y = forward
    for (const char* s : {"whole", "paper", "loop1", "loop2"}) EXPECT_NE(urban->segment(s), nullptr) << s;
  }
}

TEST(TruthCsv, EmptyCellsAndPartialParts) {
  const std::string text =
      "t_gps_s,lat_deg,lon_deg,h_m,roll_deg,pitch_deg,yaw_deg,vn_mps,ve_mps,vu_mps\n"  // 1
      "100.0,22.3,114.2,3.47,-1.7,0.4,-132.5,0.1,0.2,0.3\n"                            // 2 full
      "101.0,22.3,114.2,3.47,,,,0.1,0.2,0.3\n"                                         // 3 no attitude
      "102.0,22.3,114.2,3.47,1.0,,,,,\n"                                               // 4 partial attitude
      "103.0,,114.2,3.47,,,,,,\n"                                                      // 5 no lat: skipped
      "101.5,22.3,114.2,3.47,,,,,,\n"                                                  // 6 backwards
      "104.0,22.3,114.2,3.47,,,,x,0.2,0.3\n";                                          // 7 bad velocity
  ReadReport rep;
  auto r = readTruthCsv(writeTemp("truth.csv", text), &rep);
  ASSERT_TRUE(r.ok()) << r.status().toString();
  ASSERT_EQ(r->size(), 4u);
  const TruthSample& a = r.value()[0];
  EXPECT_TRUE(a.has_attitude);
  EXPECT_EQ(a.yaw_deg, -132.5);
  EXPECT_TRUE(a.has_velocity);
  EXPECT_EQ(a.v_enu_mps, Eigen::Vector3d(0.2, 0.1, 0.3));  // E, N, U from vn, ve, vu
  EXPECT_FALSE(r.value()[1].has_attitude);
  EXPECT_TRUE(r.value()[1].has_velocity);
  EXPECT_FALSE(r.value()[2].has_attitude);
  EXPECT_FALSE(r.value()[2].has_velocity);
  EXPECT_FALSE(r.value()[3].has_velocity);
  EXPECT_EQ(rep.lines, 6u);
  EXPECT_EQ(rep.skipped, 2u);
  EXPECT_EQ(rep.warnings.size(), 4u);  // 2 skips + partial attitude + bad velocity
  // Only the four position columns are required.
  auto minimal = readTruthCsv(writeTemp("min.csv", "h_m,lon_deg,lat_deg,t_gps_s\n3,114,22,5\n"));
  ASSERT_TRUE(minimal.ok()) << minimal.status().toString();
  EXPECT_EQ(minimal->front().lat_deg, 22.0);
  EXPECT_FALSE(minimal->front().has_attitude);
  EXPECT_EQ(readTruthCsv(writeTemp("nolat.csv", "t_gps_s,lon_deg,h_m\n1,2,3\n")).status().code(), StatusCode::kParseError);
}

TEST(TruthCsv, SharedDataSets) {
  struct Case {
    const char* dir;
    std::size_t rows;
    bool attitude;
  };
  int checked = 0;
  for (const Case& c : {Case{"drive-0708", 2189, false}, Case{"walk-0827", 349, false}, Case{"urbannav-hk-mu1", 787, true}}) {
    const std::string path = test::sharedDataDir() + "/" + c.dir + "/truth.csv";
    if (!std::ifstream(path).good()) continue;
    ReadReport rep;
    auto r = readTruthCsv(path, &rep);
    ASSERT_TRUE(r.ok()) << c.dir << ": " << r.status().toString();
    EXPECT_EQ(r->size(), c.rows) << c.dir;  // dataset.json truth.rows
    EXPECT_EQ(rep.skipped, 0u) << c.dir;
    EXPECT_TRUE(rep.warnings.empty()) << c.dir;
    for (const TruthSample& s : r.value()) {
      EXPECT_EQ(s.has_attitude, c.attitude);
      EXPECT_TRUE(s.has_velocity);
    }
    ++checked;
  }
  if (checked == 0) GTEST_SKIP() << "shared data not found";
}

}  // namespace
}  // namespace rtfgo::io

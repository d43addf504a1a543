// imu.csv reader: exact decimal times, header mapping, the skip policy,
// errors, and the three shared data sets (sample counts from dataset.json).
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "io/csv_util.h"
#include "io/dataset.h"
#include "rtfgo/io/imu_csv.h"
#include "tests/support/test_files.h"

namespace rtfgo::io {
namespace {

// Per-process temporary files, removed when the binary exits.
std::string writeTemp(const std::string& name, const std::string& text) {
  return test::writeTemp("imu", name, text);
}

bool hasWarningFor(const ReadReport& r, std::size_t line) {
  const std::string prefix = "line " + std::to_string(line) + ":";
  for (const auto& w : r.warnings) {
    if (w.rfind(prefix, 0) == 0) return true;
  }
  return false;
}

const char* kHeader = "t_gps_s,ax_mps2,ay_mps2,az_mps2,gx_radps,gy_radps,gz_radps\n";

TEST(ParseSecondsToNs, ExactDecimalAndRounding) {
  TimeNs t = 0;
  ASSERT_TRUE(parseSecondsToNs("1436038461.729000", &t));
  EXPECT_EQ(t, 1436038461729000000LL);  // llround(1436038461.729 * 1e9) is off by 192 ns
  ASSERT_TRUE(parseSecondsToNs("0.0000000015", &t));
  EXPECT_EQ(t, 2);  // 10th digit rounds half up
  ASSERT_TRUE(parseSecondsToNs("0.0000000014999", &t));
  EXPECT_EQ(t, 1);
  ASSERT_TRUE(parseSecondsToNs("-1.5", &t));
  EXPECT_EQ(t, -1500000000LL);
  ASSERT_TRUE(parseSecondsToNs("1.5e3", &t));  // exponent: through double
  EXPECT_EQ(t, 1500 * kNsPerS);
  ASSERT_TRUE(parseSecondsToNs(".25", &t));
  EXPECT_EQ(t, 250000000LL);
  EXPECT_FALSE(parseSecondsToNs("", &t));
  EXPECT_FALSE(parseSecondsToNs("-", &t));
  EXPECT_FALSE(parseSecondsToNs("1.2.3", &t));
  EXPECT_FALSE(parseSecondsToNs("12345678901", &t));  // beyond kMaxAbsSeconds
  EXPECT_FALSE(parseSecondsToNs("1e300", &t));
  EXPECT_FALSE(parseSecondsToNs("nan", &t));
  EXPECT_FALSE(parseSecondsToNs("inf", &t));
}

TEST(ImuCsv, ReadsValuesAndExactTimes) {
  const std::string path = writeTemp("ok.csv", std::string(kHeader) +
                                                   "1436038461.729000,1.137571,0.304006,9.659550,-0.00626573,0.01651081,0.00293215\n"
                                                   "1436038461.739003,1.117958,0.313813,9.894910,0.01743584,-0.06658431,0.00333358\n");
  ReadReport rep;
  auto r = readImuCsv(path, &rep);
  ASSERT_TRUE(r.ok()) << r.status().toString();
  ASSERT_EQ(r->size(), 2u);
  EXPECT_EQ(r.value()[0].t_ns, 1436038461729000000LL);
  EXPECT_EQ(r.value()[1].t_ns, 1436038461739003000LL);
  EXPECT_DOUBLE_EQ(r.value()[0].f_b.z(), 9.659550);
  EXPECT_DOUBLE_EQ(r.value()[1].w_b.y(), -0.06658431);
  EXPECT_EQ(rep.lines, 2u);
  EXPECT_EQ(rep.accepted, 2u);
  EXPECT_EQ(rep.skipped, 0u);
  EXPECT_TRUE(rep.warnings.empty());
}

TEST(ImuCsv, HeaderColumnsByNameCrlfBomAndComments) {
  const std::string path = writeTemp("perm.csv",
                                     "\xEF\xBB\xBFgz_radps,gy_radps,gx_radps,extra,az_mps2,ay_mps2,ax_mps2,t_gps_s\r\n"
                                     "# a comment line\r\n"
                                     "\r\n"
                                     "0.3,0.2,0.1,junk,9.8,0.5,0.4,100.5\r\n");
  auto r = readImuCsv(path);
  ASSERT_TRUE(r.ok()) << r.status().toString();
  ASSERT_EQ(r->size(), 1u);
  const ImuSample& s = r.value()[0];
  EXPECT_EQ(s.t_ns, 100500000000LL);
  EXPECT_EQ(s.f_b, Eigen::Vector3d(0.4, 0.5, 9.8));
  EXPECT_EQ(s.w_b, Eigen::Vector3d(0.1, 0.2, 0.3));
}

TEST(ImuCsv, SkipsBadRowsWithLineNumbers) {
  const std::string text = std::string(kHeader) +  // line 1
                           "10.00,0,0,9.8,0,0,0\n"   // 2 ok
                           "10.01,0,0,nan,0,0,0\n"   // 3 non-finite
                           "10.02,0,0,9.8,0,0\n"     // 4 too few cells
                           "10.03,0,0,9.8,0,0,0,1\n" // 5 too many cells
                           "10.04,0,0,abc,0,0,0\n"   // 6 malformed
                           "10.00,0,0,9.8,0,0,0\n"   // 7 backwards
                           "10.05,0,0,9.8,0,0,0\n"   // 8 ok
                           "10.05,0,0,9.8,0,0,0\n"   // 9 duplicate
                           "10.06,0,0,1e5,0,0,0\n"   // 10 implausible force
                           "10.07,0,0,9.8,0,0,2e3\n" // 11 implausible rate
                           "-1.0,0,0,9.8,0,0,0\n"    // 12 negative time
                           "10.08,0,0,inf,0,0,0\n"   // 13 inf
                           "10.09,0,0,1e999,0,0,0\n" // 14 overflow
                           "10.10,0,0,9.8,0,0,0\n";  // 15 ok
  ReadReport rep;
  auto r = readImuCsv(writeTemp("bad.csv", text), &rep);
  ASSERT_TRUE(r.ok()) << r.status().toString();
  ASSERT_EQ(r->size(), 3u);
  EXPECT_EQ(r.value()[0].t_ns, 10 * kNsPerS);
  EXPECT_EQ(r.value()[1].t_ns, 10050000000LL);
  EXPECT_EQ(r.value()[2].t_ns, 10100000000LL);
  EXPECT_EQ(rep.lines, 14u);
  EXPECT_EQ(rep.accepted, 3u);
  EXPECT_EQ(rep.skipped, 11u);
  EXPECT_EQ(rep.warnings.size(), 11u);
  for (std::size_t line : {3u, 4u, 5u, 6u, 7u, 9u, 10u, 11u, 12u, 13u, 14u}) {
    EXPECT_TRUE(hasWarningFor(rep, line)) << "no warning for line " << line;
  }
  EXPECT_FALSE(hasWarningFor(rep, 2));
  EXPECT_FALSE(hasWarningFor(rep, 8));
}

TEST(ImuCsv, WarningsAreCapped) {
  std::string text = std::string(kHeader) + "1.0,0,0,9.8,0,0,0\n";
  for (int i = 0; i < 150; ++i) text += "x,0,0,9.8,0,0,0\n";
  ReadReport rep;
  auto r = readImuCsv(writeTemp("cap.csv", text), &rep);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(rep.skipped, 150u);
  EXPECT_EQ(rep.warnings.size(), ReadReport::kMaxWarnings);
  EXPECT_EQ(rep.warnings_suppressed, 50u);
}

TEST(ImuCsv, FileLevelErrors) {
  EXPECT_EQ(readImuCsv(::testing::TempDir() + "/rtfgo_imu_does_not_exist.csv").status().code(), StatusCode::kIoError);
  EXPECT_EQ(readImuCsv(writeTemp("empty.csv", "")).status().code(), StatusCode::kParseError);
  EXPECT_EQ(readImuCsv(writeTemp("blank.csv", "\n\n  \n")).status().code(), StatusCode::kParseError);
  // No header: the first line is data.
  auto no_header = readImuCsv(writeTemp("nohdr.csv", "1.0,0,0,9.8,0,0,0\n2.0,0,0,9.8,0,0,0\n"));
  EXPECT_EQ(no_header.status().code(), StatusCode::kParseError);
  // Header lacking a column: the message names it.
  auto missing = readImuCsv(writeTemp("miss.csv", "t_gps_s,ax_mps2,ay_mps2,az_mps2,gx_radps,gy_radps\n"));
  EXPECT_EQ(missing.status().code(), StatusCode::kParseError);
  EXPECT_NE(missing.status().message().find("gz_radps"), std::string::npos);
  // Header only / nothing valid.
  EXPECT_EQ(readImuCsv(writeTemp("hdronly.csv", kHeader)).status().code(), StatusCode::kParseError);
  EXPECT_EQ(readImuCsv(writeTemp("allbad.csv", std::string(kHeader) + "a,b,c,d,e,f,g\n")).status().code(),
            StatusCode::kParseError);
}

// The shared data sets: every sample accepted, count and span as in dataset.json.
TEST(ImuCsv, SharedDataSets) {
  int checked = 0;
  for (const char* name : {"drive-0708", "walk-0827", "urbannav-hk-mu1"}) {
    const std::string dir = test::sharedDataDir() + "/" + name;
    auto info = readDatasetJson(dir);
    if (!info.ok()) continue;
    ReadReport rep;
    auto r = readImuCsv(dir + "/imu.csv", &rep);
    ASSERT_TRUE(r.ok()) << name << ": " << r.status().toString();
    EXPECT_EQ(static_cast<std::int64_t>(r->size()), info->imu_samples) << name;
    EXPECT_EQ(rep.skipped, 0u) << name;
    EXPECT_EQ(rep.lines, r->size()) << name;
    ++checked;
  }
  if (checked == 0) GTEST_SKIP() << "shared data not found at " << test::sharedDataDir();
}

TEST(ImuCsv, DriveSpanMatchesDatasetJson) {
  const std::string dir = test::sharedDataDir() + "/drive-0708";
  auto r = readImuCsv(dir + "/imu.csv");
  if (!r.ok()) GTEST_SKIP() << "drive-0708 not found";
  // dataset.json imu.t_first / t_last (decimal text of imu.csv, exact).
  EXPECT_EQ(r->front().t_ns, 1436038461729000000LL);
  EXPECT_EQ(r->back().t_ns, 1436039010460000000LL);
}

}  // namespace
}  // namespace rtfgo::io

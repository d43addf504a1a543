// Robustness of every reader/parser: random bytes, truncated and mutated
// lines, huge and odd numbers. Nothing may crash or throw; whatever is
// returned must satisfy the readers' documented invariants. Fixed seeds.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "io/csv_util.h"
#include "io/dataset.h"
#include "io/truth_csv.h"
#include "rtfgo/io/config_json.h"
#include "rtfgo/io/gnss_file.h"
#include "rtfgo/io/imu_csv.h"
#include "rtfgo/io/nmea.h"
#include "rtfgo/io/rtklib_pos.h"
#include "tests/support/test_files.h"

namespace rtfgo::io {
namespace {

constexpr int kCasesPerFormat = 600;
constexpr int kMinAccepted = kCasesPerFormat / 10;  // enough cases reach the value checks

const char* kImu =
    "t_gps_s,ax_mps2,ay_mps2,az_mps2,gx_radps,gy_radps,gz_radps\n"
    "1436038461.729000,1.137571,0.304006,9.659550,-0.00626573,0.01651081,0.00293215\n"
    "1436038461.739003,1.117958,0.313813,9.894910,0.01743584,-0.06658431,0.00333358\n"
    "1436038461.749001,1.100000,0.300000,9.800000,0.01000000,-0.05000000,0.00300000\n";

const char* kPos =
    "%  GPST                  latitude(deg) longitude(deg)  height(m)   Q  ns   sdn(m)   sde(m)   sdu(m)  sdne(m)  "
    "sdeu(m)  sdun(m) age(s)  ratio    vn(m/s)    ve(m/s)    vu(m/s)      sdvn     sdve     sdvu    sdvne    sdveu    sdvun\n"
    "2025/07/08 19:34:18.999   40.096626800 -105.147448300  1601.4760   1  21   0.0099   0.0099   0.0100   0.0000   "
    "0.0000   0.0000   0.00    0.0   -0.00500    0.00300   -0.00100   0.06152  0.06152  0.06152  0.00000  0.00000  0.00000\n"
    "2025/08/28 17:30:39.750   40.096718988 -105.147075894  1583.9272   5   4   5.7166   3.8606  12.1798  -3.3770  "
    "-3.8494  -2.8829   0.00    0.0\n"
    "2374 243300.000   40.0966268 -105.1474483 1601.47 2 21 0.0099 0.0099 0.0100 0 0 0 0.00 0.0\n";

const char* kNmea =
    "$GNRMC,023313.00,A,2218.07395,N,11410.74198,E,10.0,90.0,170521,,,A*4F\r\n"
    "$GNGGA,023313.00,2218.07395,N,11410.74198,E,1,12,0.80,5.5,M,-2.5,M,,*54\r\n"
    "$GNGST,023313.00,10.0,,,,1.5,2.5,3.5*53\r\n"
    "$PUBX,00,023313.00,2218.07400,N,11410.74200,E,7.380,G3,4.0,6.5,36.0,90.0,-0.50,,0.80,1.20,0.90,14,0,0*76\r\n"
    "$GNGGA,023314.00,2218.07395,N,11410.74198,E,4,12,0.80,5.5,M,-2.5,M,,*56\r\n"
    "$GPZDA,023314.00,17,05,2021,00,00*63\r\n";

const char* kTruth =
    "t_gps_s,lat_deg,lon_deg,h_m,roll_deg,pitch_deg,yaw_deg,vn_mps,ve_mps,vu_mps\n"
    "1305253993.000000,22.3011998583,114.1790571083,3.4720,-1.73981,0.44095,-132.53473,-0.0012,-0.0017,-0.0100\n"
    "1305253994.000000,22.3011998583,114.1790571083,3.4710,,,,0.0002,-0.0003,-0.0110\n";

const char* kDataset = R"({"name": "x", "imu_real_or_synthetic": "real",
  "R_vehicle_frd_from_imu": [[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]],
  "lever_arms_imu_frame_m": {"gnss_antenna": [-0.05, 0.0, 0.0], "truth_point": [-0.05, 0.0, 0.0]},
  "imu_noise": {"gyro_white_noise_density_radps_per_sqrtHz": 6.6e-05,
    "accel_white_noise_density_mps2_per_sqrtHz": 0.00068,
    "gyro_bias_random_walk_density_radps2_per_sqrtHz": 6.6e-07,
    "accel_bias_random_walk_density_mps3_per_sqrtHz": 6.8e-05,
    "turn_on_bias_sigma": {"gyro_radps": 0.0035, "accel_mps2": 0.2},
    "peer_filter_effective": {"gyro_white_noise_density_radps_per_sqrtHz": 0.0026}},
  "imu": {"samples": 20455}, "time_span": {"start": 1440437439.749, "end": 1440437527.749},
  "segments": {"whole": {"start": 1440437439.749, "end": 1440437527.749},
               "coast": {"windows": [[1440437450.0, 1440437460.5]]}}})";

const std::vector<std::string> kOddNumbers = {
    "1e308", "-1e308", "1e309", "-1e400", "1e-400", "nan", "-nan", "inf", "-inf", "Infinity", "0x1p3",
    "18446744073709551616", "99999999999999999999999999999999", "-", "+", ".", "", "1.2.3", "1e", "--1",
    "9223372036854775807", "-9223372036854775808", "0.00000000000000000000001", std::string(400, '9'),
    "1436038461.7290000000000000000001", "\xff\xfe", "1,5", "null", "true", "[]", "{}", "\"x\""};

class Fuzzer {
 public:
  explicit Fuzzer(unsigned seed) : rng_(seed) {}

  int uniform(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng_); }

  std::string randomBytes() {
    std::string s(static_cast<std::size_t>(uniform(0, 600)), '\0');
    for (char& c : s) c = static_cast<char>(uniform(0, 255));
    return s;
  }

  // One of: truncation, byte edits, number replacement, line shuffling, random bytes.
  std::string mutate(const std::string& base) {
    std::string s = base;
    switch (uniform(0, 5)) {
      case 0:
        s.resize(static_cast<std::size_t>(uniform(0, static_cast<int>(s.size()))));
        break;
      case 1:
        for (int k = uniform(1, 8); k > 0 && !s.empty(); --k) {
          const std::size_t pos = static_cast<std::size_t>(uniform(0, static_cast<int>(s.size()) - 1));
          switch (uniform(0, 2)) {
            case 0: s[pos] = static_cast<char>(uniform(0, 255)); break;
            case 1: s.erase(pos, 1); break;
            default: s.insert(pos, 1, "0123456789.,-e*$%\n\r \t"[uniform(0, 21)]); break;
          }
        }
        break;
      case 2:
        for (int k = uniform(1, 4); k > 0; --k) s = replaceNumber(s);
        break;
      case 3: {
        std::vector<std::string> lines;
        std::size_t start = 0;
        for (std::size_t nl; (nl = s.find('\n', start)) != std::string::npos; start = nl + 1) {
          lines.push_back(s.substr(start, nl - start + 1));
        }
        lines.push_back(s.substr(start));
        if (lines.size() > 1) {
          const int a = uniform(0, static_cast<int>(lines.size()) - 1);
          const int b = uniform(0, static_cast<int>(lines.size()) - 1);
          std::swap(lines[static_cast<std::size_t>(a)], lines[static_cast<std::size_t>(b)]);
          lines.push_back(lines[static_cast<std::size_t>(a)]);  // and duplicate one
        }
        s.clear();
        for (const auto& l : lines) s += l;
        break;
      }
      case 4: {
        const std::size_t pos = static_cast<std::size_t>(uniform(0, static_cast<int>(s.size())));
        s.insert(pos, std::string(static_cast<std::size_t>(uniform(1, 20000)), "9,. "[uniform(0, 3)]));  // long run
        break;
      }
      default:
        s = randomBytes();
        break;
    }
    return s;
  }

 private:
  // Replaces one maximal run of number-like characters with an odd number.
  std::string replaceNumber(const std::string& s) {
    if (s.empty()) return s;
    auto numeric = [](char c) { return (c >= '0' && c <= '9') || c == '.' || c == '-' || c == 'e'; };
    std::size_t pos = static_cast<std::size_t>(uniform(0, static_cast<int>(s.size()) - 1));
    while (pos < s.size() && !numeric(s[pos])) ++pos;
    if (pos == s.size()) return s;
    std::size_t end = pos;
    while (end < s.size() && numeric(s[end])) ++end;
    return s.substr(0, pos) + kOddNumbers[static_cast<std::size_t>(uniform(0, static_cast<int>(kOddNumbers.size()) - 1))] +
           s.substr(end);
  }

  std::mt19937 rng_;
};

// Per-process temporary files, removed when the binary exits.
std::string writeCase(const std::string& name, const std::string& text) {
  return test::writeTemp("fuzz", name, text);
}

void checkReport(const ReadReport& rep, bool rows_add_up) {
  EXPECT_LE(rep.warnings.size(), ReadReport::kMaxWarnings);
  if (rows_add_up) {
    EXPECT_EQ(rep.accepted + rep.skipped, rep.lines);
  }
}

bool positiveDefinite(const Eigen::Matrix3d& c) {
  return c.allFinite() && c.isApprox(c.transpose()) && Eigen::LLT<Eigen::Matrix3d>(c).info() == Eigen::Success;
}

void checkFixes(const std::vector<GnssFix>& fixes) {
  for (std::size_t i = 0; i < fixes.size(); ++i) {
    const GnssFix& f = fixes[i];
    ASSERT_TRUE(std::isfinite(f.lat_deg) && std::isfinite(f.lon_deg) && std::isfinite(f.h_m));
    ASSERT_LE(std::fabs(f.lat_deg), 90.0);
    ASSERT_LE(std::fabs(f.lon_deg), 180.0);
    ASSERT_TRUE(f.quality >= 1 && f.quality <= 6);
    ASSERT_TRUE(positiveDefinite(f.cov_enu_m2)) << f.cov_enu_m2;
    if (f.has_velocity) {
      ASSERT_TRUE(f.v_enu_mps.allFinite());
      ASSERT_TRUE(positiveDefinite(f.cov_v_enu_m2ps2));
    }
    if (i > 0) {
      ASSERT_GT(f.t_ns, fixes[i - 1].t_ns);
    }
  }
}

TEST(IoFuzz, ImuCsv) {
  Fuzzer fz(1);
  int ok = 0;
  for (int i = 0; i < kCasesPerFormat; ++i) {
    ReadReport rep;
    auto r = readImuCsv(writeCase("imu.csv", fz.mutate(kImu)), &rep);
    checkReport(rep, true);
    if (!r.ok()) continue;
    ++ok;
    for (std::size_t k = 0; k < r->size(); ++k) {
      const ImuSample& s = r.value()[k];
      ASSERT_TRUE(s.f_b.allFinite() && s.w_b.allFinite());
      ASSERT_GE(s.t_ns, 0);
      if (k > 0) {
        ASSERT_GT(s.t_ns, r.value()[k - 1].t_ns);
      }
    }
  }
  EXPECT_GT(ok, kMinAccepted);  // the mutations are not all fatal
}

TEST(IoFuzz, RtklibPos) {
  Fuzzer fz(2);
  int ok = 0;
  for (int i = 0; i < kCasesPerFormat; ++i) {
    ReadReport rep;
    auto r = readRtklibPos(writeCase("g.pos", fz.mutate(kPos)), &rep);
    checkReport(rep, true);
    if (r.ok()) checkFixes(r.value());
    ok += r.ok() ? 1 : 0;
  }
  EXPECT_GT(ok, kMinAccepted);
}

TEST(IoFuzz, Nmea) {
  Fuzzer fz(3);
  int ok = 0;
  for (int i = 0; i < kCasesPerFormat; ++i) {
    ReadReport rep;
    const std::string path = writeCase("g.nmea", fz.mutate(kNmea));
    auto r = readNmea(path, &rep);
    checkReport(rep, false);
    if (r.ok()) checkFixes(r.value());
    auto g = readGnss(path);  // sniffing never crashes either
    if (g.ok()) checkFixes(g.value());
    ok += r.ok() ? 1 : 0;
  }
  EXPECT_GT(ok, kMinAccepted);
}

TEST(IoFuzz, TruthCsv) {
  Fuzzer fz(4);
  int ok = 0;
  for (int i = 0; i < kCasesPerFormat; ++i) {
    ReadReport rep;
    auto r = readTruthCsv(writeCase("truth.csv", fz.mutate(kTruth)), &rep);
    checkReport(rep, true);
    if (!r.ok()) continue;
    ++ok;
    for (const TruthSample& s : r.value()) {
      ASSERT_TRUE(std::isfinite(s.lat_deg) && std::isfinite(s.lon_deg) && std::isfinite(s.h_m));
      ASSERT_TRUE(s.v_enu_mps.allFinite());
    }
  }
  EXPECT_GT(ok, kMinAccepted);
}

TEST(IoFuzz, DatasetJson) {
  Fuzzer fz(5);
  int ok = 0;
  for (int i = 0; i < kCasesPerFormat; ++i) {
    auto r = parseDatasetJson(fz.mutate(kDataset), "d");
    if (!r.ok()) continue;
    ++ok;
    const Eigen::Matrix3d& R = r->R_v_b;
    ASSERT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-9);
    ASSERT_FALSE(r->segments.empty());
    ASSERT_EQ(r->segments[0].name, "whole");
    for (const auto& [name, n] : r->imu_noise) {
      ASSERT_GT(n.gyro_white_radps_sqrthz, 0.0) << name;
      ASSERT_GT(n.accel_bias_rw_mps3_sqrthz, 0.0) << name;
    }
  }
  EXPECT_GT(ok, kMinAccepted);
}

TEST(IoFuzz, ConfigJson) {
  Fuzzer fz(6);
  const std::string base = estimatorOptionsToJson(EstimatorOptions{});
  int accepted = 0;
  for (int i = 0; i < kCasesPerFormat; ++i) {
    auto r = parseEstimatorOptions(fz.mutate(base));
    if (!r.ok()) continue;
    ++accepted;
    ASSERT_TRUE(r->validate().ok());  // nothing invalid gets through
  }
  EXPECT_GT(accepted, 5);  // strict by design: most mutations must fail, but not all
}

// Plain decimal text is converted to ns exactly (no double rounding).
TEST(IoFuzz, DecimalSecondsExact) {
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<long long> whole(0, 8999999999LL), frac(0, 999999999LL);
  for (int i = 0; i < 2000; ++i) {
    const long long w = whole(rng), f = frac(rng);
    char buf[64];
    std::snprintf(buf, sizeof(buf), "%lld.%09lld", w, f);
    TimeNs t = 0;
    ASSERT_TRUE(parseSecondsToNs(buf, &t)) << buf;
    ASSERT_EQ(t, w * kNsPerS + f) << buf;
    ASSERT_EQ(formatNsAsSeconds(t), buf);
  }
}

}  // namespace
}  // namespace rtfgo::io

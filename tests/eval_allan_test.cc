// Allan deviation (eval/allan.h) of simulated static logs with known noise:
// white noise of density N and a bias random walk of density K come back from
// the curve's -1/2 and +1/2 slopes.
#include "eval/allan.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace rtfgo::eval {
namespace {

std::vector<ImuSample> staticLog(double rate_hz, double duration_s, double white, double rw, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> z(0.0, 1.0);
  const double dt_s = 1.0 / rate_hz;
  const auto n = static_cast<std::size_t>(duration_s * rate_hz);
  std::vector<ImuSample> imu(n);
  Eigen::Vector3d b_g(1e-3, -2e-3, 5e-4), b_a(0.05, -0.02, 0.01);  // constant turn-on biases: invisible to ADEV
  for (std::size_t k = 0; k < n; ++k) {
    imu[k].t_ns = secondsToNs(100.0 + static_cast<double>(k) * dt_s);
    for (int a = 0; a < 3; ++a) {
      b_g[a] += rw * std::sqrt(dt_s) * z(rng);
      b_a[a] += 10.0 * rw * std::sqrt(dt_s) * z(rng);
      imu[k].w_b[a] = b_g[a] + white * std::sqrt(rate_hz) * z(rng);
      imu[k].f_b[a] = b_a[a] + 10.0 * white * std::sqrt(rate_hz) * z(rng) + (a == 2 ? 9.8 : 0.0);
    }
  }
  return imu;
}

TEST(Allan, WhiteNoiseAndRateRandomWalkComeBackFromTheSlopes) {
  const double white = 1e-3, rw = 1e-4;  // rad/s/sqrt(Hz), rad/s^2/sqrt(Hz) (accel: x10 in m/s^2)
  auto r = allanDeviation(staticLog(100.0, 2500.0, white, rw, 7));
  ASSERT_TRUE(r.ok()) << r.status().toString();
  EXPECT_NEAR(r->rate_hz, 100.0, 1e-6);
  ASSERT_GT(r->gyro.size(), 30u);
  EXPECT_NEAR(r->gyro.front().tau_s, 0.01, 1e-9);
  for (int a = 0; a < 3; ++a) {
    SCOPED_TRACE(a);
    EXPECT_NEAR(r->gyro_coeff[a].white / white, 1.0, 0.05);
    EXPECT_NEAR(r->accel_coeff[a].white / (10.0 * white), 1.0, 0.05);
    EXPECT_NEAR(r->gyro_coeff[a].random_walk / rw, 1.0, 0.35);
    EXPECT_NEAR(r->accel_coeff[a].random_walk / (10.0 * rw), 1.0, 0.35);
    // The floor sits where the two asymptotes cross, tau = sqrt(3) N / K ~ 17 s.
    EXPECT_GT(r->gyro_coeff[a].tau_floor_s, 17.3 / 3.0);
    EXPECT_LT(r->gyro_coeff[a].tau_floor_s, 17.3 * 3.0);
  }
}

TEST(Allan, PureWhiteNoiseHasNoRandomWalkAndFloorsAtTheLongestTau) {
  auto r = allanDeviation(staticLog(200.0, 300.0, 2e-4, 0.0, 3));
  ASSERT_TRUE(r.ok()) << r.status().toString();
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(r->gyro_coeff[a].white / 2e-4, 1.0, 0.05);
    EXPECT_GT(r->gyro_coeff[a].tau_floor_s, 0.3 * r->gyro.back().tau_s);
  }
}

TEST(Allan, ShortOrGappedLogsAreRefused) {
  EXPECT_EQ(allanDeviation(staticLog(100.0, 0.5, 1e-3, 0.0, 1)).status().code(), StatusCode::kInvalidArgument);
  std::vector<ImuSample> gap = staticLog(100.0, 10.0, 1e-3, 0.0, 1);
  for (std::size_t k = 500; k < gap.size(); ++k) gap[k].t_ns += secondsToNs(0.5);
  auto r = allanDeviation(gap);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("sample 500"), std::string::npos) << r.status().message();
}

}  // namespace
}  // namespace rtfgo::eval

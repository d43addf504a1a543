// The IMU noise the simulator tests use: a good MEMS IMU (gyro 1e-3 rad/s/sqrt(Hz),
// accel 5e-3 m/s^2/sqrt(Hz), bias random walk 1e-5 rad/s^2/sqrt(Hz) and
// 1e-4 m/s^3/sqrt(Hz), turn-on biases 3e-3 rad/s and 0.1 m/s^2), one place for all.
#pragma once

#include "rtfgo/options.h"

namespace rtfgo::test {

inline ImuNoise simMemsNoise() {
  ImuNoise n;
  n.gyro_white_radps_sqrthz = 1e-3;
  n.accel_white_mps2_sqrthz = 5e-3;
  n.gyro_bias_rw_radps2_sqrthz = 1e-5;
  n.accel_bias_rw_mps3_sqrthz = 1e-4;
  n.gyro_bias_prior_radps = 3e-3;
  n.accel_bias_prior_mps2 = 0.1;
  return n;
}

}  // namespace rtfgo::test

// rtfgo-allan: Allan deviation of a static IMU log (imu.csv) and the noise
// figures to put in an "imu_datasheet" config block (config/README.md).
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "eval/allan.h"
#include "rtfgo/io/imu_csv.h"

namespace {

constexpr double kRadToDeg = 180.0 / M_PI;
constexpr double kG0Mps2 = 9.80665;

const char* kUsage = R"(usage: rtfgo-allan IMU.csv [--json]

Overlapping Allan deviation of every gyro and accelerometer axis of a static IMU
log (the imu.csv format of ../shared/data/README.md; at least an hour for the
bias figures, the vehicle parked with the engine as it will run), and the noise
coefficients read off the curves (IEEE Std 952): white noise N at tau = 1 s on
the -1/2 slope, bias instability B = floor / 0.664 and where it sits, rate random
walk K on the +1/2 slope. It ends with an "imu_datasheet" block (the mean of the
axes) for the estimator config; see config/README.md for how to use it.

  IMU.csv  the static log (required)
  --json   print the curves and coefficients as one JSON object (default: a table)
  --help   this text

Exit codes: 0 done (or --help); 1 the log cannot be read or is too short for a
curve; 2 bad command line.
)";

double mean3(const rtfgo::eval::AllanCoefficients* c, double rtfgo::eval::AllanCoefficients::*field) {
  return (c[0].*field + c[1].*field + c[2].*field) / 3.0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string path;
  bool as_json = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (a == "--json") {
      as_json = true;
    } else if (path.empty() && !a.empty() && a[0] != '-') {
      path = a;
    } else {
      std::fprintf(stderr, "rtfgo-allan: unknown argument '%s' (see --help)\n", a.c_str());
      return 2;
    }
  }
  if (path.empty()) {
    std::fputs(kUsage, stderr);
    return 2;
  }
  auto imu = rtfgo::io::readImuCsv(path);
  if (!imu.ok()) {
    std::fprintf(stderr, "rtfgo-allan: %s\n", imu.status().toString().c_str());
    return 1;
  }
  auto r = rtfgo::eval::allanDeviation(imu.value());
  if (!r.ok()) {
    std::fprintf(stderr, "rtfgo-allan: %s\n", r.status().toString().c_str());
    return 1;
  }
  const rtfgo::eval::AllanResult& a = r.value();
  using C = rtfgo::eval::AllanCoefficients;
  nlohmann::ordered_json sheet;
  sheet["gyro_noise_density_degps_sqrthz"] = mean3(a.gyro_coeff, &C::white) * kRadToDeg;
  sheet["accel_noise_density_ug_sqrthz"] = mean3(a.accel_coeff, &C::white) / kG0Mps2 * 1e6;
  sheet["gyro_bias_instability_degph"] = mean3(a.gyro_coeff, &C::bias_instability) * kRadToDeg * 3600.0;
  sheet["accel_bias_instability_ug"] = mean3(a.accel_coeff, &C::bias_instability) / kG0Mps2 * 1e6;
  sheet["bias_correlation_time_s"] =
      (mean3(a.gyro_coeff, &C::tau_floor_s) + mean3(a.accel_coeff, &C::tau_floor_s)) / 2.0;
  if (as_json) {
    nlohmann::ordered_json j;
    j["rate_hz"] = a.rate_hz;
    j["duration_s"] = a.duration_s;
    for (const auto& [name, curve, coeff] :
         {std::make_tuple("gyro", &a.gyro, a.gyro_coeff), std::make_tuple("accel", &a.accel, a.accel_coeff)}) {
      nlohmann::ordered_json c = nlohmann::ordered_json::array();
      for (const auto& p : *curve) c.push_back({{"tau_s", p.tau_s}, {"adev", {p.adev.x(), p.adev.y(), p.adev.z()}}});
      j[name]["curve"] = c;
      for (int k = 0; k < 3; ++k) {
        j[name]["axes"].push_back({{"white", coeff[k].white},
                                   {"bias_instability", coeff[k].bias_instability},
                                   {"tau_floor_s", coeff[k].tau_floor_s},
                                   {"random_walk", coeff[k].random_walk}});
      }
    }
    j["imu_datasheet"] = sheet;
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }
  std::printf("%s: %.1f s at %.1f Hz\n\n", path.c_str(), a.duration_s, a.rate_hz);
  std::printf("%12s  %-36s  %-36s\n", "tau s", "gyro ADEV x y z, deg/h", "accel ADEV x y z, ug");
  for (std::size_t i = 0; i < a.gyro.size(); ++i) {
    const Eigen::Vector3d g = a.gyro[i].adev * kRadToDeg * 3600.0, f = a.accel[i].adev / kG0Mps2 * 1e6;
    std::printf("%12.3f  %11.4g %11.4g %11.4g   %11.4g %11.4g %11.4g\n", a.gyro[i].tau_s, g.x(), g.y(), g.z(), f.x(),
                f.y(), f.z());
  }
  std::printf("\n%-6s %-4s %14s %14s %12s %14s\n", "sensor", "axis", "N (white)", "B (instab.)", "at tau s",
              "K (rate RW)");
  for (int k = 0; k < 3; ++k) {
    const C& g = a.gyro_coeff[k];
    std::printf("%-6s %-4c %9.4g °/√h %9.4g °/h %12.1f %9.4g °/h/√h\n", "gyro", "xyz"[k], g.white * kRadToDeg * 60.0,
                g.bias_instability * kRadToDeg * 3600.0, g.tau_floor_s, g.random_walk * kRadToDeg * 3600.0 * 60.0);
  }
  for (int k = 0; k < 3; ++k) {
    const C& f = a.accel_coeff[k];
    std::printf("%-6s %-4c %7.4g m/s/√h %9.4g µg %12.1f %9.4g µg/√s\n", "accel", "xyz"[k], f.white * 60.0,
                f.bias_instability / kG0Mps2 * 1e6, f.tau_floor_s, f.random_walk / kG0Mps2 * 1e6);
  }
  nlohmann::ordered_json block;
  block["imu_datasheet"] = sheet;
  std::printf("\nFor the estimator config (axis means; add the turn-on biases from the datasheet):\n%s\n",
              block.dump(2).c_str());
  return 0;
}

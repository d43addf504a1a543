#include "gnss/atmosphere.h"

#include <algorithm>
#include <cmath>

#include "gnss/broadcast_orbit.h"
#include "gnss/gnss_time.h"

namespace rtfgo::gnss {

double klobucharDelay_m(const KlobucharCoefficients& k_in, const Geodetic& rx, double az, double el, TimeNs t_ns) {
  // RTKLIB's fallback coefficients (2004-01-01) when a file has none.
  static const KlobucharCoefficients kDefault = {
      {0.1118e-07, -0.7451e-08, -0.5961e-07, 0.1192e-06}, {0.1167e+06, -0.2294e+06, -0.1311e+06, 0.1049e+07}, true};
  const KlobucharCoefficients& k = k_in.valid ? k_in : kDefault;
  if (rx.h_m < -1e3 || el <= 0.0) return 0.0;
  // Semicircle units throughout (figure 20-4).
  const double el_sc = el / M_PI;
  const double psi = 0.0137 / (el_sc + 0.11) - 0.022;  // Earth-centred angle
  double phi_i = rx.lat_rad / M_PI + psi * std::cos(az);
  phi_i = std::clamp(phi_i, -0.416, 0.416);
  const double lambda_i = rx.lon_rad / M_PI + psi * std::sin(az) / std::cos(phi_i * M_PI);
  const double phi_m = phi_i + 0.064 * std::cos((lambda_i - 1.617) * M_PI);  // geomagnetic latitude
  double t = 43200.0 * lambda_i + gpsSecondsOfWeek(t_ns);                    // local time
  t -= std::floor(t / 86400.0) * 86400.0;
  const double f = 1.0 + 16.0 * std::pow(0.53 - el_sc, 3.0);  // obliquity factor
  double amp = k.alpha[0] + phi_m * (k.alpha[1] + phi_m * (k.alpha[2] + phi_m * k.alpha[3]));
  double per = k.beta[0] + phi_m * (k.beta[1] + phi_m * (k.beta[2] + phi_m * k.beta[3]));
  amp = std::max(amp, 0.0);
  per = std::max(per, 72000.0);
  const double x = 2.0 * M_PI * (t - 50400.0) / per;
  const double delay_s = std::fabs(x) < 1.57 ? 5e-9 + amp * (1.0 - x * x / 2.0 + x * x * x * x / 24.0) : 5e-9;
  return kSpeedOfLight_mps * f * delay_s;
}

double sbasMopsTroposphere_m(const Geodetic& rx, double el, TimeNs t_ns, double* var_m2) {
  *var_m2 = 0.0;
  if (rx.h_m < -100.0 || rx.h_m > 10000.0 || el <= 0.0) return 0.0;
  // DO-229 table A-2: average and seasonal variation of pressure (hPa),
  // temperature (K), water vapour pressure (hPa), temperature lapse rate (K/m),
  // water vapour lapse rate, at latitudes 15, 30, 45, 60, 75 deg.
  static constexpr double kMet[5][10] = {
      {1013.25, 299.65, 26.31, 6.30e-3, 2.77, 0.00, 0.00, 0.00, 0.00e-3, 0.00},
      {1017.25, 294.15, 21.79, 6.05e-3, 3.15, -3.75, 7.00, 8.85, 0.25e-3, 0.33},
      {1015.75, 283.15, 11.66, 5.58e-3, 2.57, -2.25, 11.00, 7.24, 0.32e-3, 0.46},
      {1011.75, 272.15, 6.78, 5.39e-3, 1.81, -1.75, 15.00, 5.36, 0.81e-3, 0.74},
      {1013.00, 263.65, 4.11, 4.53e-3, 1.55, -0.50, 14.50, 3.39, 0.62e-3, 0.30}};
  const double lat_deg = std::fabs(rx.lat_rad) * 180.0 / M_PI;
  double met[10];
  if (lat_deg <= 15.0 || lat_deg >= 75.0) {
    const int row = lat_deg <= 15.0 ? 0 : 4;
    std::copy(kMet[row], kMet[row] + 10, met);
  } else {
    const int j = static_cast<int>(lat_deg / 15.0);
    const double a = (lat_deg - j * 15.0) / 15.0;
    for (int i = 0; i < 10; ++i) met[i] = (1.0 - a) * kMet[j - 1][i] + a * kMet[j][i];
  }
  const double d_min = rx.lat_rad >= 0.0 ? 28.0 : 211.0;  // day of minimum (north / south)
  const double c = std::cos(2.0 * M_PI * (dayOfYear(t_ns) - d_min) / 365.25);
  for (int i = 0; i < 5; ++i) met[i] -= met[i + 5] * c;
  const double k1 = 77.604, k2 = 382000.0, rd = 287.054, gm = 9.784, g = 9.80665;
  const double p = met[0], temp = met[1], e = met[2], beta = met[3], lambda = met[4];
  double zh = 1e-6 * k1 * rd * p / gm;
  double zw = 1e-6 * k2 * rd / (gm * (lambda + 1.0) - beta * rd) * e / temp;
  zh *= std::pow(1.0 - beta * rx.h_m / temp, g / (rd * beta));
  zw *= std::pow(1.0 - beta * rx.h_m / temp, (lambda + 1.0) * g / (rd * beta) - 1.0);
  const double sin_el = std::sin(el);
  const double m = 1.001 / std::sqrt(0.002001 + sin_el * sin_el);
  *var_m2 = 0.12 * 0.12 * m * m;
  return (zh + zw) * m;
}

double saastamoinen_m(const Geodetic& rx, double el, double humidity) {
  if (rx.h_m < -100.0 || rx.h_m > 1e4 || el <= 0.0) return 0.0;
  const double h = std::max(rx.h_m, 0.0);
  // Standard atmosphere at the height.
  const double pressure_hpa = 1013.25 * std::pow(1.0 - 2.2557e-5 * h, 5.2568);
  const double temp_k = 15.0 - 6.5e-3 * h + 273.16;
  const double e_hpa = 6.108 * humidity * std::exp((17.15 * temp_k - 4684.0) / (temp_k - 38.45));
  const double z = M_PI / 2.0 - el;
  const double dry = 0.0022768 * pressure_hpa / (1.0 - 0.00266 * std::cos(2.0 * rx.lat_rad) - 0.00028 * h / 1e3) / std::cos(z);
  const double wet = 0.002277 * (1255.0 / temp_k + 0.05) * e_hpa / std::cos(z);
  return dry + wet;
}

}  // namespace rtfgo::gnss

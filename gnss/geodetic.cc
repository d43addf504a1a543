#include "gnss/geodetic.h"

#include <algorithm>
#include <cmath>

namespace rtfgo::gnss {

namespace {
constexpr double kA = 6378137.0;
constexpr double kF = 1.0 / 298.257223563;
constexpr double kE2 = kF * (2.0 - kF);
}  // namespace

Geodetic ecefToGeodetic(const Eigen::Vector3d& p) {
  Geodetic g;
  const double r2 = p.x() * p.x() + p.y() * p.y();
  // Fixed-point iteration on z + e^2 N sin(lat) (converges to < 1e-4 m in a few
  // steps for any terrestrial point).
  double z = p.z(), zk = 0.0, n = kA, sinp = 0.0;
  for (int k = 0; k < 20 && std::fabs(z - zk) >= 1e-4; ++k) {
    zk = z;
    sinp = z / std::sqrt(r2 + z * z);
    n = kA / std::sqrt(1.0 - kE2 * sinp * sinp);
    z = p.z() + n * kE2 * sinp;
  }
  g.lat_rad = r2 > 1e-12 ? std::atan(z / std::sqrt(r2)) : (p.z() > 0.0 ? M_PI / 2.0 : -M_PI / 2.0);
  g.lon_rad = r2 > 1e-12 ? std::atan2(p.y(), p.x()) : 0.0;
  g.h_m = std::sqrt(r2 + z * z) - n;
  return g;
}

Eigen::Vector3d geodeticToEcef(const Geodetic& g) {
  const double sinp = std::sin(g.lat_rad), cosp = std::cos(g.lat_rad);
  const double n = kA / std::sqrt(1.0 - kE2 * sinp * sinp);
  return Eigen::Vector3d((n + g.h_m) * cosp * std::cos(g.lon_rad), (n + g.h_m) * cosp * std::sin(g.lon_rad),
                         (n * (1.0 - kE2) + g.h_m) * sinp);
}

Eigen::Matrix3d enuFromEcef(const Geodetic& g) {
  const double sp = std::sin(g.lat_rad), cp = std::cos(g.lat_rad);
  const double sl = std::sin(g.lon_rad), cl = std::cos(g.lon_rad);
  Eigen::Matrix3d r;
  r << -sl, cl, 0.0, -sp * cl, -sp * sl, cp, cp * cl, cp * sl, sp;
  return r;
}

void azimuthElevation(const Geodetic& g, const Eigen::Vector3d& u_e, double* az, double* el) {
  if (g.h_m <= -kA) {
    *az = 0.0;
    *el = M_PI / 2.0;
    return;
  }
  const Eigen::Vector3d enu = enuFromEcef(g) * u_e;
  *az = enu.head<2>().squaredNorm() < 1e-12 ? 0.0 : std::atan2(enu.x(), enu.y());
  if (*az < 0.0) *az += 2.0 * M_PI;
  *el = std::asin(std::clamp(enu.z(), -1.0, 1.0));
}

}  // namespace rtfgo::gnss

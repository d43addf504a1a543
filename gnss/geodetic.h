// WGS84 geodetic helpers of the GNSS models: ECEF <-> geodetic and the
// azimuth / elevation of a line of sight.
#pragma once

#include <Eigen/Core>

namespace rtfgo::gnss {

struct Geodetic {
  double lat_rad = 0.0, lon_rad = 0.0, h_m = 0.0;
};

Geodetic ecefToGeodetic(const Eigen::Vector3d& p_e_m);
Eigen::Vector3d geodeticToEcef(const Geodetic& g);
// Rows: East, North, Up unit vectors in ECEF at (lat, lon): v_enu = R * v_e.
Eigen::Matrix3d enuFromEcef(const Geodetic& g);

// Azimuth (from North, clockwise, [0, 2 pi)) and elevation of the unit line of
// sight u_e (receiver -> satellite) at g. Near the Earth's centre (h < -R,
// no horizon) the elevation is pi/2.
void azimuthElevation(const Geodetic& g, const Eigen::Vector3d& u_e, double* az_rad, double* el_rad);

}  // namespace rtfgo::gnss

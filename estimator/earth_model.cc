#include "estimator/earth_model.h"

#include <GeographicLib/Constants.hpp>
#include <GeographicLib/Geocentric.hpp>
#include <GeographicLib/NormalGravity.hpp>
#include <vector>

namespace rtfgo {

EarthModel EarthModel::flat(const Eigen::Vector3d& g_w) {
  EarthModel m;
  m.g_w_ = g_w;
  return m;
}

EarthModel EarthModel::wgs84(const LocalFrame& frame) {
  EarthModel m;
  m.rotating_ = true;
  m.w_ie_w_ = earthRateEnu(frame.lat0_deg());
  // The ENU tangent plane is a rigid Cartesian frame: ECEF = origin + R_ecef_w p_w,
  // with R_ecef_w the ENU -> ECEF rotation at the origin (GeographicLib's M).
  std::vector<double> M(9);
  const GeographicLib::Geocentric& earth = GeographicLib::Geocentric::WGS84();
  earth.Forward(frame.lat0_deg(), frame.lon0_deg(), frame.h0_m(), m.origin_ecef_m_.x(), m.origin_ecef_m_.y(),
                m.origin_ecef_m_.z(), M);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m.R_ecef_w_(r, c) = M[3 * r + c];  // row-major
  m.g_w_ = m.gravityAt(Eigen::Vector3d::Zero());
  return m;
}

Eigen::Vector3d EarthModel::gravityAt(const Eigen::Vector3d& p_w) const {
  if (!rotating_) return g_w_;
  const Eigen::Vector3d x = origin_ecef_m_ + R_ecef_w_ * p_w;
  Eigen::Vector3d g_ecef;
  // Gravitation plus centrifugal acceleration of the normal (ellipsoidal) field.
  GeographicLib::NormalGravity::WGS84().U(x.x(), x.y(), x.z(), g_ecef.x(), g_ecef.y(), g_ecef.z());
  return R_ecef_w_.transpose() * g_ecef;
}

}  // namespace rtfgo

#include "estimator/geodesy.h"

#include <GeographicLib/Constants.hpp>
#include <GeographicLib/Geocentric.hpp>
#include <GeographicLib/LocalCartesian.hpp>
#include <GeographicLib/NormalGravity.hpp>
#include <cmath>

namespace rtfgo {

struct LocalFrame::Impl {
  GeographicLib::LocalCartesian lc;
};

LocalFrame::LocalFrame() : impl_(std::make_unique<Impl>()) {}

LocalFrame::LocalFrame(double lat0_deg, double lon0_deg, double h0_m)
    : impl_(std::make_unique<Impl>()), valid_(true), lat0_deg_(lat0_deg), lon0_deg_(lon0_deg), h0_m_(h0_m) {
  impl_->lc = GeographicLib::LocalCartesian(lat0_deg, lon0_deg, h0_m, GeographicLib::Geocentric::WGS84());
}

LocalFrame::LocalFrame(const LocalFrame& o)
    : impl_(std::make_unique<Impl>(*o.impl_)), valid_(o.valid_), lat0_deg_(o.lat0_deg_), lon0_deg_(o.lon0_deg_), h0_m_(o.h0_m_) {}

LocalFrame& LocalFrame::operator=(const LocalFrame& o) {
  if (this != &o) {
    *impl_ = *o.impl_;
    valid_ = o.valid_;
    lat0_deg_ = o.lat0_deg_;
    lon0_deg_ = o.lon0_deg_;
    h0_m_ = o.h0_m_;
  }
  return *this;
}

LocalFrame::~LocalFrame() = default;

Eigen::Vector3d LocalFrame::toEnu(double lat_deg, double lon_deg, double h_m) const {
  Eigen::Vector3d p;
  impl_->lc.Forward(lat_deg, lon_deg, h_m, p.x(), p.y(), p.z());
  return p;
}

void LocalFrame::toLlh(const Eigen::Vector3d& p_w, double* lat_deg, double* lon_deg, double* h_m) const {
  impl_->lc.Reverse(p_w.x(), p_w.y(), p_w.z(), *lat_deg, *lon_deg, *h_m);
}

namespace {
// Rotation ENU(lat, lon) -> ECEF; columns are e, n, u in ECEF.
Eigen::Matrix3d R_ecef_enu(double lat_deg, double lon_deg) {
  const double d2r = M_PI / 180.0;
  const double sl = std::sin(lat_deg * d2r), cl = std::cos(lat_deg * d2r);
  const double so = std::sin(lon_deg * d2r), co = std::cos(lon_deg * d2r);
  Eigen::Matrix3d R;
  R << -so, -sl * co, cl * co,
        co, -sl * so, cl * so,
       0.0,       cl,      sl;
  return R;
}
}  // namespace

Eigen::Matrix3d LocalFrame::R_w_enuAt(double lat_deg, double lon_deg) const {
  return R_ecef_enu(lat0_deg_, lon0_deg_).transpose() * R_ecef_enu(lat_deg, lon_deg);
}

Eigen::Matrix3d LocalFrame::R_w_e() const { return R_ecef_enu(lat0_deg_, lon0_deg_).transpose(); }

Eigen::Vector3d LocalFrame::fromEcef(const Eigen::Vector3d& p_e_m) const {
  return R_w_e() * (p_e_m - llhToEcef(lat0_deg_, lon0_deg_, h0_m_));
}

Eigen::Vector3d LocalFrame::toEcef(const Eigen::Vector3d& p_w_m) const {
  return llhToEcef(lat0_deg_, lon0_deg_, h0_m_) + R_w_e().transpose() * p_w_m;
}

Eigen::Vector3d llhToEcef(double lat_deg, double lon_deg, double h_m) {
  Eigen::Vector3d p;
  GeographicLib::Geocentric::WGS84().Forward(lat_deg, lon_deg, h_m, p.x(), p.y(), p.z());
  return p;
}

void ecefToLlh(const Eigen::Vector3d& p_e_m, double* lat_deg, double* lon_deg, double* h_m) {
  GeographicLib::Geocentric::WGS84().Reverse(p_e_m.x(), p_e_m.y(), p_e_m.z(), *lat_deg, *lon_deg, *h_m);
}

double normalGravity(double lat_deg, double h_m) {
  const GeographicLib::NormalGravity& grav = GeographicLib::NormalGravity::WGS84();
  double gy = 0.0, gz = 0.0;
  // Gravity (gravitation + centrifugal) in the local frame: gz is "up" (negative).
  grav.Gravity(lat_deg, h_m, gy, gz);
  return std::sqrt(gy * gy + gz * gz);
}

Eigen::Vector3d earthRateEnu(double lat_deg) {
  const double omega = GeographicLib::Constants::WGS84_omega();  // rad/s
  const double lat = lat_deg * M_PI / 180.0;
  return Eigen::Vector3d(0.0, omega * std::cos(lat), omega * std::sin(lat));
}

}  // namespace rtfgo

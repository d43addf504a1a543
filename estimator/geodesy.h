// Geodesy for the core: WGS84 LLH <-> local ENU (the world frame w), normal
// gravity and Earth rate. Backed by GeographicLib.
#pragma once

#include <Eigen/Core>
#include <memory>

namespace rtfgo {

// The world frame w: a local East-North-Up tangent plane at an origin.
class LocalFrame {
 public:
  LocalFrame();  // invalid until given an origin
  LocalFrame(double lat0_deg, double lon0_deg, double h0_m);
  LocalFrame(const LocalFrame&);
  LocalFrame& operator=(const LocalFrame&);
  ~LocalFrame();

  bool valid() const { return valid_; }
  double lat0_deg() const { return lat0_deg_; }
  double lon0_deg() const { return lon0_deg_; }
  double h0_m() const { return h0_m_; }

  // WGS84 geodetic -> ENU metres in this frame.
  Eigen::Vector3d toEnu(double lat_deg, double lon_deg, double h_m) const;
  // ENU metres in this frame -> WGS84 geodetic.
  void toLlh(const Eigen::Vector3d& p_w, double* lat_deg, double* lon_deg, double* h_m) const;
  // Rotation taking vectors in the ENU frame at (lat, lon) into this frame
  // (≈ I near the origin; used for covariances of distant fixes).
  Eigen::Matrix3d R_w_enuAt(double lat_deg, double lon_deg) const;
  // ECEF (WGS84, m) <-> this frame: p_w = R_w_e (p_e − p_e_origin), a rigid transform.
  Eigen::Vector3d fromEcef(const Eigen::Vector3d& p_e_m) const;
  Eigen::Vector3d toEcef(const Eigen::Vector3d& p_w_m) const;
  Eigen::Matrix3d R_w_e() const;  // rotates ECEF vectors into this frame

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  bool valid_ = false;
  double lat0_deg_ = 0.0, lon0_deg_ = 0.0, h0_m_ = 0.0;
};

// WGS84 normal gravity magnitude at latitude/height (Somigliana + free-air via
// GeographicLib::NormalGravity), m/s^2.
double normalGravity(double lat_deg, double h_m);

// WGS84 geodetic <-> ECEF, m.
Eigen::Vector3d llhToEcef(double lat_deg, double lon_deg, double h_m);
void ecefToLlh(const Eigen::Vector3d& p_e_m, double* lat_deg, double* lon_deg, double* h_m);

// Earth rotation rate expressed in the ENU frame at latitude lat, rad/s.
Eigen::Vector3d earthRateEnu(double lat_deg);

}  // namespace rtfgo

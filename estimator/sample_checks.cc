#include "estimator/sample_checks.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <vector>

namespace rtfgo {
namespace {

constexpr double kMaxSpecificForce_mps2 = 1000.0;  // ~100 g: beyond any vehicle IMU range
constexpr double kMaxRate_radps = 100.0;

}  // namespace

Status checkImuSample(const ImuSample& s, bool has_previous, TimeNs previous_t_ns) {
  if (!s.f_b.allFinite() || !s.w_b.allFinite()) {
    return Status(StatusCode::kInvalidArgument, "IMU sample with non-finite value");
  }
  if (s.f_b.norm() > kMaxSpecificForce_mps2 || s.w_b.norm() > kMaxRate_radps) {
    return Status(StatusCode::kInvalidArgument, "IMU sample out of physical range");
  }
  if (has_previous && s.t_ns <= previous_t_ns) {
    return Status(StatusCode::kOutOfOrder, s.t_ns == previous_t_ns ? "duplicate IMU timestamp"
                                                                    : "IMU timestamp before the previous sample");
  }
  return Status::Ok();
}

Status checkGnssFix(const GnssFix& fix, bool has_previous, TimeNs previous_t_ns) {
  if (!fix.hasCovariance()) {
    return Status(StatusCode::kInvalidArgument,
                  "GNSS fix without a position covariance (cov_enu_m2 not set or non-finite; it has no default)");
  }
  const bool finite = std::isfinite(fix.lat_deg) && std::isfinite(fix.lon_deg) && std::isfinite(fix.h_m) &&
                      fix.cov_enu_m2.allFinite();
  if (!finite || std::abs(fix.lat_deg) > 90.0 || std::abs(fix.lon_deg) > 360.0 || std::abs(fix.h_m) > 1e5) {
    return Status(StatusCode::kInvalidArgument, "GNSS fix with non-finite or out-of-range position");
  }
  const Eigen::LLT<Eigen::Matrix3d> llt(fix.cov_enu_m2);
  if (llt.info() != Eigen::Success || (fix.cov_enu_m2 - fix.cov_enu_m2.transpose()).norm() > 1e-9 ||
      fix.cov_enu_m2.diagonal().minCoeff() <= 0.0) {
    return Status(StatusCode::kInvalidArgument, "GNSS covariance not symmetric positive definite (sigma <= 0?)");
  }
  if (fix.has_velocity && (!fix.v_enu_mps.allFinite() || !fix.cov_v_enu_m2ps2.allFinite())) {
    return Status(StatusCode::kInvalidArgument,
                  "GNSS velocity or its covariance (cov_v_enu_m2ps2) non-finite or not set");
  }
  if (has_previous && fix.t_ns <= previous_t_ns) {
    return Status(StatusCode::kOutOfOrder, fix.t_ns == previous_t_ns ? "duplicate GNSS timestamp"
                                                                      : "GNSS fix before the previous fix");
  }
  return Status::Ok();
}

Status checkSatelliteEpoch(const gnss::SatelliteEpoch& epoch, bool has_previous, TimeNs previous_t_ns) {
  std::vector<gnss::SatelliteId> seen;
  for (const gnss::SatelliteMeasurement& s : epoch.sats) {
    const bool finite = std::isfinite(s.pseudorange_m) && s.p_e_sat_m.allFinite() && s.v_e_sat_mps.allFinite() &&
                        std::isfinite(s.sat_clock_m) && std::isfinite(s.sat_clock_drift_mps) &&
                        std::isfinite(s.sagnac_m) && std::isfinite(s.iono_m) && std::isfinite(s.tropo_m) &&
                        !std::isinf(s.range_rate_mps);
    if (!finite) return Status(StatusCode::kInvalidArgument, "satellite with a non-finite measurement or state");
    if (!(s.sigma_pr_m > 0.0) || !std::isfinite(s.sigma_pr_m) || !(s.sigma_rr_mps > 0.0) ||
        !std::isfinite(s.sigma_rr_mps)) {
      return Status(StatusCode::kInvalidArgument, "satellite sigma not positive and finite");
    }
    if (std::find(seen.begin(), seen.end(), s.sat) != seen.end()) {
      return Status(StatusCode::kInvalidArgument, "satellite repeated in one epoch");
    }
    seen.push_back(s.sat);
  }
  if (has_previous && epoch.t_ns <= previous_t_ns) {
    return Status(StatusCode::kOutOfOrder, epoch.t_ns == previous_t_ns ? "duplicate satellite epoch timestamp"
                                                                       : "satellite epoch before the previous one");
  }
  return Status::Ok();
}

}  // namespace rtfgo

// Validation of incoming samples (the bad-data error tier): each check returns a
// Status naming what is wrong, and the estimator applies nothing it rejected.
#pragma once

#include "rtfgo/satellite_measurement.h"
#include "rtfgo/status.h"
#include "rtfgo/types.h"

namespace rtfgo {

// Finite values within physical range (|f| <= 1000 m/s^2, |w| <= 100 rad/s) and
// strictly after `previous_t_ns` (pass has_previous = false for the first sample).
Status checkImuSample(const ImuSample& sample, bool has_previous, TimeNs previous_t_ns);

// Finite position in range, symmetric positive-definite covariance, finite velocity
// (if any), strictly after the previous fix.
Status checkGnssFix(const GnssFix& fix, bool has_previous, TimeNs previous_t_ns);

// Every satellite finite where given (pseudorange, satellite state, corrections; a
// range rate may be NaN: none), σ > 0, each satellite once, strictly after the
// previous epoch.
Status checkSatelliteEpoch(const gnss::SatelliteEpoch& epoch, bool has_previous, TimeNs previous_t_ns);

}  // namespace rtfgo

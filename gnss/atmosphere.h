// Ionosphere and troposphere delay models of the code pseudorange.
//
// Ionosphere: the GPS broadcast (Klobuchar) model, IS-GPS-200 20.3.3.5.2.5 and
// figure 20-4, giving the L1 delay. Other bands scale it by (f_L1 / f)^2; for
// BeiDou B1I that is what we do (with the GPS coefficients, as RTKLIB 2.4.3's
// ionoopt=brdc does), not the BDS ICD's own Klobuchar variant. Without valid
// coefficients the model uses RTKLIB's fallback set (2004-01-01).
//
// Troposphere:
//  * sbasMopsTroposphere: RTCA DO-229 (MOPS) appendix A.4.2.4 - zenith dry and
//    wet delays from the latitude / day-of-year table of meteorological
//    parameters, height scaling, mapping 1.001 / sqrt(0.002001 + sin^2 el),
//    sigma 0.12 m * mapping. This is RTKLIB's tropopt=sbas (rinex/spp.conf).
//  * saastamoinen: Saastamoinen (1972) zenith delay with standard atmosphere
//    (1013.25 hPa, 15 C at sea level, humidity 0.7) and the 1/cos(z) mapping
//    of RTKLIB's tropopt=saas.
#pragma once

#include "gnss/geodetic.h"
#include "gnss/nav_data.h"
#include "rtfgo/time.h"

namespace rtfgo::gnss {

// L1 ionospheric code delay, m (>= 0). el <= 0 or h < -1 km -> 0.
double klobucharDelay_m(const KlobucharCoefficients& k, const Geodetic& rx, double az_rad, double el_rad, TimeNs t_ns);

// Slant troposphere delay, m, and its variance (m^2) by the MOPS model; 0 for
// el <= 0 or heights outside [-100, 10000] m.
double sbasMopsTroposphere_m(const Geodetic& rx, double el_rad, TimeNs t_ns, double* var_m2);

// Slant troposphere delay, m, Saastamoinen with 1/cos(z) mapping; 0 for el <= 0
// or heights outside [-100, 10000] m.
double saastamoinen_m(const Geodetic& rx, double el_rad, double relative_humidity = 0.7);

}  // namespace rtfgo::gnss

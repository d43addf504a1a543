#include "gnss/nav_data.h"

#include <cmath>
#include <cstdlib>

namespace rtfgo::gnss {

void NavData::merge(const NavData& other) {
  ephemerides.insert(ephemerides.end(), other.ephemerides.begin(), other.ephemerides.end());
  if (!gps_iono.valid) gps_iono = other.gps_iono;
  if (!bds_iono.valid) bds_iono = other.bds_iono;
  if (!gal_iono.valid) gal_iono = other.gal_iono;
  if (!leap_seconds) leap_seconds = other.leap_seconds;
}

double maxEphemerisAge_s(System s) {
  switch (s) {
    case System::kGalileo: return 14400.0;
    case System::kBeidou: return 21600.0;
    default: return 7200.0;
  }
}

const KeplerEphemeris* selectEphemeris(const NavData& nav, const SatelliteId& sat, TimeNs t_ns) {
  const KeplerEphemeris* best = nullptr;
  // RTKLIB accepts |t - toe| <= max + 1 s; the extra second is kept so the same
  // epochs have an ephemeris.
  double best_dt = maxEphemerisAge_s(sat.system) + 1.0;
  for (const KeplerEphemeris& e : nav.ephemerides) {
    if (!(e.sat == sat)) continue;
    const double dt = std::fabs(nsToSeconds(e.toe_ns - t_ns));
    // Ties: the later record in file order (a re-broadcast of the same toe).
    if (dt <= best_dt) {
      best = &e;
      best_dt = dt;
    }
  }
  return best;
}

}  // namespace rtfgo::gnss

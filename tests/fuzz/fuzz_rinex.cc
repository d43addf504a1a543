// libFuzzer target: gnss::readRinexObs and gnss::readRinexNav on arbitrary
// bytes; on a successful parse the documented output invariants hold and every
// ephemeris evaluates to finite satellite states.
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "gnss/broadcast_orbit.h"
#include "gnss/rinex_nav.h"
#include "gnss/rinex_obs.h"
#include "tests/fuzz/fuzz_file.h"
#include "tests/fuzz/invariants.h"

using rtfgo::fuzz::check;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (!rtfgo::fuzz::writeScratch(data, size)) return 0;
  const std::string& path = rtfgo::fuzz::scratchPath();
  auto obs = rtfgo::gnss::readRinexObs(path);
  if (obs.ok()) {
    check(!obs->epochs.empty(), "obs: ok without epochs");
    for (std::size_t k = 0; k < obs->epochs.size(); ++k) {
      const auto& e = obs->epochs[k];
      check(k == 0 || e.t_ns > obs->epochs[k - 1].t_ns, "obs: epochs not increasing");
      check(e.flag == 0 || e.flag == 1, "obs: kept an event epoch");
      for (const auto& s : e.sats) {
        check(s.sat.prn >= 1 && s.sat.prn <= 99, "obs: prn out of range");
        check(!std::isinf(s.pseudorange_m) && !std::isinf(s.doppler_hz) && !std::isinf(s.cn0_dbhz),
              "obs: infinite value");
        check(std::isfinite(s.pseudorange_m) || std::isfinite(s.carrier_cycles),
              "obs: satellite without code or phase");
      }
    }
  } else {
    check(!obs.status().message().empty(), "obs: error without a message");
  }
  auto nav = rtfgo::gnss::readRinexNav(path);
  if (nav.ok()) {
    check(!nav->data.ephemerides.empty(), "nav: ok without ephemerides");
    for (const auto& e : nav->data.ephemerides) {
      check(e.sqrt_a >= 1000.0 && e.e >= 0.0 && e.e < 1.0, "nav: implausible orbit kept");
      const auto st = rtfgo::gnss::evaluateEphemeris(e, e.toe_ns + 600LL * rtfgo::kNsPerS);
      check(st.p_e_m.allFinite() && st.v_e_mps.allFinite() && std::isfinite(st.clock_s), "nav: non-finite state");
    }
  } else {
    check(!nav.status().message().empty(), "nav: error without a message");
  }
  return 0;
}

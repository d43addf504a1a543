// rtfgo-spp --obs FILE --nav FILE [--nav FILE...] --out FILE.pos
//           [--elmask-deg 15] [--systems GC] [--tropo sbas|saas|off] [--iono brdc|off]
// Single-point solution of a RINEX observation file with broadcast ephemerides;
// RTKLIB .pos output (tools/spp/spp_run.h, docs/gnss.md).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "tools/spp/spp_run.h"

namespace {

const char* kUsage = R"(usage: rtfgo-spp --obs FILE --nav FILE [--nav FILE...] --out FILE.pos [options]

Single-point solution (pseudoranges, broadcast ephemerides) of every epoch of a
RINEX observation file, written as an RTKLIB .pos file (GPST calendar time,
lat/lon/height, Q = 5 single, sdn/sde/sdu and the signed cross terms).

  --obs FILE             RINEX observation file (required)
  --nav FILE             RINEX navigation file (required; repeatable, e.g. GPS + BeiDou)
  --out FILE.pos         the solution (required)
  --elmask-deg D         elevation mask, deg, in [0, 90) (default 15)
  --systems LETTERS      constellations among G R E C J S (default GC: GPS + BeiDou)
  --tropo sbas|saas|off  troposphere model: SBAS MOPS (default), Saastamoinen, none
  --iono brdc|off        ionosphere: broadcast Klobuchar (default), none
  -h, --help             this text

Exit codes: 0 solved and written (or --help); 1 an input cannot be read or the
output cannot be written (the message names it); 2 bad command line.
)";

int usage(const char* why) {
  std::fprintf(stderr, "rtfgo-spp: %s\n\n%s", why, kUsage);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  rtfgo::tools::SppRunOptions o;
  o.spp.measurement.systems = {true, false, false, true, false, false};  // GPS + BeiDou
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (i + 1 >= argc) return usage(("missing value of " + a).c_str());
    const std::string v = argv[++i];
    if (a == "--obs") {
      o.obs_path = v;
    } else if (a == "--nav") {
      o.nav_paths.push_back(v);
    } else if (a == "--out") {
      o.out_path = v;
    } else if (a == "--elmask-deg") {
      char* end = nullptr;
      const double d = std::strtod(v.c_str(), &end);
      if (end == v.c_str() || *end != '\0' || !(d >= 0.0 && d < 90.0)) return usage("--elmask-deg must be in [0, 90)");
      o.spp.measurement.elevation_mask_rad = d * M_PI / 180.0;
    } else if (a == "--systems") {
      if (!rtfgo::gnss::parseSystems(v, &o.spp.measurement.systems)) return usage("--systems: letters of G R E C J S");
    } else if (a == "--tropo") {
      using rtfgo::gnss::TroposphereModel;
      if (v == "sbas") o.spp.measurement.troposphere = TroposphereModel::kSbasMops;
      else if (v == "saas") o.spp.measurement.troposphere = TroposphereModel::kSaastamoinen;
      else if (v == "off") o.spp.measurement.troposphere = TroposphereModel::kNone;
      else return usage("--tropo: sbas, saas or off");
    } else if (a == "--iono") {
      using rtfgo::gnss::IonosphereModel;
      if (v == "brdc") o.spp.measurement.ionosphere = IonosphereModel::kBroadcastKlobuchar;
      else if (v == "off") o.spp.measurement.ionosphere = IonosphereModel::kNone;
      else return usage("--iono: brdc or off");
    } else {
      return usage(("unknown option " + a).c_str());
    }
  }
  if (o.obs_path.empty() || o.nav_paths.empty() || o.out_path.empty()) return usage("--obs, --nav and --out are required");
  rtfgo::Result<rtfgo::tools::SppRunResult> r = rtfgo::tools::runSpp(o);
  if (!r.ok()) {
    std::fprintf(stderr, "rtfgo-spp: %s\n", r.status().toString().c_str());
    return 1;
  }
  for (const std::string& w : r->warnings) std::fprintf(stderr, "rtfgo-spp: warning: %s\n", w.c_str());
  std::fprintf(stderr, "rtfgo-spp: %d epochs, %zu solutions", r->epochs, r->solutions.size());
  for (int k = 1; k < 6; ++k) {
    if (r->outcome_counts[k] > 0) {
      std::fprintf(stderr, ", %d %s", r->outcome_counts[k], rtfgo::gnss::toString(static_cast<rtfgo::gnss::SppOutcome>(k)));
    }
  }
  std::fprintf(stderr, " -> %s\n", o.out_path.c_str());
  return 0;
}

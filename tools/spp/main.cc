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

int usage(const char* why) {
  if (why != nullptr) std::fprintf(stderr, "rtfgo-spp: %s\n", why);
  std::fprintf(stderr,
               "usage: rtfgo-spp --obs FILE --nav FILE [--nav FILE...] --out FILE.pos\n"
               "                 [--elmask-deg 15] [--systems GC] [--tropo sbas|saas|off] [--iono brdc|off]\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  rtfgo::tools::SppRunOptions o;
  o.spp.measurement.systems = {true, false, false, true, false, false};  // GPS + BeiDou
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") return usage(nullptr);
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

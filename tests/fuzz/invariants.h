// What every fuzz target checks on a successful parse: the readers' documented
// output invariants (the same ones tests/io_fuzz_test.cc asserts). A broken one
// is reported like a crash (message on stderr, then abort).
#pragma once

#include <Eigen/Cholesky>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "rtfgo/io/read_report.h"
#include "rtfgo/types.h"

namespace rtfgo::fuzz {

[[noreturn]] inline void fail(const char* what) {
  std::fprintf(stderr, "fuzz invariant broken: %s\n", what);
  std::abort();
}

inline void check(bool ok, const char* what) {
  if (!ok) fail(what);
}

inline bool positiveDefinite(const Eigen::Matrix3d& c) {
  return c.allFinite() && c.isApprox(c.transpose()) && Eigen::LLT<Eigen::Matrix3d>(c).info() == Eigen::Success;
}

inline void checkReport(const io::ReadReport& rep, bool rows_add_up) {
  check(rep.warnings.size() <= io::ReadReport::kMaxWarnings, "warnings over the cap");
  if (rows_add_up) check(rep.accepted + rep.skipped == rep.lines, "accepted + skipped != lines");
}

inline void checkFixes(const std::vector<GnssFix>& fixes) {
  for (std::size_t i = 0; i < fixes.size(); ++i) {
    const GnssFix& f = fixes[i];
    check(std::isfinite(f.lat_deg) && std::isfinite(f.lon_deg) && std::isfinite(f.h_m), "non-finite position");
    check(std::fabs(f.lat_deg) <= 90.0 && std::fabs(f.lon_deg) <= 180.0, "lat/lon out of range");
    check(f.quality >= 1 && f.quality <= 6, "quality not in 1..6");
    check(positiveDefinite(f.cov_enu_m2), "position covariance not positive definite");
    if (f.has_velocity) {
      check(f.v_enu_mps.allFinite(), "non-finite velocity");
      check(positiveDefinite(f.cov_v_enu_m2ps2), "velocity covariance not positive definite");
    }
    if (i > 0) check(f.t_ns > fixes[i - 1].t_ns, "fix times not strictly increasing");
  }
}

}  // namespace rtfgo::fuzz

// libFuzzer target: io::readImuCsv on arbitrary bytes.
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "rtfgo/io/imu_csv.h"
#include "tests/fuzz/fuzz_file.h"
#include "tests/fuzz/invariants.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using rtfgo::fuzz::check;
  if (!rtfgo::fuzz::writeScratch(data, size)) return 0;
  rtfgo::io::ReadReport report;
  auto samples = rtfgo::io::readImuCsv(rtfgo::fuzz::scratchPath(), &report);
  rtfgo::fuzz::checkReport(report, true);
  if (!samples.ok()) return 0;
  const auto& s = samples.value();
  for (std::size_t k = 0; k < s.size(); ++k) {
    check(s[k].f_b.allFinite() && s[k].w_b.allFinite(), "non-finite sample");
    check(s[k].f_b.cwiseAbs().maxCoeff() <= rtfgo::io::kMaxAbsSpecificForceMps2, "implausible specific force");
    check(s[k].w_b.cwiseAbs().maxCoeff() <= rtfgo::io::kMaxAbsAngularRateRadps, "implausible angular rate");
    check(s[k].t_ns >= 0, "negative time");
    if (k > 0) check(s[k].t_ns > s[k - 1].t_ns, "sample times not strictly increasing");
  }
  return 0;
}

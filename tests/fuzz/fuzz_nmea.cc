// libFuzzer target: io::readNmea (and the format sniffing of io::readGnss) on
// arbitrary bytes.
#include <cstddef>
#include <cstdint>

#include "rtfgo/io/gnss_file.h"
#include "rtfgo/io/nmea.h"
#include "tests/fuzz/fuzz_file.h"
#include "tests/fuzz/invariants.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (!rtfgo::fuzz::writeScratch(data, size)) return 0;
  rtfgo::io::ReadReport report;
  auto fixes = rtfgo::io::readNmea(rtfgo::fuzz::scratchPath(), &report);
  rtfgo::fuzz::checkReport(report, false);
  if (fixes.ok()) rtfgo::fuzz::checkFixes(fixes.value());
  auto sniffed = rtfgo::io::readGnss(rtfgo::fuzz::scratchPath());
  if (sniffed.ok()) rtfgo::fuzz::checkFixes(sniffed.value());
  return 0;
}

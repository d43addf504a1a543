// libFuzzer target: io::readRtklibPos on arbitrary bytes.
#include <cstddef>
#include <cstdint>

#include "rtfgo/io/rtklib_pos.h"
#include "tests/fuzz/fuzz_file.h"
#include "tests/fuzz/invariants.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (!rtfgo::fuzz::writeScratch(data, size)) return 0;
  rtfgo::io::ReadReport report;
  auto fixes = rtfgo::io::readRtklibPos(rtfgo::fuzz::scratchPath(), &report);
  rtfgo::fuzz::checkReport(report, true);
  if (fixes.ok()) rtfgo::fuzz::checkFixes(fixes.value());
  return 0;
}

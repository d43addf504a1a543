// readGnss: GNSS fixes from either an RTKLIB .pos or an NMEA log, told apart
// by content (not by extension): among the first 200 non-blank lines, lines
// holding an NMEA sentence ('$' ... '*HH') vote NMEA, lines starting with '%'
// or a digit vote .pos; the majority wins (ties -> .pos). No vote at all ->
// kParseError. NMEA is read with the default leap seconds (18 s, valid since
// 2017-01-01); call readNmea() directly for older logs.
#pragma once

#include <string>
#include <vector>

#include "rtfgo/io/read_report.h"
#include "rtfgo/status.h"
#include "rtfgo/types.h"

namespace rtfgo::io {

enum class GnssFileFormat { kUnknown, kRtklibPos, kNmea };

// Sniffs the format (kUnknown if the file cannot be opened or has no vote).
GnssFileFormat sniffGnssFormat(const std::string& path);

Result<std::vector<GnssFix>> readGnss(const std::string& path, ReadReport* report = nullptr);

}  // namespace rtfgo::io

#include "rtfgo/io/gnss_file.h"

#include "io/csv_util.h"
#include "rtfgo/io/nmea.h"
#include "rtfgo/io/rtklib_pos.h"

namespace rtfgo::io {

GnssFileFormat sniffGnssFormat(const std::string& path) {
  LineReader reader(path);
  if (!reader.isOpen()) return GnssFileFormat::kUnknown;
  int nmea_votes = 0, pos_votes = 0, seen = 0;
  std::string line;
  while (seen < 200 && reader.next(&line)) {
    const std::string_view t = trim(line);
    if (t.empty()) continue;
    ++seen;
    const std::size_t dollar = t.rfind('$');
    if (dollar != std::string_view::npos && t.find('*', dollar) != std::string_view::npos) {
      ++nmea_votes;
    } else if (t.front() == '%' || (t.front() >= '0' && t.front() <= '9')) {
      ++pos_votes;
    }
  }
  if (nmea_votes == 0 && pos_votes == 0) return GnssFileFormat::kUnknown;
  return nmea_votes > pos_votes ? GnssFileFormat::kNmea : GnssFileFormat::kRtklibPos;
}

Result<std::vector<GnssFix>> readGnss(const std::string& path, ReadReport* report) {
  switch (sniffGnssFormat(path)) {
    case GnssFileFormat::kNmea: return readNmea(path, report);
    case GnssFileFormat::kRtklibPos: return readRtklibPos(path, report);
    case GnssFileFormat::kUnknown: break;
  }
  if (report != nullptr) *report = ReadReport{};
  LineReader probe(path);
  if (!probe.isOpen()) return Status(StatusCode::kIoError, "cannot open GNSS file '" + path + "'");
  return Status(StatusCode::kParseError, "'" + path + "' is neither an RTKLIB .pos nor an NMEA log");
}

}  // namespace rtfgo::io

#include "gnss/rinex_nav.h"

#include <cmath>
#include <optional>

#include "gnss/gnss_time.h"
#include "gnss/rinex_text.h"

namespace rtfgo::gnss {

namespace {

// An integer field written as a RINEX real: converted within int's range (a value out
// of it, or NaN, from a corrupted record must not be undefined behaviour).
int boundedInt(double v) {
  if (std::isnan(v)) return 0;
  if (v >= 2147483647.0) return 2147483647;
  if (v <= -2147483648.0) return -2147483647 - 1;
  return static_cast<int>(v);
}

using rinex::field;
using rinex::LineReader;
using rinex::parseInt;
using rinex::parseReal;

struct Header {
  double version = 0.0;
  char system = 'G';
};

bool readCoefficients(std::string_view line, std::size_t start, std::size_t width, std::array<double, 4>* out) {
  for (int k = 0; k < 4; ++k) {
    std::optional<double> v;
    if (!parseReal(field(line, start + width * k, width), &v) || !v) return false;
    (*out)[k] = *v;
  }
  return true;
}

Status parseHeader(LineReader& in, Header* h, NavData* nav) {
  std::string line;
  bool first = true;
  while (in.next(&line)) {
    const std::string_view label = rinex::headerLabel(line);
    if (first) {
      first = false;
      if (label != "RINEX VERSION / TYPE") return in.failure("first line is not 'RINEX VERSION / TYPE'");
      std::optional<double> v;
      if (!parseReal(field(line, 0, 9), &v) || !v) return in.failure("malformed RINEX version");
      h->version = *v;
      const std::string_view type = field(line, 20, 1);
      if (h->version >= 2.0 && h->version < 3.0) {
        if (type != "N") return in.failure("RINEX 2 navigation type '" + std::string(type) + "' not supported (GPS 'N' only)");
        h->system = 'G';
      } else if (h->version >= 3.0 && h->version < 4.0) {
        if (type != "N") return in.failure("not a navigation file (type '" + std::string(type) + "')");
        const std::string_view s = field(line, 40, 1);
        h->system = s.empty() || s == " " ? 'G' : s[0];
      } else {
        return in.failure("RINEX navigation version " + std::to_string(h->version).substr(0, 4) + " not supported (2.1x, 3.0x)");
      }
      continue;
    }
    if (label == "END OF HEADER") return Status::Ok();
    if (label == "IONOSPHERIC CORR") {
      const std::string_view kind = field(line, 0, 4);
      std::array<double, 4> c{};
      if (kind == "GPSA" || kind == "GPSB" || kind == "BDSA" || kind == "BDSB") {
        if (!readCoefficients(line, 5, 12, &c)) return in.failure("malformed IONOSPHERIC CORR");
        KlobucharCoefficients& k = kind[0] == 'G' ? nav->gps_iono : nav->bds_iono;
        (kind[3] == 'A' ? k.alpha : k.beta) = c;
        k.valid = true;
      }
    } else if (label == "ION ALPHA" || label == "ION BETA") {
      std::array<double, 4> c{};
      if (!readCoefficients(line, 2, 12, &c)) return in.failure("malformed " + std::string(label));
      (label == "ION ALPHA" ? nav->gps_iono.alpha : nav->gps_iono.beta) = c;
      nav->gps_iono.valid = true;
    } else if (label == "LEAP SECONDS") {
      std::optional<long long> ls;
      if (!parseInt(field(line, 0, 6), &ls) || !ls || *ls < 0 || *ls > 100) return in.failure("malformed LEAP SECONDS");
      nav->leap_seconds = static_cast<int>(*ls);
    }
  }
  if (!in.error().empty()) return in.failure(in.error());
  return in.failure("no 'END OF HEADER' (file ends in the header)");
}

int continuationLines(System s, char letter) {
  if (letter == 'I') return 7;
  return (s == System::kGlonass || s == System::kSbas) ? 3 : 7;
}

// Decodes the 29 broadcast orbit values (RINEX 3.05 A.8 order) into a record.
bool decode(const SatelliteId& sat, TimeNs toc_ns, const double* d, KeplerEphemeris* e, std::string* why) {
  e->sat = sat;
  e->toc_ns = toc_ns;
  e->af0_s = d[0];
  e->af1 = d[1];
  e->af2_per_s = d[2];
  e->iode = boundedInt(d[3]);
  e->crs = d[4];
  e->delta_n = d[5];
  e->m0 = d[6];
  e->cuc = d[7];
  e->e = d[8];
  e->cus = d[9];
  e->sqrt_a = d[10];
  e->toe_sow_s = d[11];
  e->cic = d[12];
  e->omega0 = d[13];
  e->cis = d[14];
  e->i0 = d[15];
  e->crc = d[16];
  e->omega = d[17];
  e->omega_dot = d[18];
  e->idot = d[19];
  e->data_sources = boundedInt(d[20]);
  const double week = d[21];
  e->ura_m = d[23];
  e->health = boundedInt(d[24]);
  e->tgd_s = {d[25], sat.system == System::kGps || sat.system == System::kQzss ? 0.0 : d[26]};
  e->iodc = boundedInt(sat.system == System::kBeidou ? d[28] : d[26]);
  e->fit_interval_h = sat.system == System::kBeidou ? 0.0 : d[28];
  if (!(e->sqrt_a >= 1000.0) || !(e->e >= 0.0 && e->e < 1.0)) {
    *why = "implausible orbit (sqrt(A) or e)";
    return false;
  }
  if (!(week >= 0.0 && week < 10000.0) || !(e->toe_sow_s >= 0.0 && e->toe_sow_s < 604800.0)) {
    *why = "implausible week or toe";
    return false;
  }
  const long long w = static_cast<long long>(week);
  const TimeNs toe = sat.system == System::kBeidou ? gpstFromBdtWeek(w, e->toe_sow_s) : gpstFromGpsWeek(w, e->toe_sow_s);
  e->toe_ns = adjustToNearestWeek(toe, toc_ns);
  return true;
}

}  // namespace

Result<NavFile> readRinexNav(const std::string& path) {
  LineReader in(path);
  if (!in.isOpen()) return Status(StatusCode::kIoError, "cannot open '" + path + "'");
  NavFile file;
  Header h;
  if (Status s = parseHeader(in, &h, &file.data); !s.ok()) return s;
  file.version = h.version;
  const bool v2 = h.version < 3.0;
  auto warn = [&](const std::string& what) {
    if (file.warnings.size() < file.kMaxWarnings) {
      file.warnings.push_back("line " + std::to_string(in.lineNumber()) + ": " + what);
    } else {
      ++file.warnings_suppressed;
    }
  };

  std::string line;
  bool have_line = false;
  while (have_line || in.next(&line)) {
    have_line = false;
    if (rinex::isBlank(line)) continue;
    SatelliteId sat;
    char letter = v2 ? 'G' : line[0];
    TimeNs toc = 0;
    std::string why;
    bool ok = true;
    double d[31] = {};
    std::size_t first_value = 0;
    if (v2) {
      std::optional<long long> prn, y, mo, dd, hh, mi;
      std::optional<double> sec;
      ok = parseInt(field(line, 0, 2), &prn) && prn && *prn >= 1 && *prn <= 99 && parseInt(field(line, 3, 2), &y) && y &&
           parseInt(field(line, 6, 2), &mo) && mo && parseInt(field(line, 9, 2), &dd) && dd && parseInt(field(line, 12, 2), &hh) &&
           hh && parseInt(field(line, 15, 2), &mi) && mi && parseReal(field(line, 17, 5), &sec) && sec && *sec >= 0.0 && *sec < 61.0;
      if (ok) {
        sat = {System::kGps, static_cast<int>(*prn)};
        const int year = static_cast<int>(*y < 80 ? 2000 + *y : 1900 + *y);
        ok = calendarToNs(year, static_cast<int>(*mo), static_cast<int>(*dd), static_cast<int>(*hh), static_cast<int>(*mi),
                          secondsToNs(*sec), &toc);
      }
      first_value = 22;
    } else {
      std::optional<long long> y, mo, dd, hh, mi, sec;
      ok = rinex::parseSatelliteId(field(line, 0, 3), &sat) && parseInt(field(line, 4, 4), &y) && y &&
           parseInt(field(line, 9, 2), &mo) && mo && parseInt(field(line, 12, 2), &dd) && dd && parseInt(field(line, 15, 2), &hh) &&
           hh && parseInt(field(line, 18, 2), &mi) && mi && parseInt(field(line, 21, 2), &sec) && sec && *sec >= 0 && *sec < 61;
      if (!ok && !line.empty() && line[0] == 'I') {
        sat = {System::kGps, 0};  // IRNSS: read past
        ok = true;
      } else if (ok) {
        ok = calendarToNs(static_cast<int>(*y), static_cast<int>(*mo), static_cast<int>(*dd), static_cast<int>(*hh),
                          static_cast<int>(*mi), *sec * kNsPerS, &toc);
      }
      first_value = 23;
    }
    if (!ok) {
      warn("malformed record start, line skipped");
      continue;
    }
    const int record_line = in.lineNumber();
    const int lines = continuationLines(sat.system, letter);
    const std::size_t indent = v2 ? 3 : 4;
    for (int k = 0; k < 3 && ok; ++k) {
      std::optional<double> v;
      ok = parseReal(field(line, first_value + 19 * k, 19), &v);
      d[k] = v.value_or(0.0);
    }
    bool truncated = false;
    for (int l = 0; l < lines; ++l) {
      if (!in.next(&line)) {
        truncated = true;
        break;
      }
      if (!line.empty() && line[0] != ' ') {  // next record started early
        truncated = true;
        have_line = true;
        break;
      }
      for (int k = 0; k < 4 && ok; ++k) {
        std::optional<double> v;
        ok = parseReal(field(line, indent + 19 * k, 19), &v);
        d[3 + 4 * l + k] = v.value_or(0.0);
      }
    }
    if (!in.error().empty()) return in.failure(in.error());
    const std::string where = "record of line " + std::to_string(record_line);
    if (truncated) {
      warn("truncated " + where + ", dropped");
      continue;
    }
    if (!ok) {
      warn("malformed number in " + where + ", dropped");
      continue;
    }
    if (letter == 'I' || sat.system == System::kGlonass || sat.system == System::kSbas) continue;
    if (sat.system == System::kBeidou) toc += kGpstMinusBdtNs;
    KeplerEphemeris e;
    if (!decode(sat, toc, d, &e, &why)) {
      warn(why + " in " + where + ", dropped");
      continue;
    }
    file.data.ephemerides.push_back(e);
  }
  if (!in.error().empty()) return in.failure(in.error());
  if (file.data.ephemerides.empty()) return in.failure("no usable GPS/Galileo/BeiDou/QZSS ephemeris");
  return file;
}

}  // namespace rtfgo::gnss

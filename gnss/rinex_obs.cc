#include "gnss/rinex_obs.h"

#include <cmath>
#include <optional>

#include "gnss/gnss_time.h"
#include "gnss/rinex_text.h"

namespace rtfgo::gnss {

namespace {

using rinex::field;
using rinex::LineReader;
using rinex::parseInt;
using rinex::parseReal;

int indexOf(System s) { return static_cast<int>(s); }

// Band-1 code preferences per system (see the header comment).
const std::vector<std::string>& band1Preferences(System s) {
  static const std::vector<std::string> kGps = {"1C", "1P", "1W", "1Y", "1M", "1S", "1L", "1X"};
  static const std::vector<std::string> kGlo = {"1C", "1P"};
  static const std::vector<std::string> kGal = {"1C", "1A", "1B", "1X", "1Z"};
  static const std::vector<std::string> kBds = {"2I", "2Q", "2X"};
  static const std::vector<std::string> kQzs = {"1C", "1S", "1L", "1X"};
  static const std::vector<std::string> kSbs = {"1C"};
  switch (s) {
    case System::kGps: return kGps;
    case System::kGlonass: return kGlo;
    case System::kGalileo: return kGal;
    case System::kBeidou: return kBds;
    case System::kQzss: return kQzs;
    case System::kSbas: return kSbs;
  }
  return kSbs;
}

// Column of each of C/L/D/S of the chosen code in a satellite record (-1: absent).
struct Band1Columns {
  int c = -1, l = -1, d = -1, s = -1;
};

struct TimeSystem {
  TimeNs offset_to_gpst_ns = 0;
};

Status parseHeader(LineReader& in, ObservationHeader* h, TimeSystem* ts) {
  std::string line;
  bool first = true;
  System pending_sys = System::kGps;
  int pending_left = 0;  // obs types still to read on continuation lines
  while (in.next(&line)) {
    const std::string_view label = rinex::headerLabel(line);
    if (first) {
      first = false;
      if (label != "RINEX VERSION / TYPE") return in.failure("first line is not 'RINEX VERSION / TYPE'");
      std::optional<double> v;
      if (!parseReal(field(line, 0, 9), &v) || !v) return in.failure("malformed RINEX version");
      h->version = *v;
      if (h->version < 3.0 || h->version >= 4.0) {
        return in.failure("RINEX version " + std::to_string(h->version).substr(0, 4) +
                          " observation files are not supported (3.0x only)");
      }
      if (field(line, 20, 1) != "O") return in.failure("not an observation file (type '" + std::string(field(line, 20, 1)) + "')");
      const std::string_view sys = field(line, 40, 1);
      h->file_system = sys.empty() || sys == " " ? 'G' : sys[0];
      continue;
    }
    if (pending_left > 0) {
      if (label != "SYS / # / OBS TYPES" || field(line, 0, 1) != " ") return in.failure("missing continuation of SYS / # / OBS TYPES");
      for (int k = 0; k < 13 && pending_left > 0; ++k, --pending_left) {
        const std::string t(field(line, 7 + 4 * k, 3));
        if (t.size() != 3 || t[0] == ' ') return in.failure("malformed observation type '" + t + "'");
        h->obs_types[indexOf(pending_sys)].push_back(t);
      }
      continue;
    }
    if (label == "END OF HEADER") return Status::Ok();
    if (label == "SYS / # / OBS TYPES") {
      System s;
      if (line.empty() || !rinex::systemFromLetter(line[0], &s)) return in.failure("unknown system in SYS / # / OBS TYPES");
      std::optional<long long> n;
      if (!parseInt(field(line, 3, 3), &n) || !n || *n < 1 || *n > 99) return in.failure("malformed number of observation types");
      pending_sys = s;
      pending_left = static_cast<int>(*n);
      h->obs_types[indexOf(s)].clear();
      for (int k = 0; k < 13 && pending_left > 0; ++k, --pending_left) {
        const std::string t(field(line, 7 + 4 * k, 3));
        if (t.size() != 3 || t[0] == ' ') return in.failure("malformed observation type '" + t + "'");
        h->obs_types[indexOf(s)].push_back(t);
      }
    } else if (label == "APPROX POSITION XYZ") {
      for (int k = 0; k < 3; ++k) {
        std::optional<double> v;
        if (!parseReal(field(line, 14 * k, 14), &v)) return in.failure("malformed APPROX POSITION XYZ");
        h->approx_p_e_m[k] = v.value_or(0.0);
      }
    } else if (label == "INTERVAL") {
      std::optional<double> v;
      if (!parseReal(field(line, 0, 10), &v)) return in.failure("malformed INTERVAL");
      if (v && *v > 0.0) h->interval_s = *v;
    } else if (label == "TIME OF FIRST OBS") {
      const std::string_view t = field(line, 48, 3);
      if (t == "BDT") {
        ts->offset_to_gpst_ns = kGpstMinusBdtNs;
      } else if (!(rinex::isBlank(t) || t == "GPS" || t == "GAL")) {
        return in.failure("time system '" + std::string(t) + "' not supported (GPS, GAL, BDT)");
      }
    }
  }
  if (!in.error().empty()) return in.failure(in.error());
  return in.failure("no 'END OF HEADER' (file ends in the header)");
}

void chooseBand1(ObservationHeader* h, std::array<Band1Columns, kNumSystems>* cols) {
  for (int s = 0; s < kNumSystems; ++s) {
    std::vector<std::string>& types = h->obs_types[s];
    // RINEX 3.02 and older wrote BeiDou B1I as band "1" (3.03 renamed it 2).
    if (static_cast<System>(s) == System::kBeidou && h->version <= 3.02 + 1e-9) {
      for (std::string& t : types) {
        if (t[1] == '1') t[1] = '2';
      }
    }
    for (const std::string& code : band1Preferences(static_cast<System>(s))) {
      int c = -1;
      for (std::size_t k = 0; k < types.size(); ++k) {
        if (types[k] == "C" + code) c = static_cast<int>(k);
      }
      if (c < 0) continue;
      h->band1_code[s] = code;
      Band1Columns& col = (*cols)[s];
      col.c = c;
      for (std::size_t k = 0; k < types.size(); ++k) {
        if (types[k] == "L" + code) col.l = static_cast<int>(k);
        if (types[k] == "D" + code) col.d = static_cast<int>(k);
        if (types[k] == "S" + code) col.s = static_cast<int>(k);
      }
      break;
    }
  }
}

// One 16-column observation field of a satellite record: F14.3 + LLI + SSI.
bool readValue(std::string_view rec, int index, double* value, int* lli) {
  if (index < 0) return true;
  const std::size_t start = 3 + 16 * static_cast<std::size_t>(index);
  std::optional<double> v;
  if (!parseReal(field(rec, start, 14), &v)) return false;
  if (v && *v != 0.0) *value = *v;  // 0.0 = not observed (RINEX 3.05 A.3)
  if (lli != nullptr) {
    const std::string_view l = field(rec, start + 14, 1);
    if (!l.empty() && l[0] >= '0' && l[0] <= '9') *lli = l[0] - '0';
  }
  return true;
}

// Parses "> yyyy mm dd hh mm ss.sssssss  f nnn  [clock]".
bool parseEpochLine(std::string_view line, TimeNs* t, int* flag, int* nsat, double* clock, std::string* why) {
  std::optional<long long> y, mo, d, hh, mi, f, n;
  std::optional<double> sec, clk;
  if (!parseInt(field(line, 2, 4), &y) || !parseInt(field(line, 6, 3), &mo) || !parseInt(field(line, 9, 3), &d) ||
      !parseInt(field(line, 12, 3), &hh) || !parseInt(field(line, 15, 3), &mi) || !parseReal(field(line, 18, 11), &sec) ||
      !parseInt(field(line, 29, 3), &f) || !parseInt(field(line, 32, 3), &n) || !parseReal(field(line, 41, 15), &clk)) {
    *why = "malformed epoch line";
    return false;
  }
  if (!f || !n || *f < 0 || *f > 6 || *n < 0 || *n > 999) {
    *why = "malformed epoch flag or satellite count";
    return false;
  }
  *flag = static_cast<int>(*f);
  *nsat = static_cast<int>(*n);
  *clock = clk.value_or(std::numeric_limits<double>::quiet_NaN());
  if (*flag >= 2 && *flag <= 5 && !y) return true;  // event records may omit the time
  if (!y || !mo || !d || !hh || !mi || !sec || *sec < 0.0 || *sec >= 61.0) {
    *why = "malformed epoch time";
    return false;
  }
  if (!calendarToNs(static_cast<int>(*y), static_cast<int>(*mo), static_cast<int>(*d), static_cast<int>(*hh),
                    static_cast<int>(*mi), secondsToNs(*sec), t)) {
    *why = "invalid epoch date";
    return false;
  }
  return true;
}

}  // namespace

Result<ObservationFile> readRinexObs(const std::string& path) {
  LineReader in(path);
  if (!in.isOpen()) return Status(StatusCode::kIoError, "cannot open '" + path + "'");
  ObservationFile file;
  TimeSystem ts;
  if (Status s = parseHeader(in, &file.header, &ts); !s.ok()) return s;
  std::array<Band1Columns, kNumSystems> cols;
  chooseBand1(&file.header, &cols);

  std::string line;
  bool have_line = false;
  auto warn = [&](const std::string& what) { file.warnings.push_back("line " + std::to_string(in.lineNumber()) + ": " + what); };
  while (have_line || in.next(&line)) {
    have_line = false;
    if (line.empty() || line[0] != '>') {
      if (!rinex::isBlank(line)) warn("expected an epoch line ('>'), skipped");
      continue;
    }
    TimeNs t = 0;
    int flag = 0, nsat = 0;
    double clock = 0.0;
    std::string why;
    if (!parseEpochLine(line, &t, &flag, &nsat, &clock, &why)) {
      warn(why + ", epoch skipped");
      continue;
    }
    ObservationEpoch epoch;
    epoch.t_ns = t + ts.offset_to_gpst_ns;
    epoch.flag = flag;
    epoch.receiver_clock_offset_s = clock;
    bool keep = flag <= 1;
    bool broken = false;
    for (int k = 0; k < nsat; ++k) {
      if (!in.next(&line)) {
        warn("file ends inside an epoch, epoch dropped");
        keep = false;
        break;
      }
      if (!line.empty() && line[0] == '>') {  // fewer records than announced
        warn("epoch has fewer records than its count, epoch dropped");
        have_line = true;
        keep = false;
        broken = true;
        break;
      }
      if (!keep) continue;  // special / cycle-slip records
      SatelliteObservation obs;
      if (!rinex::parseSatelliteId(field(line, 0, 3), &obs.sat)) {
        warn("malformed satellite id, record skipped");
        continue;
      }
      const Band1Columns& c = cols[indexOf(obs.sat.system)];
      if (c.c < 0) continue;
      if (!readValue(line, c.c, &obs.pseudorange_m, nullptr) || !readValue(line, c.l, &obs.carrier_cycles, &obs.lli) ||
          !readValue(line, c.d, &obs.doppler_hz, nullptr) || !readValue(line, c.s, &obs.cn0_dbhz, nullptr)) {
        warn("malformed observation value, satellite skipped");
        continue;
      }
      if (std::isnan(obs.pseudorange_m) && std::isnan(obs.carrier_cycles)) continue;
      epoch.sats.push_back(obs);
    }
    if (!in.error().empty()) return in.failure(in.error());
    if (keep && !broken) {
      if (!file.epochs.empty() && epoch.t_ns <= file.epochs.back().t_ns) {
        warn("epoch time not after the previous one, epoch skipped");
      } else {
        file.epochs.push_back(std::move(epoch));
      }
    }
  }
  if (!in.error().empty()) return in.failure(in.error());
  if (file.epochs.empty()) return in.failure("no observation epoch");
  return file;
}

}  // namespace rtfgo::gnss

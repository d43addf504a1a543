#include "gnss/rinex_obs_v2.h"

#include <cmath>
#include <limits>
#include <optional>

#include "gnss/gnss_time.h"
#include "gnss/rinex_text.h"

namespace rtfgo::gnss::rinex {

namespace {

struct Columns {
  int c = -1, l = -1, d = -1, s = -1;
};

Status parseHeader(LineReader& in, ObservationHeader* h, std::vector<std::string>* types, TimeNs* offset_ns) {
  std::string line;
  bool first = true;
  int pending = 0;
  while (in.next(&line)) {
    const std::string_view label = headerLabel(line);
    if (first) {
      first = false;
      std::optional<double> v;
      if (label != "RINEX VERSION / TYPE" || !parseReal(field(line, 0, 9), &v) || !v) {
        return in.failure("first line is not a valid 'RINEX VERSION / TYPE'");
      }
      h->version = *v;
      if (field(line, 20, 1) != "O") return in.failure("not an observation file");
      const std::string_view sys = field(line, 40, 1);
      h->file_system = sys.empty() || sys == " " ? 'G' : sys[0];
      continue;
    }
    if (pending > 0) {
      if (label != "# / TYPES OF OBSERV") return in.failure("missing continuation of # / TYPES OF OBSERV");
      for (int k = 0; k < 9 && pending > 0; ++k, --pending) types->push_back(std::string(field(line, 10 + 6 * k, 2)));
      continue;
    }
    if (label == "END OF HEADER") {
      if (types->empty()) return in.failure("no '# / TYPES OF OBSERV' before END OF HEADER");
      return Status::Ok();
    }
    if (label == "# / TYPES OF OBSERV") {
      std::optional<long long> n;
      if (!parseInt(field(line, 0, 6), &n) || !n || *n < 1 || *n > 99)
        return in.failure("malformed number of observation types");
      pending = static_cast<int>(*n);
      types->clear();
      for (int k = 0; k < 9 && pending > 0; ++k, --pending) types->push_back(std::string(field(line, 10 + 6 * k, 2)));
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
        *offset_ns = kGpstMinusBdtNs;
      } else if (!(isBlank(t) || t == "GPS" || t == "GAL")) {
        return in.failure("time system '" + std::string(t) + "' not supported (GPS, GAL, BDT)");
      }
    }
  }
  if (!in.error().empty()) return in.failure(in.error());
  return in.failure("no 'END OF HEADER' (file ends in the header)");
}

}  // namespace

Result<ObservationFile> readRinexObsVersion2(const std::string& path) {
  LineReader in(path);
  if (!in.isOpen()) return Status(StatusCode::kIoError, "cannot open '" + path + "'");
  ObservationFile file;
  std::vector<std::string> types;
  TimeNs offset_ns = 0;
  if (Status s = parseHeader(in, &file.header, &types, &offset_ns); !s.ok()) return s;
  Columns col;
  for (std::size_t k = 0; k < types.size(); ++k) {
    const int i = static_cast<int>(k);
    if (types[k] == "C1") col.c = i;
    if (types[k] == "P1" && col.c < 0) col.c = i;
    if (types[k] == "L1") col.l = i;
    if (types[k] == "D1") col.d = i;
    if (types[k] == "S1") col.s = i;
  }
  const std::string band1 = col.c >= 0 && types[col.c] == "C1" ? "1C" : (col.c >= 0 ? "1P" : "");
  for (int s = 0; s < kNumSystems; ++s) {
    for (const std::string& t : types) file.header.obs_types[s].push_back(t);
    if (static_cast<System>(s) != System::kBeidou) file.header.band1_code[s] = band1;
  }
  auto warn = [&](const std::string& what) {
    if (file.warnings.size() < file.kMaxWarnings) {
      file.warnings.push_back("line " + std::to_string(in.lineNumber()) + ": " + what);
    } else {
      ++file.warnings_suppressed;
    }
  };
  const int lines_per_sat = (static_cast<int>(types.size()) + 4) / 5;
  std::string line;
  while (in.next(&line)) {
    if (isBlank(line)) continue;
    std::optional<long long> yy, mo, dd, hh, mi, flag, n;
    std::optional<double> sec, clock;
    if (!parseInt(field(line, 1, 2), &yy) || !parseInt(field(line, 4, 2), &mo) || !parseInt(field(line, 7, 2), &dd) ||
        !parseInt(field(line, 10, 2), &hh) || !parseInt(field(line, 13, 2), &mi) ||
        !parseReal(field(line, 15, 11), &sec) || !parseInt(field(line, 28, 1), &flag) ||
        !parseInt(field(line, 29, 3), &n) || !flag || !n || *flag < 0 || *flag > 6 || *n < 0 || *n > 999 ||
        !parseReal(field(line, 68, 12), &clock)) {
      warn("malformed epoch line, skipped");
      continue;
    }
    if (*flag >= 2 && *flag <= 5) {  // special records follow; the count is lines
      for (long long k = 0; k < *n && in.next(&line); ++k) {
      }
      continue;
    }
    ObservationEpoch epoch;
    TimeNs t = 0;
    if (!yy || !mo || !dd || !hh || !mi || !sec || *sec < 0.0 || *sec >= 61.0 ||
        !calendarToNs(static_cast<int>(*yy < 80 ? 2000 + *yy : 1900 + *yy), static_cast<int>(*mo),
                      static_cast<int>(*dd), static_cast<int>(*hh), static_cast<int>(*mi), secondsToNs(*sec), &t)) {
      warn("malformed epoch time, skipped");
      continue;
    }
    epoch.t_ns = t + offset_ns;
    epoch.flag = static_cast<int>(*flag);
    epoch.receiver_clock_offset_s = clock.value_or(std::numeric_limits<double>::quiet_NaN());
    // Satellite list: 12 per line, continuation lines from column 32.
    std::vector<SatelliteId> sats;
    bool ok = true;
    for (int k = 0; k < *n && ok; ++k) {
      if (k > 0 && k % 12 == 0) ok = in.next(&line);
      SatelliteId id;
      if (ok && !parseSatelliteId(field(line, 32 + 3 * (k % 12), 3), &id, 'G')) ok = false;
      sats.push_back(id);
    }
    if (!ok) {
      warn("malformed satellite list, epoch skipped");
      continue;
    }
    bool truncated = false;
    for (const SatelliteId& id : sats) {
      SatelliteObservation obs;
      obs.sat = id;
      bool good = true;
      for (int l = 0; l < lines_per_sat; ++l) {
        if (!in.next(&line)) {
          truncated = true;
          break;
        }
        for (int k = 0; k < 5; ++k) {
          const int index = 5 * l + k;
          double* target = index == col.c   ? &obs.pseudorange_m
                           : index == col.l ? &obs.carrier_cycles
                           : index == col.d ? &obs.doppler_hz
                           : index == col.s ? &obs.cn0_dbhz
                                            : nullptr;
          if (target == nullptr) continue;
          std::optional<double> v;
          if (!parseReal(field(line, 16 * k, 14), &v)) good = false;
          if (v && *v != 0.0) *target = *v;
          if (index == col.l) {
            const std::string_view lli = field(line, 16 * k + 14, 1);
            if (!lli.empty() && lli[0] >= '0' && lli[0] <= '9') obs.lli = lli[0] - '0';
          }
        }
      }
      if (truncated) break;
      if (!good) {
        warn("malformed observation value, satellite skipped");
        continue;
      }
      if (std::isnan(obs.pseudorange_m) && std::isnan(obs.carrier_cycles)) continue;
      if (obs.sat.system == System::kBeidou) continue;  // RINEX 2 has no agreed BeiDou band names
      epoch.sats.push_back(obs);
    }
    if (!in.error().empty()) return in.failure(in.error());
    if (truncated) {
      warn("file ends inside an epoch, epoch dropped");
      break;
    }
    if (epoch.flag > 1) continue;  // 6: cycle-slip records
    if (!file.epochs.empty() && epoch.t_ns <= file.epochs.back().t_ns) {
      warn("epoch time not after the previous one, epoch skipped");
      continue;
    }
    file.epochs.push_back(std::move(epoch));
  }
  if (!in.error().empty()) return in.failure(in.error());
  if (file.epochs.empty()) return in.failure("no observation epoch");
  return file;
}

}  // namespace rtfgo::gnss::rinex

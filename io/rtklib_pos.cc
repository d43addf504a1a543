#include "rtfgo/io/rtklib_pos.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

#include "io/csv_util.h"
#include "io/gps_time.h"

namespace rtfgo::io {

namespace {

enum class TimeSystem { kGpst, kUtc, kJst };

constexpr double kMaxSdM = 1.0e5;        // position sd / cross-term sqrt above this is garbage
constexpr double kMaxSpeedMps = 1.0e4;   // velocity (and its sd) above this is garbage

double signedSquare(double s) { return s < 0.0 ? -s * s : s * s; }
double signedSqrt(double c) { return c < 0.0 ? -std::sqrt(-c) : std::sqrt(c); }

bool isPositiveDefinite(const Eigen::Matrix3d& c) {
  Eigen::LLT<Eigen::Matrix3d> llt(c);
  return llt.info() == Eigen::Success && llt.matrixLLT().diagonal().minCoeff() > 0.0;
}

// Inspects a '%' line. Returns a non-OK status for output forms we do not read.
Status inspectHeader(std::string_view line, TimeSystem* ts) {
  const bool is_column_header = line.find("latitude(") != std::string_view::npos ||
                                line.find("x-ecef") != std::string_view::npos ||
                                line.find("e-baseline") != std::string_view::npos;
  if (!is_column_header) return Status::Ok();
  if (line.find("x-ecef") != std::string_view::npos) {
    return Status(StatusCode::kParseError, "unsupported RTKLIB output: ECEF (x-ecef); export lat/lon/height");
  }
  if (line.find("e-baseline") != std::string_view::npos) {
    return Status(StatusCode::kParseError, "unsupported RTKLIB output: ENU baseline; export lat/lon/height");
  }
  if (line.find("latitude(d'") != std::string_view::npos) {
    return Status(StatusCode::kParseError, "unsupported RTKLIB output: deg-min-sec; export degrees");
  }
  const std::vector<std::string_view> tok = splitWhitespace(line.substr(1));
  if (!tok.empty() && tok[0] == "UTC") *ts = TimeSystem::kUtc;
  if (!tok.empty() && tok[0] == "JST") *ts = TimeSystem::kJst;
  return Status::Ok();
}

// Time columns -> GPS ns. `tok` has at least 2 entries.
bool parseTime(const std::vector<std::string_view>& tok, TimeSystem ts, TimeNs* t_ns) {
  TimeNs t = 0;
  if (tok[0].find('/') != std::string_view::npos || tok[0].find('-', 1) != std::string_view::npos) {
    CivilDate d;
    TimeNs sod = 0;
    if (!parseDateYmd(tok[0], &d) || !parseClock(tok[1], &sod)) return false;
    t = gpsNsFromCalendar(d, sod);
  } else {
    long long week = 0;
    TimeNs tow = 0;
    if (!parseInt64(tok[0], &week) || week < 0 || week > 9999 || !parseSecondsToNs(tok[1], &tow) || tow < 0 ||
        tow >= kNsPerWeek) {
      return false;
    }
    t = gpsNsFromWeekTow(week, tow);
  }
  if (ts == TimeSystem::kGpst) {
    *t_ns = t;
    return true;
  }
  if (ts == TimeSystem::kJst) t -= 9 * 3600 * kNsPerS;  // JST -> UTC
  // The stamp is UTC: find its date by day counting, add GPS - UTC at that date.
  const CivilDate utc = civilFromDays(daysFromCivil(CivilDate{1980, 1, 6}) + t / kNsPerDay);
  *t_ns = t + gpsMinusUtcSeconds(utc) * kNsPerS;
  return true;
}

}  // namespace

Eigen::Matrix3d enuCovFromRtklibSd(double sdn, double sde, double sdu, double sdne, double sdeu, double sdun) {
  Eigen::Matrix3d c;
  const double en = signedSquare(sdne), eu = signedSquare(sdeu), nu = signedSquare(sdun);
  c << sde * sde, en, eu,  //
      en, sdn * sdn, nu,   //
      eu, nu, sdu * sdu;
  return c;
}

Eigen::Matrix<double, 6, 1> rtklibSdFromEnuCov(const Eigen::Matrix3d& cov) {
  Eigen::Matrix<double, 6, 1> sd;
  sd << std::sqrt(std::max(0.0, cov(1, 1))), std::sqrt(std::max(0.0, cov(0, 0))),
      std::sqrt(std::max(0.0, cov(2, 2))), signedSqrt(0.5 * (cov(0, 1) + cov(1, 0))),
      signedSqrt(0.5 * (cov(0, 2) + cov(2, 0))), signedSqrt(0.5 * (cov(1, 2) + cov(2, 1)));
  return sd;
}

Result<std::vector<GnssFix>> readRtklibPos(const std::string& path, ReadReport* report) {
  ReadReport local;
  ReadReport& rep = report != nullptr ? *report : local;
  rep = ReadReport{};
  LineReader reader(path);
  if (!reader.isOpen()) return Status(StatusCode::kIoError, "cannot open .pos file '" + path + "'");

  TimeSystem ts = TimeSystem::kGpst;
  std::vector<GnssFix> fixes;
  std::string line;
  while (reader.next(&line)) {
    const std::string_view t = trim(line);
    if (t.empty()) continue;
    if (t.front() == '%') {
      const Status st = inspectHeader(t, &ts);
      if (!st.ok()) return Status(st.code(), "'" + path + "': " + st.message());
      continue;
    }
    ++rep.lines;
    const std::size_t n = reader.lineNumber();
    auto skip = [&](const std::string& why) {
      ++rep.skipped;
      addWarning(&rep, n, why);
    };
    const std::vector<std::string_view> tok = splitWhitespace(t);
    if (tok.size() < 13) {
      skip("expected at least 13 columns, got " + std::to_string(tok.size()));
      continue;
    }
    GnssFix fix;
    if (!parseTime(tok, ts, &fix.t_ns)) {
      skip("bad time '" + std::string(tok[0].substr(0, 24)) + " " + std::string(tok[1].substr(0, 24)) + "'");
      continue;
    }
    double v[11];  // lat lon h Q ns sdn sde sdu sdne sdeu sdun
    bool ok = true;
    for (int k = 0; k < 11 && ok; ++k) ok = parseFiniteDouble(tok[2 + k], &v[k]);
    if (!ok) {
      skip("malformed or non-finite number");
      continue;
    }
    fix.lat_deg = v[0];
    fix.lon_deg = v[1];
    fix.h_m = v[2];
    if (std::fabs(fix.lat_deg) > 90.0 || std::fabs(fix.lon_deg) > 180.0 || std::fabs(fix.h_m) > 1.0e5) {
      skip("position out of range");
      continue;
    }
    if (v[3] != std::floor(v[3]) || v[3] < 1.0 || v[3] > 6.0) {
      skip("quality Q not in 1..6");
      continue;
    }
    fix.quality = static_cast<int>(v[3]);
    if (v[4] != std::floor(v[4]) || v[4] < 0.0 || v[4] > 1000.0) {
      skip("bad satellite count");
      continue;
    }
    fix.num_sats = static_cast<int>(v[4]);
    if (!(v[5] > 0.0 && v[6] > 0.0 && v[7] > 0.0)) {
      skip("sdn/sde/sdu must be > 0");
      continue;
    }
    if (std::max({v[5], v[6], v[7], std::fabs(v[8]), std::fabs(v[9]), std::fabs(v[10])}) > kMaxSdM) {
      skip("position sd implausible (> 1e5 m)");
      continue;
    }
    fix.cov_enu_m2 = enuCovFromRtklibSd(v[5], v[6], v[7], v[8], v[9], v[10]);
    if (!isPositiveDefinite(fix.cov_enu_m2)) {
      skip("position covariance not positive definite");
      continue;
    }
    if (tok.size() >= 24) {
      double w[9];  // vn ve vu sdvn sdve sdvu sdvne sdveu sdvun
      bool vok = true;
      for (int k = 0; k < 9 && vok; ++k) vok = parseFiniteDouble(tok[15 + k], &w[k]);
      const Eigen::Matrix3d cv = vok ? enuCovFromRtklibSd(w[3], w[4], w[5], w[6], w[7], w[8]) : Eigen::Matrix3d();
      if (!vok) {
        addWarning(&rep, n, "malformed velocity columns; velocity ignored");
      } else if (std::max({std::fabs(w[0]), std::fabs(w[1]), std::fabs(w[2])}) > kMaxSpeedMps ||
                 std::max({w[3], w[4], w[5], std::fabs(w[6]), std::fabs(w[7]), std::fabs(w[8])}) > kMaxSpeedMps) {
        addWarning(&rep, n, "velocity or its sd implausible (> 1e4 m/s); velocity ignored");
      } else if (!(w[3] > 0.0 && w[4] > 0.0 && w[5] > 0.0) || !isPositiveDefinite(cv)) {
        addWarning(&rep, n, "velocity sd <= 0 or covariance not positive definite; velocity ignored");
      } else {
        fix.has_velocity = true;
        fix.v_enu_mps = Eigen::Vector3d(w[1], w[0], w[2]);
        fix.cov_v_enu_m2ps2 = cv;
      }
    } else if (tok.size() > 15) {
      addWarning(&rep, n, "incomplete velocity columns; velocity ignored");
    }
    if (!fixes.empty() && fix.t_ns <= fixes.back().t_ns) {
      skip(fix.t_ns == fixes.back().t_ns ? "duplicate time stamp" : "time goes backwards");
      continue;
    }
    fixes.push_back(fix);
    ++rep.accepted;
  }
  if (fixes.empty()) {
    return Status(StatusCode::kParseError,
                  "'" + path + "' has no valid fix (" + std::to_string(rep.lines) + " data lines)");
  }
  return fixes;
}

}  // namespace rtfgo::io

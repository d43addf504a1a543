#include "io/nmea_writer.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "io/estimate_writers.h"
#include "io/gps_time.h"

namespace rtfgo::io {
namespace {

constexpr double kKnotsPerMps = 3600.0 / 1852.0;  // 1 knot = 1852 m/h
constexpr double kRadToDeg = 180.0 / M_PI;

// UTC calendar of a GPS time rounded to 10 ms (the hhmmss.ss resolution).
struct UtcStamp {
  CivilDate date;
  long long centis_of_day = 0;
};

UtcStamp utcOf(TimeNs t_gps_ns) {
  static const std::int64_t kGpsEpochDays = daysFromCivil(CivilDate{1980, 1, 6});
  const auto dateOf = [](TimeNs t) {
    TimeNs day = t / kNsPerDay;
    if (t % kNsPerDay < 0) --day;
    return civilFromDays(kGpsEpochDays + day);
  };
  // GPS - UTC is a function of the UTC date: evaluate it at the date of a first
  // guess (the current 18 s), then at the date it gives.
  int leap_s = gpsMinusUtcSeconds(dateOf(t_gps_ns - 18 * kNsPerS));
  leap_s = gpsMinusUtcSeconds(dateOf(t_gps_ns - leap_s * kNsPerS));
  const TimeNs t_utc = t_gps_ns - leap_s * kNsPerS;
  const TimeNs unit = 10000000;  // 10 ms
  TimeNs q = t_utc / unit, r = t_utc % unit;
  if (r < 0) {
    r += unit;
    --q;
  }
  if (2 * r >= unit) ++q;
  const TimeNs rounded = q * unit;
  UtcStamp s;
  s.date = dateOf(rounded);
  TimeNs ns_of_day = rounded % kNsPerDay;
  if (ns_of_day < 0) ns_of_day += kNsPerDay;
  s.centis_of_day = ns_of_day / unit;
  return s;
}

std::string clockField(const UtcStamp& s) {
  const long long sec = s.centis_of_day / 100;
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%02lld%02lld%02lld.%02lld", sec / 3600, (sec / 60) % 60, sec % 60,
                s.centis_of_day % 100);
  return buf;
}

// ddmm.mmmmmmm,H (lat) or dddmm.mmmmmmm,H (lon), minutes rounded before the split
// so 59.99999999' carries into the degrees.
std::string angleField(double deg, bool is_lat) {
  const char hemi = is_lat ? (deg < 0 ? 'S' : 'N') : (deg < 0 ? 'W' : 'E');
  const long long units = std::llround(std::fabs(deg) * 60.0 * 1e7);  // 1e-7 minute
  const long long whole_deg = units / (60LL * 10000000LL);
  const long long min_units = units % (60LL * 10000000LL);
  char buf[48];
  std::snprintf(buf, sizeof(buf), is_lat ? "%02lld%02lld.%07lld,%c" : "%03lld%02lld.%07lld,%c", whole_deg,
                min_units / 10000000LL, min_units % 10000000LL, hemi);
  return buf;
}

std::string fixed(double v, int decimals) {
  char buf[48];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

// NMEA GGA quality of an RTKLIB class (rtklib.h SOLQ_* -> NMEA 0183 GGA field 6).
int ggaQuality(int rtklib_q) {
  switch (rtklib_q) {
    case 1: return 4;  // RTK fixed
    case 2: return 5;  // RTK float
    case 3:
    case 4: return 2;   // SBAS / DGPS: differential
    default: return 1;  // single point, PPP
  }
}

char rmcMode(int gga_quality) {
  switch (gga_quality) {
    case 4: return 'R';
    case 5: return 'F';
    case 2: return 'D';
    default: return 'A';
  }
}

bool hasSolution(const Estimate& e) {
  return (e.status == EstimateStatus::kFused || e.status == EstimateStatus::kPropagating) && std::isfinite(e.lat_deg) &&
         std::isfinite(e.lon_deg) && std::isfinite(e.h_m);
}

}  // namespace

std::string nmeaFrame(const std::string& payload) {
  unsigned char sum = 0;
  for (const char c : payload) sum ^= static_cast<unsigned char>(c);
  char tail[8];
  std::snprintf(tail, sizeof(tail), "*%02X\r\n", sum);
  return "$" + payload + tail;
}

std::string nmeaSentences(const Estimate& e, const NmeaOptions& options) {
  const UtcStamp utc = utcOf(e.t_ns);
  const std::string hms = clockField(utc);
  char date[16];
  std::snprintf(date, sizeof(date), "%02d%02d%02d", utc.date.day, utc.date.month, utc.date.year % 100);
  const std::string& tk = options.talker;
  if (!hasSolution(e)) {
    return nmeaFrame(tk + "GGA," + hms + ",,,,,0,,,,M,,M,,") +
           nmeaFrame(tk + "RMC," + hms + ",V,,,,,,," + date + ",,,N");
  }
  const int q = ggaQuality(rtklibQualityOf(e));
  const std::string pos = angleField(e.lat_deg, true) + "," + angleField(e.lon_deg, false);
  std::string out =
      nmeaFrame(tk + "GGA," + hms + "," + pos + "," + std::to_string(q) + ",,," + fixed(e.h_m, 4) + ",M,0.0,M,,");
  // Course: clockwise from north of the ENU velocity (v_w: E, N, U).
  const double speed_mps = std::hypot(e.v_w.x(), e.v_w.y());
  double course_deg = std::atan2(e.v_w.x(), e.v_w.y()) * kRadToDeg;
  if (course_deg < 0) course_deg += 360.0;
  out += nmeaFrame(tk + "RMC," + hms + ",A," + pos + "," + fixed(speed_mps * kKnotsPerMps, 3) + "," +
                   fixed(course_deg, 2) + "," + date + ",,," + rmcMode(q));
  // Horizontal error ellipse: eigen-decomposition of the EN block; the orientation
  // is the semi-major axis' angle from north, clockwise, in [0, 180).
  Eigen::Matrix2d C_en;
  C_en << e.cov_p_m2(0, 0), e.cov_p_m2(0, 1), e.cov_p_m2(1, 0), e.cov_p_m2(1, 1);
  C_en = 0.5 * (C_en + C_en.transpose());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(C_en);
  const Eigen::Vector2d major_en = es.eigenvectors().col(1);
  double orient_deg = std::atan2(major_en.x(), major_en.y()) * kRadToDeg;
  if (orient_deg < 0) orient_deg += 180.0;
  if (orient_deg >= 180.0) orient_deg -= 180.0;
  const auto sd = [](double var) { return std::sqrt(std::max(0.0, var)); };
  out +=
      nmeaFrame(tk + "GST," + hms + ",," + fixed(sd(es.eigenvalues()(1)), 4) + "," + fixed(sd(es.eigenvalues()(0)), 4) +
                "," + fixed(orient_deg, 2) + "," + fixed(sd(e.cov_p_m2(1, 1)), 4) + "," +
                fixed(sd(e.cov_p_m2(0, 0)), 4) + "," + fixed(sd(e.cov_p_m2(2, 2)), 4));
  return out;
}

Status writeNmea(const std::string& path, const std::vector<Estimate>& estimates, const NmeaOptions& options) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return Status(StatusCode::kIoError, "cannot write '" + path + "'");
  for (const Estimate& e : estimates) out << nmeaSentences(e, options);
  out.close();
  if (!out) return Status(StatusCode::kIoError, "error writing '" + path + "'");
  return Status::Ok();
}

}  // namespace rtfgo::io

#include "rtfgo/io/nmea.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "io/csv_util.h"
#include "io/gps_time.h"
#include "io/nmea_sentence.h"

namespace rtfgo::io {

namespace {

using nmea::Gga;
using nmea::Gst;
using nmea::Pubx00;
using nmea::Rmc;
using nmea::Zda;

struct Epoch {
  TimeNs tod_ns = 0;
  std::size_t line = 0;  // first line of the epoch
  std::optional<Gga> gga;
  std::optional<Rmc> rmc;
  std::optional<Gst> gst;
  std::optional<Pubx00> pubx;
  std::optional<CivilDate> date;  // own date (RMC/ZDA), then the assigned one
};

constexpr double kDegToRad = M_PI / 180.0;
constexpr double kMaxSdM = 1.0e5;       // sigma above this is garbage
constexpr double kMaxSpeedMps = 1.0e4;  // speed above this is garbage

// Keeps the first sentence of each type in an epoch (e.g. GPGGA before GNGGA).
void store(Epoch* e, const nmea::Sentence& s) {
  if (const auto* g = std::get_if<Gga>(&s)) {
    if (!e->gga) e->gga = *g;
  } else if (const auto* r = std::get_if<Rmc>(&s)) {
    if (!e->rmc) e->rmc = *r;
    if (r->has_date && !e->date) e->date = r->date;
  } else if (const auto* t = std::get_if<Gst>(&s)) {
    if (!e->gst) e->gst = *t;
  } else if (const auto* z = std::get_if<Zda>(&s)) {
    if (!e->date) e->date = z->date;
  } else if (const auto* p = std::get_if<Pubx00>(&s)) {
    if (!e->pubx) e->pubx = *p;
  }
}

CivilDate addDays(const CivilDate& d, int n) { return civilFromDays(daysFromCivil(d) + n); }

// Gives every epoch a date: own date, else carried from neighbours with a
// day step where the time of day wraps by more than 12 h. False if no date.
bool assignDates(std::vector<Epoch>* epochs) {
  std::size_t k0 = 0;
  while (k0 < epochs->size() && !(*epochs)[k0].date) ++k0;
  if (k0 == epochs->size()) return false;
  constexpr TimeNs kHalfDay = 12 * 3600 * kNsPerS;
  CivilDate cur = *(*epochs)[k0].date;
  for (std::size_t i = k0 + 1; i < epochs->size(); ++i) {
    Epoch& e = (*epochs)[i];
    if (e.date) {
      cur = *e.date;
    } else {
      if (e.tod_ns < (*epochs)[i - 1].tod_ns - kHalfDay) cur = addDays(cur, 1);
      e.date = cur;
    }
  }
  cur = *(*epochs)[k0].date;
  for (std::size_t i = k0; i-- > 0;) {
    Epoch& e = (*epochs)[i];
    if (e.tod_ns > (*epochs)[i + 1].tod_ns + kHalfDay) cur = addDays(cur, -1);
    e.date = cur;
  }
  return true;
}

// Builds the fix of one epoch; returns an empty string on success, else why not.
std::string buildFix(const Epoch& e, int leap_seconds, ReadReport* rep, GnssFix* fix) {
  const bool pubx_ok = e.pubx && (e.pubx->nav_stat == "G3" || e.pubx->nav_stat == "D3");
  if (e.pubx && !pubx_ok) return "PUBX navStat " + e.pubx->nav_stat + " (no 3D fix)";
  if (e.gga) {
    switch (e.gga->quality) {
      case 4: fix->quality = 1; break;
      case 5: fix->quality = 2; break;
      case 2: fix->quality = 4; break;
      case 1: fix->quality = 5; break;
      default: return "GGA fix quality " + std::to_string(e.gga->quality) + " not usable";
    }
    fix->num_sats = e.gga->num_sats;
  } else if (pubx_ok) {
    fix->quality = e.pubx->nav_stat == "D3" ? 4 : 5;
    fix->num_sats = e.pubx->num_svs;
  } else {
    return "no GGA or PUBX,00 position";
  }
  if (pubx_ok && e.pubx->has_position) {
    fix->lat_deg = e.pubx->lat_deg;
    fix->lon_deg = e.pubx->lon_deg;
    fix->h_m = e.pubx->alt_ref_m;
  } else if (e.gga && e.gga->has_position && e.gga->has_altitude) {
    fix->lat_deg = e.gga->lat_deg;
    fix->lon_deg = e.gga->lon_deg;
    fix->h_m = e.gga->alt_msl_m + e.gga->geoid_sep_m;
    if (!e.gga->has_geoid_sep) addWarning(rep, e.line, "GGA without geoid separation: height taken as MSL");
  } else {
    return "no position in GGA/PUBX,00";
  }
  if (std::fabs(fix->h_m) > 1.0e5) return "height out of range";

  double sd_n = 0.0, sd_e = 0.0, sd_u = 0.0;
  const double hdop = (e.gga && e.gga->hdop > 0.0) ? e.gga->hdop : (e.pubx ? e.pubx->hdop : 0.0);
  if (e.gst && e.gst->sd_lat_m > 0.0 && e.gst->sd_lon_m > 0.0 && e.gst->sd_alt_m > 0.0) {
    sd_n = e.gst->sd_lat_m;
    sd_e = e.gst->sd_lon_m;
    sd_u = e.gst->sd_alt_m;
  } else if (e.pubx && e.pubx->h_acc_m > 0.0 && e.pubx->v_acc_m > 0.0) {
    sd_n = sd_e = e.pubx->h_acc_m / std::sqrt(2.0);
    sd_u = e.pubx->v_acc_m;
  } else if (hdop > 0.0) {
    sd_n = sd_e = kHdopSigmaHorizontalM * hdop;
    sd_u = kHdopSigmaVerticalM * hdop;
  } else {
    return "no accuracy information (GST, PUBX hAcc/vAcc or HDOP)";
  }
  if (std::max({sd_n, sd_e, sd_u}) > kMaxSdM) return "accuracy implausible (sd > 1e5 m)";
  fix->cov_enu_m2 = Eigen::Vector3d(sd_e * sd_e, sd_n * sd_n, sd_u * sd_u).asDiagonal();

  // Horizontal velocity: RMC (knots, course from true north) or PUBX (km/h).
  double sog_mps = 0.0, cog_deg = 0.0;
  bool has_h = false;
  if (e.rmc && e.rmc->valid && e.rmc->has_speed && (e.rmc->has_course || e.rmc->speed_mps == 0.0)) {
    sog_mps = e.rmc->speed_mps;
    cog_deg = e.rmc->has_course ? e.rmc->course_deg : 0.0;
    has_h = true;
  } else if (pubx_ok && e.pubx->has_speed) {
    sog_mps = e.pubx->sog_kmh / 3.6;
    cog_deg = e.pubx->cog_deg;
    has_h = true;
  }
  if (has_h && (sog_mps > kMaxSpeedMps || (pubx_ok && std::fabs(e.pubx->v_vel_down_mps) > kMaxSpeedMps))) {
    addWarning(rep, e.line, "speed implausible (> 1e4 m/s); velocity ignored");
    has_h = false;
  }
  if (has_h) {
    fix->has_velocity = true;
    const double c = cog_deg * kDegToRad;
    const bool has_vu = pubx_ok && e.pubx->has_v_vel;
    fix->v_enu_mps = Eigen::Vector3d(sog_mps * std::sin(c), sog_mps * std::cos(c), has_vu ? -e.pubx->v_vel_down_mps : 0.0);
    const double sd_vu = has_vu ? kNmeaVerticalSpeedSigmaMps : kNmeaNoVerticalSigmaMps;
    fix->cov_v_enu_m2ps2 = Eigen::Vector3d(kNmeaSpeedSigmaMps * kNmeaSpeedSigmaMps,
                                           kNmeaSpeedSigmaMps * kNmeaSpeedSigmaMps, sd_vu * sd_vu)
                               .asDiagonal();
  }
  // UTC calendar -> GPST: same day counting, plus the leap seconds.
  fix->t_ns = gpsNsFromCalendar(*e.date, e.tod_ns) + static_cast<TimeNs>(leap_seconds) * kNsPerS;
  return std::string();
}

}  // namespace

Result<std::vector<GnssFix>> readNmea(const std::string& path, ReadReport* report, int leap_seconds) {
  ReadReport local;
  ReadReport& rep = report != nullptr ? *report : local;
  rep = ReadReport{};
  if (leap_seconds < 0 || leap_seconds > 100) {
    return Status(StatusCode::kInvalidArgument, "leap_seconds must be in 0..100, got " + std::to_string(leap_seconds));
  }
  LineReader reader(path);
  if (!reader.isOpen()) return Status(StatusCode::kIoError, "cannot open NMEA file '" + path + "'");

  std::vector<Epoch> epochs;
  std::string line;
  while (reader.next(&line)) {
    if (trim(line).empty()) continue;
    ++rep.lines;
    const std::size_t n = reader.lineNumber();
    std::string_view payload;
    nmea::Sentence s;
    Status st = nmea::checkFrame(line, &payload);
    if (st.ok()) st = nmea::decodeSentence(payload, &s);
    if (!st.ok()) {
      ++rep.skipped;
      addWarning(&rep, n, st.message());
      continue;
    }
    TimeNs tod = 0;
    if (!nmea::sentenceTime(s, &tod)) continue;  // a sentence type we do not use
    if (epochs.empty() || epochs.back().tod_ns != tod) {
      epochs.emplace_back();
      epochs.back().tod_ns = tod;
      epochs.back().line = n;
    }
    store(&epochs.back(), s);
  }
  if (epochs.empty()) {
    return Status(StatusCode::kParseError, "'" + path + "' has no GGA/RMC/GST/ZDA/PUBX,00 sentence");
  }
  if (!assignDates(&epochs)) {
    return Status(StatusCode::kParseError, "'" + path + "' has no date (needs RMC or ZDA)");
  }
  std::vector<GnssFix> fixes;
  for (const Epoch& e : epochs) {
    GnssFix fix;
    const std::string why = buildFix(e, leap_seconds, &rep, &fix);
    if (!why.empty()) {
      ++rep.skipped;
      addWarning(&rep, e.line, "epoch skipped: " + why);
      continue;
    }
    if (!fixes.empty() && fix.t_ns <= fixes.back().t_ns) {
      ++rep.skipped;
      addWarning(&rep, e.line, fix.t_ns == fixes.back().t_ns ? "duplicate epoch time" : "epoch time goes backwards");
      continue;
    }
    fixes.push_back(fix);
    ++rep.accepted;
  }
  if (fixes.empty()) return Status(StatusCode::kParseError, "'" + path + "' has no usable fix");
  return fixes;
}

}  // namespace rtfgo::io

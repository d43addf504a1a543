// NMEA 0183 sentence framing, checksum and field decoding (one sentence at a
// time; epoch assembly is in rtfgo/io/nmea.h). Any talker ID is accepted (GP, GN,
// GL, GA, BD, ...). Decoded: GGA, RMC, GST, ZDA and u-blox PUBX,00.
//
// Field references: NMEA 0183 v4.10; u-blox 8 / M8 receiver description,
// "PUBX,00 (POSITION)" (altRef = height above the user datum ellipsoid,
// hAcc/vAcc accuracy estimates in m, vVel positive DOWN).
#pragma once

#include <string>
#include <string_view>
#include <variant>

#include "io/gps_time.h"
#include "rtfgo/status.h"
#include "rtfgo/time.h"

namespace rtfgo::io::nmea {

struct Gga {
  TimeNs tod_ns = 0;            // UTC ns of day
  bool has_position = false;
  double lat_deg = 0.0, lon_deg = 0.0;
  double alt_msl_m = 0.0;       // altitude above mean sea level (geoid), m
  bool has_altitude = false;
  double geoid_sep_m = 0.0;     // geoid above ellipsoid, m (h = alt + sep)
  bool has_geoid_sep = false;
  int quality = 0;              // 0 none, 1 GPS, 2 DGPS, 4 RTK fix, 5 RTK float, 6 DR, ...
  int num_sats = 0;
  double hdop = 0.0;            // 0 if absent
};

struct Rmc {
  TimeNs tod_ns = 0;
  bool valid = false;           // status 'A'
  bool has_speed = false;
  double speed_mps = 0.0;       // speed over ground (knots in the sentence)
  bool has_course = false;
  double course_deg = 0.0;      // course over ground, deg clockwise from true north
  bool has_date = false;
  CivilDate date;               // UTC date (ddmmyy; yy < 80 -> 20yy)
};

struct Gst {
  TimeNs tod_ns = 0;
  double sd_lat_m = 0.0, sd_lon_m = 0.0, sd_alt_m = 0.0;  // 0 if absent
};

struct Zda {
  TimeNs tod_ns = 0;
  CivilDate date;               // UTC date
};

struct Pubx00 {
  TimeNs tod_ns = 0;
  bool has_position = false;
  double lat_deg = 0.0, lon_deg = 0.0;
  double alt_ref_m = 0.0;       // height above the ellipsoid, m
  std::string nav_stat;         // NF DR G2 G3 D2 D3 RK TT
  double h_acc_m = 0.0, v_acc_m = 0.0;  // 0 if absent
  bool has_speed = false;
  double sog_kmh = 0.0, cog_deg = 0.0;
  bool has_v_vel = false;
  double v_vel_down_mps = 0.0;  // vertical velocity, positive down
  double hdop = 0.0;
  int num_svs = 0;
};

using Sentence = std::variant<std::monostate, Gga, Rmc, Gst, Zda, Pubx00>;  // monostate = not decoded

// Finds the sentence in `line` (from its last '$'), checks "*HH" and the XOR
// checksum; on success `payload` is the text between '$' and '*'.
Status checkFrame(std::string_view line, std::string_view* payload);

// Decodes a verified payload. Unknown sentence types give monostate and OK;
// a known type with malformed fields gives kParseError naming the field.
Status decodeSentence(std::string_view payload, Sentence* out);

// Time of day of a decoded sentence (false for monostate).
bool sentenceTime(const Sentence& s, TimeNs* tod_ns);

}  // namespace rtfgo::io::nmea

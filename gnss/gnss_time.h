// Time scales of the GNSS readers. Everything is GPST as rtfgo::TimeNs (ns
// since 1980-01-06 00:00:00 GPST, include/rtfgo/time.h).
//
//   BDT = GPST - 14 s, BDT week 0 starts 2006-01-01 00:00:00 BDT = GPS week 1356
//   (BDS-SIS-ICD-B1I-3.0 section 4.2). Galileo GST weeks = GPS weeks (RINEX 3
//   writes GAL weeks aligned to GPS weeks).
#pragma once

#include <cstdint>

#include "rtfgo/time.h"

namespace rtfgo::gnss {

constexpr TimeNs kNsPerWeek = 604800LL * kNsPerS;
constexpr TimeNs kGpstMinusBdtNs = 14LL * kNsPerS;
constexpr long long kBdtWeekZeroInGpsWeeks = 1356;

// GPST (or any scale with the same calendar arithmetic) calendar epoch -> ns.
// ns_of_minute may exceed 60 s (leap second stamps). Returns false on a date
// outside 1980..2199 or an invalid month/day/hour/minute.
bool calendarToNs(int year, int month, int day, int hour, int minute, TimeNs ns_of_minute, TimeNs* out_ns);

// Day of year (1 = Jan 1, with fraction) of a GPST time, for the seasonal
// troposphere model.
double dayOfYear(TimeNs t_ns);

// Seconds of the GPS week of t.
double gpsSecondsOfWeek(TimeNs t_ns);

// Week + seconds of week of a system's own time -> GPST ns.
inline TimeNs gpstFromGpsWeek(long long week, double sow_s) { return week * kNsPerWeek + secondsToNs(sow_s); }
inline TimeNs gpstFromBdtWeek(long long bdt_week, double sow_s) {
  return (bdt_week + kBdtWeekZeroInGpsWeeks) * kNsPerWeek + secondsToNs(sow_s) + kGpstMinusBdtNs;
}

// The time nearest `ref` among t + k weeks (RINEX week numbers of a toe can
// differ from the toc's week at week rollover; IS-GPS-200 20.3.4.3).
TimeNs adjustToNearestWeek(TimeNs t, TimeNs ref);

}  // namespace rtfgo::gnss

#include "gnss/gnss_time.h"

namespace rtfgo::gnss {

namespace {

// Days since 1970-01-01 of a proleptic Gregorian date (H. Hinnant's algorithm).
long long daysFromCivil(int y, int m, int d) {
  y -= m <= 2 ? 1 : 0;
  const long long era = (y >= 0 ? y : y - 399) / 400;
  const long long yoe = y - era * 400;
  const long long doy = (153LL * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const long long doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + doe - 719468;
}

constexpr long long kGpsEpochDaysFrom1970 = 3657;  // 1980-01-06

bool isLeap(int y) { return (y % 4 == 0 && y % 100 != 0) || y % 400 == 0; }

}  // namespace

bool calendarToNs(int year, int month, int day, int hour, int minute, TimeNs ns_of_minute, TimeNs* out_ns) {
  static constexpr int kDays[12] = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  if (year < 1980 || year > 2199 || month < 1 || month > 12 || day < 1) return false;
  const int dim = kDays[month - 1] + (month == 2 && isLeap(year) ? 1 : 0);
  if (day > dim || hour < 0 || hour > 23 || minute < 0 || minute > 59) return false;
  if (ns_of_minute < 0 || ns_of_minute >= 61 * kNsPerS) return false;
  const long long days = daysFromCivil(year, month, day) - kGpsEpochDaysFrom1970;
  *out_ns = (days * 86400LL + hour * 3600LL + minute * 60LL) * kNsPerS + ns_of_minute;
  return true;
}

double dayOfYear(TimeNs t_ns) {
  const long long days = t_ns / (86400LL * kNsPerS) + kGpsEpochDaysFrom1970;
  // Year of the civil date: step from an estimate.
  int year = 1970 + static_cast<int>(days / 366);
  while (daysFromCivil(year + 1, 1, 1) <= days) ++year;
  const long long jan1 = daysFromCivil(year, 1, 1) - kGpsEpochDaysFrom1970;
  return nsToSeconds(t_ns - jan1 * 86400LL * kNsPerS) / 86400.0 + 1.0;
}

double gpsSecondsOfWeek(TimeNs t_ns) {
  TimeNs r = t_ns % kNsPerWeek;
  if (r < 0) r += kNsPerWeek;
  return nsToSeconds(r);
}

TimeNs adjustToNearestWeek(TimeNs t, TimeNs ref) {
  const TimeNs half = kNsPerWeek / 2;
  while (t - ref > half) t -= kNsPerWeek;
  while (t - ref < -half) t += kNsPerWeek;
  return t;
}

}  // namespace rtfgo::gnss

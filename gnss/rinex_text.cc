#include "gnss/rinex_text.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>

namespace rtfgo::gnss::rinex {

bool LineReader::next(std::string* line) {
  if (!std::getline(in_, *line)) return false;
  ++line_;
  if (!line->empty() && line->back() == '\r') line->pop_back();
  if (line->size() > kMaxLine) {
    error_ = "line longer than " + std::to_string(kMaxLine) + " characters";
    return false;
  }
  if (line->find('\0') != std::string::npos) {
    error_ = "NUL byte (not a text file)";
    return false;
  }
  return true;
}

Status LineReader::failure(const std::string& what) const {
  return Status(StatusCode::kParseError, path_ + ":" + std::to_string(line_) + ": " + what);
}

std::string_view field(std::string_view line, std::size_t start, std::size_t width) {
  if (start >= line.size()) return {};
  return line.substr(start, width);
}

bool isBlank(std::string_view s) { return s.find_first_not_of(" \t") == std::string_view::npos; }

namespace {
std::string_view trim(std::string_view s) {
  const std::size_t b = s.find_first_not_of(" \t");
  if (b == std::string_view::npos) return {};
  const std::size_t e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}
}  // namespace

bool parseReal(std::string_view s, std::optional<double>* out) {
  s = trim(s);
  out->reset();
  if (s.empty()) return true;
  if (s.size() > 64) return false;
  char buf[65];
  for (std::size_t i = 0; i < s.size(); ++i) buf[i] = (s[i] == 'D' || s[i] == 'd') ? 'E' : s[i];
  buf[s.size()] = '\0';
  // Only digits, sign, point and exponent: strtod would also take "nan", "inf", hex.
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char c = buf[i];
    if (!((c >= '0' && c <= '9') || c == '+' || c == '-' || c == '.' || c == 'E' || c == 'e')) return false;
  }
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(buf, &end);
  if (end != buf + s.size() || errno == ERANGE || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

bool parseInt(std::string_view s, std::optional<long long>* out) {
  s = trim(s);
  out->reset();
  if (s.empty()) return true;
  if (s.size() > 18) return false;
  std::size_t i = 0;
  bool neg = false;
  if (s[0] == '-' || s[0] == '+') {
    neg = s[0] == '-';
    i = 1;
  }
  if (i == s.size()) return false;
  long long v = 0;
  for (; i < s.size(); ++i) {
    if (s[i] < '0' || s[i] > '9') return false;
    v = v * 10 + (s[i] - '0');
  }
  *out = neg ? -v : v;
  return true;
}

bool systemFromLetter(char c, System* out) {
  switch (c) {
    case 'G': *out = System::kGps; return true;
    case 'R': *out = System::kGlonass; return true;
    case 'E': *out = System::kGalileo; return true;
    case 'C': *out = System::kBeidou; return true;
    case 'J': *out = System::kQzss; return true;
    case 'S': *out = System::kSbas; return true;
    default: return false;
  }
}

char letterOf(System s) {
  switch (s) {
    case System::kGps: return 'G';
    case System::kGlonass: return 'R';
    case System::kGalileo: return 'E';
    case System::kBeidou: return 'C';
    case System::kQzss: return 'J';
    case System::kSbas: return 'S';
  }
  return '?';
}

bool parseSatelliteId(std::string_view s, SatelliteId* out, char default_system) {
  if (s.size() < 3) return false;
  char letter = s[0] == ' ' ? default_system : s[0];
  System sys;
  if (!systemFromLetter(letter, &sys)) return false;
  const char d1 = s[1] == ' ' ? '0' : s[1];
  const char d2 = s[2];
  if (d1 < '0' || d1 > '9' || d2 < '0' || d2 > '9') return false;
  const int prn = (d1 - '0') * 10 + (d2 - '0');
  if (prn < 1) return false;
  out->system = sys;
  out->prn = prn;
  return true;
}

std::string_view headerLabel(std::string_view line) { return trim(field(line, 60, 20)); }

}  // namespace rtfgo::gnss::rinex

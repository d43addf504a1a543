// Internal helpers of the RINEX readers (not part of rtfgo::gnss's API):
// numbered line reading, fixed-column fields (RINEX 3.05 section 5, the A/I/F/D
// formats: blank = absent, 'D' exponents), satellite ids.
#pragma once

#include <fstream>
#include <optional>
#include <string>
#include <string_view>

#include "rtfgo/satellite_measurement.h"
#include "rtfgo/status.h"

namespace rtfgo::gnss::rinex {

// Reads a file line by line, counting lines (1-based) for error messages;
// strips a trailing '\r'. Lines longer than kMaxLine are refused (a binary
// file must not be read as one giant line).
class LineReader {
 public:
  static constexpr std::size_t kMaxLine = 4096;
  explicit LineReader(const std::string& path) : in_(path, std::ios::binary), path_(path) {}
  bool isOpen() const { return in_.is_open(); }
  // false at end of file or on an over-long / NUL-containing line (then
  // error() says why).
  bool next(std::string* line);
  int lineNumber() const { return line_; }
  const std::string& error() const { return error_; }
  Status failure(const std::string& what) const;  // kParseError "<path>:<line>: what"

 private:
  std::ifstream in_;
  std::string path_;
  std::string error_;
  int line_ = 0;
};

// Column [start, start+width) of a line (shorter lines give what is there).
std::string_view field(std::string_view line, std::size_t start, std::size_t width);
bool isBlank(std::string_view s);

// Fortran F/D/E number: leading/trailing blanks ignored, 'D'/'d' exponent
// accepted, must be finite and fully consumed. Blank -> nullopt, ok.
// Malformed -> false.
bool parseReal(std::string_view s, std::optional<double>* out);
// Integer field: blank -> nullopt, ok; malformed -> false.
bool parseInt(std::string_view s, std::optional<long long>* out);

// "G01", "C 3" (a blank for a leading zero), "E12" -> id; the system letter
// alone at column 0 (RINEX 2 writes " 1" for GPS: pass default_system).
bool parseSatelliteId(std::string_view s, SatelliteId* out, char default_system = 'G');
// 'G','R','E','C','J','S' -> system.
bool systemFromLetter(char c, System* out);
char letterOf(System s);

// The header label at columns 60..79, trimmed.
std::string_view headerLabel(std::string_view line);

}  // namespace rtfgo::gnss::rinex

// ReadReport: what a file reader saw, accepted and skipped (diagnostics only).
//
// Every reader in rtfgo::io takes an optional ReadReport* (reset at the start
// of each read). Skipped rows never fail the read: they are counted and described in `warnings` as
// "line N: reason" (capped at kMaxWarnings; the rest are only counted).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace rtfgo::io {

struct ReadReport {
  std::size_t lines = 0;                // data lines seen (see each reader for the exact meaning)
  std::size_t accepted = 0;             // records returned
  std::size_t skipped = 0;              // data lines / records rejected (each with a warning)
  std::vector<std::string> warnings;    // "line N: reason", at most kMaxWarnings
  std::size_t warnings_suppressed = 0;  // warnings beyond the cap (counted only)

  static constexpr std::size_t kMaxWarnings = 100;
};

// Appends "line N: reason" (or just the reason when line == 0), honouring the cap.
// A null report is allowed (no-op).
inline void addWarning(ReadReport* report, std::size_t line, const std::string& reason) {
  if (report == nullptr) return;
  if (report->warnings.size() >= ReadReport::kMaxWarnings) {
    ++report->warnings_suppressed;
    return;
  }
  if (line == 0) {
    report->warnings.push_back(reason);
  } else {
    report->warnings.push_back("line " + std::to_string(line) + ": " + reason);
  }
}

}  // namespace rtfgo::io

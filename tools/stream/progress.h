// rtfgo-stream's progress display on stderr.
//   kBar   (stderr is a terminal): one line redrawn in place at most 5 times a
//          second: bar, percent, data time, speed-up, samples sent, the current
//          estimate's error vs the truth, the ingest latency and how far the
//          estimate trails the data sent, and its status.
//   kLines (stderr is a file or pipe): the same figures as a plain line at
//          every 10 % of the data, so logs stay short.
//   kOff   (--quiet): nothing.
#pragma once

#include <chrono>
#include <iosfwd>
#include <string>

#include "tools/stream/stream.h"

namespace rtfgo::stream {

enum class ProgressMode { kOff, kBar, kLines };

// The figures of one progress line (no bar, no control characters), e.g.
// " 50.0%  t 274.5/549.0 s  x12.3  imu 27431  gnss 192  err 0.84 m  ingest 0.9 ms  behind 0.10 s  fused".
// `err` is left out when error_m is NaN, the estimate fields without one.
std::string formatProgressFigures(const StreamProgress& p);

// "[#####-----]" of `width` cells for fraction in [0, 1].
std::string formatProgressBar(double fraction, int width);

class ProgressPrinter {
 public:
  // columns: the terminal width in kBar mode (a longer line is cut so that
  // '\r' can redraw it); 0 = no limit.
  ProgressPrinter(std::ostream* out, ProgressMode mode, int columns = 0) : out_(out), mode_(mode), columns_(columns) {}
  void operator()(const StreamProgress& p);

 private:
  std::ostream* out_;
  ProgressMode mode_;
  int columns_;
  std::chrono::steady_clock::time_point last_draw_{};
  int last_decile_ = -1;
};

}  // namespace rtfgo::stream

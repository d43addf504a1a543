// rtfgo-stream --plot DIR: the figures of one streamed run, as PNG through
// rtfgo::plot (gnuplot):
//   trajectory_enu.png        east/north of truth, GNSS fixes, real-time and
//                             smoothed estimates (equal axes; ENU at the first
//                             truth point, else at the first fix)
//   trajectory_outage.png     the same, close-up of the GNSS outage with the
//                             largest real-time drift (-5 s .. +10 s), the
//                             real-time points inside the outage marked
//   error_time.png            3D error vs time on the 1 Hz truth grid (the
//                             epochs the metrics score), GNSS outages shaded;
//                             log scale (cm-level RTK next to metres of drift);
//                             a GNSS input that is the truth source (median
//                             error < 1 mm) says so in its legend
//   availability_<seg>.png    A(theta) of real time, smoothed and the GNSS
//                             input per dataset.json segment, theta 1 cm..100 m,
//                             y fixed at 0..100 % on every segment
// The error and A(theta) figures need truth; without it only the trajectory is drawn.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "rtfgo/status.h"
#include "tools/plot/plot.h"
#include "tools/stream/stream.h"

namespace rtfgo::stream {

// GNSS outages: gaps between consecutive fixes longer than max(min_gap_s,
// 3 x the median fix interval), as [last fix before, first fix after] in GPS ns.
std::vector<std::pair<TimeNs, TimeNs>> gnssOutages(const std::vector<GnssFix>& fixes, double min_gap_s = 2.0);

// A(theta) in % of all the segment's truth epochs (the 1 Hz grid), for each theta.
std::vector<double> availabilityCurve(const std::vector<eval::EpochError>& epochs, const eval::SegmentSpec& segment,
                                      const std::vector<double>& thetas_m);

struct NamedFigure {
  std::string file_name;  // e.g. "error_time.png"
  plot::Figure figure;
};

// The figures above, not yet rendered (in the order written).
std::vector<NamedFigure> streamFigures(const StreamResult& result, const std::string& title);

// Draws the figures above into `dir` (created if missing). Returns the files
// written; kFailedPrecondition without gnuplot, kIoError when `dir` cannot be made.
Result<std::vector<std::string>> writeStreamPlots(const std::string& dir, const StreamResult& result,
                                                  const std::string& title);

}  // namespace rtfgo::stream

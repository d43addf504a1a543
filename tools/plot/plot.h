// rtfgo::plot - a thin wrapper over gnuplot (Debian gnuplot-nox, pngcairo
// terminal): a Figure of x/y series is written as a gnuplot script plus one data
// file into a private temporary folder, gnuplot renders the PNG, the folder is
// removed. Used by rtfgo-experiments and rtfgo-stream --plot.
//
// Non-finite points are gaps in a line; on a log axis non-positive values are
// gaps too. A figure without any drawable point is rendered with a "no data"
// label (so a results folder always has its figure). Errors (bad style, bad
// output path, gnuplot missing or failing) come back as a Status; nothing throws.
#pragma once

#include <string>
#include <vector>

#include "rtfgo/status.h"

namespace rtfgo::plot {

struct Series {
  std::string title;                 // legend entry ("" = none)
  std::vector<double> x, y;          // same length
  std::string style = "lines";       // "lines" | "points" | "linespoints" | "steps"
};

struct Band {
  double x0 = 0, x1 = 0;             // shaded x interval (e.g. a GNSS outage)
};

struct Figure {
  std::string title, x_label, y_label;  // labels carry units, e.g. "east [m]"
  std::vector<Series> series;
  std::vector<Band> shaded;
  std::string shaded_title = "";        // legend entry for the bands ("" = none)
  bool equal_axes = false, log_x = false, log_y = false;
  // A fixed y range when y_min < y_max (else gnuplot's autoscale): figures meant
  // to be compared side by side share it.
  double y_min = 0.0, y_max = 0.0;
  int width_px = 1000, height_px = 700;
};

// Whether an executable `gnuplot` is on PATH.
bool gnuplotAvailable();

// Renders `fig` to `png_path` (PNG, width_px x height_px). kInvalidArgument for a
// malformed figure, kIoError when the output cannot be written, kInternal when
// gnuplot fails (its first error line in the message).
rtfgo::Status renderPng(const Figure& fig, const std::string& png_path);

}  // namespace rtfgo::plot

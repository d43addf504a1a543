// The Stanford-style integrity figure of one run: per scored epoch the 3D error
// against the claimed 3D sd, log-log, with the lines error = sd and error = 3 sd
// (a consistent estimate keeps nearly every point below the latter; points far
// above it under a small sd are the hazardous ones). Used by rtfgo-experiments
// and rtfgo-stream --plot.
#pragma once

#include <string>
#include <vector>

#include "eval/types.h"  // header-only value types
#include "tools/plot/plot.h"

namespace rtfgo::plot {

// From the epochs that are solved with a positive finite sd (the epochs of the
// evaluator's integrity figures). Series: "epochs" ("points"; x = |sd_enu| m,
// y = |err_enu| m), "error = sd" and "error = 3 sd" over the epochs' sd range.
// Without such an epoch the figure has no series (the PNG says "no data").
Figure errorVsSigmaFigure(const std::string& title, const std::vector<eval::EpochError>& errors);

}  // namespace rtfgo::plot

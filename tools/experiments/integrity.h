// rtfgo-experiments: whether a run's claimed covariance covers its error, beside
// its accuracy: table cells of misleading %, hazardous % and median 3D error / 3D
// sd, as eval::evaluate scores them (the figure: tools/plot/error_vs_sigma.h).
#pragma once

#include <string>
#include <vector>

#include "eval/types.h"
#include "tools/experiments/table.h"

namespace rtfgo::experiments {

// Column names of integrityCells(); suffix names the segment ("" in a per-segment
// row table, " coast" in a wide one).
std::vector<std::string> integrityColumns(const std::string& suffix = "");
// Appends misleading %, hazardous %, median error / sd of m (NaN cells when m is
// null or the run stated no sigma).
void integrityCells(const eval::SegmentMetrics* m, std::vector<Cell>* row);

}  // namespace rtfgo::experiments

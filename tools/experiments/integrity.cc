#include "tools/experiments/integrity.h"

#include <cmath>

namespace rtfgo::experiments {

std::vector<std::string> integrityColumns(const std::string& suffix) {
  return {"misleading" + suffix + " [%]", "hazardous" + suffix + " [%]", "median err/sd" + suffix};
}

void integrityCells(const eval::SegmentMetrics* m, std::vector<Cell>* row) {
  row->push_back(Cell::num(m ? m->misleading_pct : NAN, 1));
  row->push_back(Cell::num(m ? m->hazardous_pct : NAN, 1));
  row->push_back(Cell::num(m ? m->median_error_to_sd : NAN, 2));
}

}  // namespace rtfgo::experiments

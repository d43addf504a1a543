#include "tools/plot/error_vs_sigma.h"

#include <algorithm>
#include <cmath>

namespace rtfgo::plot {

Figure errorVsSigmaFigure(const std::string& title, const std::vector<eval::EpochError>& errors) {
  Figure f;
  f.title = title;
  f.x_label = "claimed 3D sd [m]";
  f.y_label = "3D error [m]";
  f.log_x = f.log_y = true;
  Series pts{"epochs", {}, {}, "points"};
  double lo = INFINITY, hi = 0.0;
  for (const eval::EpochError& e : errors) {
    if (!e.solved || !e.sd_enu_m.allFinite() || !(e.sd_enu_m.array() > 0.0).all()) continue;
    const double sd = e.sd_enu_m.norm();
    pts.x.push_back(sd);
    pts.y.push_back(e.err_enu_m.norm());
    lo = std::min(lo, sd);
    hi = std::max(hi, sd);
  }
  if (pts.x.empty()) return f;
  if (hi <= lo) lo *= 0.5, hi *= 2.0;  // a single sigma: the lines still have a length
  f.series.push_back(pts);
  f.series.push_back(Series{"error = sd", {lo, hi}, {lo, hi}, "lines"});
  f.series.push_back(Series{"error = 3 sd", {lo, hi}, {3.0 * lo, 3.0 * hi}, "lines"});
  return f;
}

}  // namespace rtfgo::plot

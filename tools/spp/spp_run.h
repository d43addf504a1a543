// The rtfgo-spp run: reads a RINEX observation file and navigation files,
// solves every epoch (gnss/single_point.h), starting each from the previous
// converged position, and writes the valid solutions as RTKLIB .pos (llh,
// GPST, Q = 5, ns = satellites used, sd columns from the solution covariance
// rotated to the local ENU, cross terms as RTKLIB's signed square roots; the
// header and columns of rnx2rtkp's out-solformat=llh output).
#pragma once

#include <string>
#include <vector>

#include "gnss/single_point.h"
#include "rtfgo/status.h"

namespace rtfgo::tools {

struct SppRunOptions {
  std::string obs_path;
  std::vector<std::string> nav_paths;
  std::string out_path;  // empty: no file
  gnss::SppOptions spp;
};

struct SppRunResult {
  int epochs = 0;
  std::vector<gnss::SppSolution> solutions;       // kOk only, in time order
  std::array<int, 6> outcome_counts = {0, 0, 0, 0, 0, 0};  // by SppOutcome
  std::vector<std::string> warnings;              // of the readers, "file: line N: ..."
};

Result<SppRunResult> runSpp(const SppRunOptions& options);

Status writeSppPos(const std::string& path, const std::vector<gnss::SppSolution>& solutions,
                   const std::vector<std::string>& header_lines);

}  // namespace rtfgo::tools

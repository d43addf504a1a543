// Internal: the RINEX 2.1x part of readRinexObs (gnss/rinex_obs.h), RINEX
// 2.11 section 5.1 and tables A1-A3: "# / TYPES OF OBSERV" (one list for all
// systems), epoch lines with up to 12 satellites per line, 5 observations per
// line. Band 1 = C1 (else P1), L1, D1, S1.
#pragma once

#include <string>

#include "gnss/rinex_obs.h"

namespace rtfgo::gnss::rinex {

Result<ObservationFile> readRinexObsVersion2(const std::string& path);

}  // namespace rtfgo::gnss::rinex

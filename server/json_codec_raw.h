// json_codec, the tightly coupled part of an ingest body (/measurements):
//   "observations": [{"t_ns" | "t_s", "sats": [{"sat": "G05", "pseudorange_m",
//                     "doppler_hz"?, "carrier_cycles"?, "cn0_dbhz"?, "lli"?}]}]
//   "ephemerides":  [{"sat": "C06", "toc_ns", "toe_ns", "toe_sow_s", "af0_s", "af1",
//                     "af2_per_s", "sqrt_a", "e", "i0", "idot", "omega0", "omega_dot",
//                     "omega", "m0", "delta_n", "cuc", "cus", "crc", "crs", "cic", "cis",
//                     "iode"?, "iodc"?, "health"?, "ura_m"?, "tgd_s"?: [2]}]
//   "ionosphere":   {"gps"?: {"alpha": [4], "beta": [4]}, "bds"?: {...}}
// (broadcast records as decoded from the navigation message or a RINEX nav file;
// units as the field names say, angles in rad). Unknown keys are refused, as
// everywhere in the API.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "server/service_types.h"

namespace rtfgo::server::json_codec {

// The three keys of `batch` (each optional) into b; false and err set on a bad field.
bool parseRawGnss(const nlohmann::ordered_json& batch, IngestBatch* b, ServiceError* err);
// Their JSON (for batchJson, the client side and the tests).
void rawGnssJson(const IngestBatch& b, nlohmann::ordered_json* batch);

}  // namespace rtfgo::server::json_codec

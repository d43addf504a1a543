// JSON <-> service types for the HTTP adapter (contract: proto/openapi.json).
// Nothing here throws: malformed input comes back as a ServiceError naming
// the field (400 shape/type, 422 non-finite values given as "NaN"/"inf" or
// numbers overflowing to inf).
//
// Sample encodings (times are GPS: "t_ns" integer ns, or "t_s" seconds):
//   IMU  {"t_ns": 1400000000000000000, "f_b": [ax, ay, az], "w_b": [wx, wy, wz]}
//   GNSS {"t_ns": ..., "lat_deg": ., "lon_deg": ., "h_m": .,
//         "sd_enu_m": [se, sn, su] | "cov_enu_m2": [[..],[..],[..]],
//         "quality": 1, "num_sats": 12, "v_enu_mps": [..], "sd_v_enu_mps": [..]}
//   batch {"seq": 7, "imu": [...], "gnss": [...], "end_of_stream": false}
//         (/imu takes "samples", /gnss takes "fixes" instead of imu/gnss)
#pragma once

#include <string>
#include <vector>

#include "server/service_types.h"

namespace rtfgo::server::json_codec {

enum class BatchShape { kImu, kGnss, kMixed };
Outcome<IngestBatch> parseBatch(const std::string& body, BatchShape shape);
Outcome<SessionSpec> parseSessionSpec(const std::string& body);
// Client side (tests, load benchmark): the body parseBatch reads back exactly
// (doubles printed round-trip; t_ns as integers).
std::string batchJson(const IngestBatch& batch, BatchShape shape);

std::string errorJson(const ServiceError& e);
std::string sessionJson(const SessionInfo& s);
std::string sessionsJson(const std::vector<SessionInfo>& s);
std::string ackJson(const IngestAck& a);
std::string estimateJson(const std::string& vehicle_id, const EstimateOut& e);

// Trajectory bodies; content type in *content_type.
enum class TrajectoryFormat { kJson, kCsv, kPos, kGeoJson };
Outcome<std::string> trajectoryBody(const std::string& vehicle_id, TrajectoryKind kind,
                                    const std::vector<EstimateOut>& es, TrajectoryFormat format,
                                    std::string* content_type);

}  // namespace rtfgo::server::json_codec

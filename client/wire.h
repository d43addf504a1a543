// JSON wire format of the client (the server's contract, proto/openapi.json):
// ingest bodies out, estimates / acks / errors in. Private to rtfgo_client.
// Nothing throws: malformed server bodies come back as kParseError.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "rtfgo/client.h"

namespace rtfgo::client_wire {

// {"seq": n, "imu"|"samples": [...], "gnss"|"fixes": [...], "end_of_stream": true}
// key_imu / key_gnss empty = leave that stream out. Doubles round-trip exactly.
std::string batchBody(std::uint64_t seq, const std::vector<ImuSample>& imu, const std::vector<GnssFix>& gnss,
                      const char* key_imu, const char* key_gnss, bool end_of_stream);
// {"vehicle_id": id, "options": <options_json>} (options left out if empty);
// kParseError if options_json is not a JSON object.
Result<std::string> sessionBody(const std::string& vehicle_id, const std::string& options_json);

Result<IngestReply> parseAck(const std::string& body);
// "last_seq" of a Session object (GET /v1/sessions/{id}).
Result<std::uint64_t> parseLastSeq(const std::string& body);
Result<Estimate> parseEstimate(const std::string& body);
Result<std::vector<Estimate>> parseTrajectory(const std::string& body);

// A Status from a non-2xx reply: the server's {"error": {code, message, field}}
// when present, else the raw body; the code is mapped from the HTTP status.
Status errorStatus(int http_status, const std::string& body);
// The same from an HTTP-equivalent status and the server's "code: message"
// (the DDS acks and replies carry those): "HTTP <status> <message>".
Status statusFromHttp(int http_status, const std::string& message);

}  // namespace rtfgo::client_wire

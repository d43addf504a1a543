// The stored form of an ingest batch (SessionStore payloads) and the batch
// content digest the idempotency check compares (a retry carries the same
// content; a reused seq with other content is a conflict).
//
// Binary, little-endian as the host (the file moves with the server, not
// between architectures), doubles bit for bit so a replay feeds the estimator
// exactly what it was given. A version byte leads; decoding a payload that is
// short, long or of another version is an error, never a crash.
#pragma once

#include <cstdint>
#include <string>

#include "rtfgo/status.h"
#include "server/service_types.h"

namespace rtfgo::server {

// IMU samples, GNSS fixes and end_of_stream; seq, digest and times are not
// in the payload (the store keeps seq and the receive time beside it).
std::string encodeBatch(const IngestBatch& batch);
Result<IngestBatch> decodeBatch(const std::string& payload);

// FNV-1a over the batch content (collisions only matter for a client that
// reuses a seq with other data, which is then not flagged as 409).
std::uint64_t batchDigest(const IngestBatch& batch);

}  // namespace rtfgo::server

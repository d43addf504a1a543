// The two transports of rtfgo-load. Both send every vehicle's batches on
// schedule (Workload::dueNs after start_ns) from a few threads driving a
// min-heap of due times (no thread per vehicle), and record into a Recorder.
#pragma once

#include <cstdint>
#include <string>

#include "rtfgo/status.h"
#include "tools/load/load.h"
#include "tools/load/recorder.h"
#include "tools/load/workload.h"

namespace rtfgo::load {

// HTTP: one keep-alive connection per vehicle, POST /v1/sessions/{id}/measurements.
Status createSessionsHttp(const LoadConfig& c, const Workload& w, const std::string& host, int port);
void deleteSessionsHttp(const Workload& w, const std::string& host, int port);
Status runHttpLoad(const LoadConfig& c, const Workload& w, const std::string& host, int port,
                   std::int64_t start_ns, Recorder* rec);

// DDS: ImuBatch (seq 2j+1) and, when batch j carries fixes, GnssBatch (seq
// 2j+2) per batch, on the participant's domain; acks and current estimates
// are read back. Records per vehicle: 2 * batches_per_vehicle + 2. Waits for
// the server's readers/writers to match, then starts 200 ms later (*start_ns).
Status runDdsLoad(const LoadConfig& c, const Workload& w, std::int32_t participant, std::int64_t* start_ns,
                  Recorder* rec);

}  // namespace rtfgo::load
